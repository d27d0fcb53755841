// Tag-layout files (config/tag_layout.hpp): the shipped files match the built-ins, the built-in
// planes lie on the objects' contacts, round trips are exact, and bad files are refused with the
// file and field named.
#include <dualarm/config/object.hpp>
#include <dualarm/config/tag_layout.hpp>

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace dualarm::config {
namespace {

void expect_same_layout(const control::TagLayout& a, const control::TagLayout& b, double tol) {
  ASSERT_EQ(a.planes.size(), b.planes.size());
  EXPECT_EQ(a.object, b.object);
  EXPECT_EQ(a.family, b.family);
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    const auto& p = a.planes[i];
    const auto& q = b.planes[i];
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.contact, q.contact);
    EXPECT_LE((p.X_OP.R - q.X_OP.R).norm(), tol);
    EXPECT_LE((p.X_OP.p - q.X_OP.p).norm(), tol);
    EXPECT_EQ(p.half_extent_m, q.half_extent_m);
    ASSERT_EQ(p.num_tags(), q.num_tags());
    for (std::size_t k = 0; k < p.num_tags(); ++k) {
      EXPECT_EQ(p.tag(k).id, q.tag(k).id);
      EXPECT_EQ(p.tag(k).size_m, q.tag(k).size_m);
      EXPECT_EQ(p.tag(k).p_PG_P, q.tag(k).p_PG_P);
    }
  }
}

TEST(TagLayoutFiles, ShippedFilesAreTheBuiltIns) {
  for (const auto& name : built_in_object_names()) {
    const auto file = load_tag_layout_file(std::string(DUALARM_SOURCE_DIR) + "/config/tags/" + name + ".yaml");
    expect_same_layout(file, built_in_tag_layout(name), 1e-12);
    EXPECT_FALSE(validate(file).has_value()) << name;
  }
}

TEST(TagLayoutFiles, BuiltInPlanesLieOnTheObjectsContacts) {
  for (const auto& name : built_in_object_names()) {
    const auto obj = built_in_object(name);
    const auto layout = built_in_tag_layout(name);
    for (const auto& plane : layout.planes) {
      ASSERT_GE(plane.contact, 0);
      const auto& c = obj.contacts[static_cast<std::size_t>(plane.contact)];
      EXPECT_LE((plane.X_OP.p - c.p_O).norm(), 1e-12);
      EXPECT_LE((plane.X_OP.R.col(2) - c.n_O).norm(), 1e-12);  // z_P = outward normal
      EXPECT_NEAR(plane.X_OP.R.determinant(), 1.0, 1e-12);
    }
  }
}

TEST(TagLayoutFiles, RoundTrip) {
  auto layout = built_in_tag_layout("large_ball");
  layout.planes[0].support[1].yaw_rad = 0.25;
  const auto back = parse_tag_layout_yaml(tag_layout_to_yaml(layout), "mem.yaml");
  expect_same_layout(back, layout, 1e-12);
  EXPECT_NEAR(back.planes[0].support[1].yaw_rad, 0.25, 1e-12);
}

TEST(TagLayoutFiles, BadFilesNameTheField) {
  const std::string good = tag_layout_to_yaml(built_in_tag_layout("cooler"));
  auto expect_error = [](const std::string& text, const std::string& field) {
    try {
      (void)parse_tag_layout_yaml(text, "bad.yaml");
      ADD_FAILURE() << "accepted; expected an error about " << field;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml: " + field), std::string::npos) << e.what();
    }
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    return s;
  };
  expect_error(replaced("{id: 3,", "{id: 1,"), "planes[0].support[2].id");  // duplicate id
  expect_error(replaced("normal: [0, 1, 0]", "normal: [0, 2, 0]"), "planes[0].normal");
  expect_error(replaced("albedo: 0.85", "albedo: 0.85\n    colour: red"), "planes[0].colour");
  expect_error(replaced("size_m: 0.05", "size_m: -0.05"), "planes[0].target.size_m");
  expect_error(replaced("center_m: [0.06, 0.06]", "center_m: [0.09, 0.06]"), "planes[0].support[1].center_m");
  expect_error(replaced("up: [0, 0, 1]", "up: [0, 1, 0]"), "planes[0].up");
  EXPECT_THROW((void)load_tag_layout_file("/nonexistent/tags.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace dualarm::config

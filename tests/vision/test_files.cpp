// Tag-layout files (hostsim) and calibration files (vision): the shipped files match the
// built-ins, round trips are exact, and bad files are refused with the file and field named.
#include <dualarm/hostsim/objects.hpp>
#include <dualarm/hostsim/tag_layout.hpp>
#include <dualarm/vision/calibration.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace dualarm::vision {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("dualarm_vision_" + std::to_string(::getpid()) + "_" + name)).string();
}

void write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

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
  for (const auto& name : hostsim::built_in_object_names()) {
    const auto file = hostsim::load_tag_layout_file(std::string(DUALARM_SOURCE_DIR) + "/config/tags/" + name + ".yaml");
    expect_same_layout(file, hostsim::built_in_tag_layout(name), 1e-12);
    EXPECT_FALSE(hostsim::validate(file).has_value()) << name;
  }
}

TEST(TagLayoutFiles, BuiltInPlanesLieOnTheObjectsContacts) {
  for (const auto& name : hostsim::built_in_object_names()) {
    const auto obj = hostsim::built_in_object(name);
    const auto layout = hostsim::built_in_tag_layout(name);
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
  auto layout = hostsim::built_in_tag_layout("large_ball");
  layout.planes[0].support[1].yaw_rad = 0.25;
  const auto back = hostsim::parse_tag_layout_yaml(hostsim::tag_layout_to_yaml(layout), "mem.yaml");
  expect_same_layout(back, layout, 1e-12);
  EXPECT_NEAR(back.planes[0].support[1].yaw_rad, 0.25, 1e-12);
}

TEST(TagLayoutFiles, BadFilesNameTheField) {
  const std::string good = hostsim::tag_layout_to_yaml(hostsim::built_in_tag_layout("cooler"));
  auto expect_error = [](const std::string& text, const std::string& field) {
    try {
      (void)hostsim::parse_tag_layout_yaml(text, "bad.yaml");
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
  EXPECT_THROW((void)hostsim::load_tag_layout_file("/nonexistent/tags.yaml"), std::runtime_error);
}

TEST(CalibrationFiles, OpenCvFileStorageRoundTrip) {
  control::CameraIntrinsics K;
  K.width_px = 1280;
  K.height_px = 720;
  K.fx_px = 912.25;
  K.fy_px = 910.5;
  K.cx_px = 641.125;
  K.cy_px = 362.75;
  K.distortion = {-0.11, 0.07, 0.0012, -0.0007, -0.01};
  const std::string path = temp_path("cv.yaml");
  save_calibration_opencv(path, K);
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "%YAML:1.0");  // really OpenCV's format
  const control::CameraIntrinsics L = load_calibration_file(path);
  EXPECT_EQ(L.width_px, K.width_px);
  EXPECT_EQ(L.height_px, K.height_px);
  EXPECT_DOUBLE_EQ(L.fx_px, K.fx_px);
  EXPECT_DOUBLE_EQ(L.fy_px, K.fy_px);
  EXPECT_DOUBLE_EQ(L.cx_px, K.cx_px);
  EXPECT_DOUBLE_EQ(L.cy_px, K.cy_px);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(L.distortion[i], K.distortion[i]);
  std::remove(path.c_str());
}

TEST(CalibrationFiles, RosCameraInfo) {
  const std::string path = temp_path("ros.yaml");
  write(path, R"(image_width: 640
image_height: 480
camera_name: wrist_left
camera_matrix:
  rows: 3
  cols: 3
  data: [551.2, 0, 318.4, 0, 550.7, 241.9, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.02, 0.001, 0.002, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [551.2, 0, 318.4, 0, 0, 550.7, 241.9, 0, 0, 0, 1, 0]
)");
  const control::CameraIntrinsics K = load_calibration_file(path);
  EXPECT_EQ(K.width_px, 640);
  EXPECT_DOUBLE_EQ(K.fx_px, 551.2);
  EXPECT_DOUBLE_EQ(K.cy_px, 241.9);
  EXPECT_DOUBLE_EQ(K.distortion[3], 0.002);
  // A broken one: a 2x3 camera matrix.
  write(path, "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 2, cols: 3, data: [1, 0, 0, 0, 1, 0]}\n"
              "distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n");
  try {
    (void)load_calibration_file(path);
    ADD_FAILURE() << "accepted a 2x3 camera matrix";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  write(path, "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [-5, 0, 1, 0, 5, 1, 0, 0, 1]}\n"
              "distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n");
  EXPECT_THROW((void)load_calibration_file(path), std::runtime_error);
  std::remove(path.c_str());
  EXPECT_THROW((void)load_calibration_file("/nonexistent/cal.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace dualarm::vision

// The objects' data sheets (config/object.hpp): the built-ins against Table I, the stiffness
// curve, the plate and loose-ball loads, object files, their validation and their errors.
#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/config/object.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

namespace dualarm::config {
namespace {

using control::Matrix3d;
using control::Vector3d;

TEST(Objects, BuiltInsMatchTableI) {
  struct Row {
    const char* name;
    double mass_kg, distance_m;
    bool parallel;
  };
  const Row rows[] = {{"cardboard_box", 0.506, 0.353, true},
                      {"plastic_tub", 0.622, 0.355, false},
                      {"large_ball", 0.167, 0.334, true},
                      {"cooler", 1.34, 0.320, true},
                      {"plastic_bucket", 1.08, 0.360, false}};
  ASSERT_EQ(built_in_object_names().size(), 5U);
  for (const Row& row : rows) {
    SCOPED_TRACE(row.name);
    const ObjectParams p = built_in_object(row.name);
    EXPECT_EQ(p.name, row.name);
    EXPECT_EQ(p.mass_kg, row.mass_kg);
    EXPECT_NEAR(contact_distance_m(p), row.distance_m, 1e-12);
    EXPECT_EQ(validate(p), std::nullopt);
    const bool parallel = p.contacts[0].n_O.dot(p.contacts[1].n_O) < -1.0 + 1e-12;
    EXPECT_EQ(parallel, row.parallel);
    // Fig. 16: 0-200 N within 0-2 cm, stiffening.
    EXPECT_GE(p.stiffness->force_n(0.02), 100.0);
    EXPECT_LE(p.stiffness->force_n(0.005), 215.0);
    EXPECT_GT(p.stiffness->stiffness_n_m(0.004), p.stiffness->stiffness_n_m(0.0));
  }
  // Ordering of Fig. 16: the cooler stiffest, the ball softest.
  for (const auto& name : built_in_object_names()) {
    const double k = built_in_object(name).stiffness->force_n(0.004);
    EXPECT_LE(k, built_in_object("cooler").stiffness->force_n(0.004));
    EXPECT_GE(k, built_in_object("large_ball").stiffness->force_n(0.004));
  }
  EXPECT_THROW((void)built_in_object("teapot"), std::invalid_argument);
}

TEST(Objects, StiffnessCurveInterpolatesAndExtrapolates) {
  StiffnessCurve c;
  c.push_back(0, 0);
  c.push_back(0.01, 10);
  c.push_back(0.02, 40);
  EXPECT_EQ(c.force_n(-0.001), 0.0);
  EXPECT_EQ(c.force_n(0.0), 0.0);
  EXPECT_NEAR(c.force_n(0.005), 5.0, 1e-12);
  EXPECT_NEAR(c.force_n(0.015), 25.0, 1e-12);
  EXPECT_NEAR(c.force_n(0.03), 70.0, 1e-12);  // last slope 3000 N/m
  EXPECT_EQ(c.stiffness_n_m(-0.001), 0.0);
  EXPECT_NEAR(c.stiffness_n_m(0.0), 1000.0, 1e-9);
  EXPECT_NEAR(c.stiffness_n_m(0.01), 3000.0, 1e-9);
  EXPECT_NEAR(c.stiffness_n_m(0.05), 3000.0, 1e-9);
}

TEST(Objects, PlateAndLooseBallLoads) {
  const ObjectParams tub = built_in_object("plastic_tub");
  const ObjectParams plated = with_plate(tub);
  ASSERT_TRUE(plated.fixed_mass.has_value());
  EXPECT_EQ(plated.fixed_mass->mass_kg, 2.3);
  EXPECT_EQ(validate(plated), std::nullopt);
  const RigidBodyInertia b = composite_inertia(plated);
  EXPECT_NEAR(b.mass_kg, 0.622 + 2.3, 1e-12);
  // COM moved toward the left contact (+y) and down; inertia stays a valid inertia.
  EXPECT_GT(b.p_OCm_O.y(), 0.05);
  EXPECT_LT(b.p_OCm_O.z(), -0.05);
  EXPECT_EQ(std::nullopt, [&] {
    ObjectParams q = tub;
    q.I_Cm_O = b.I_Cm_O;
    return validate(q);
  }());
  // Two ways: the inertia about O equals I_C + m(|c|^2 1 - c c^T) summed over both parts.
  const auto about_O = [](double m, const Vector3d& c, const Matrix3d& I) -> Matrix3d {
    return I + m * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  };
  const Matrix3d I_O_parts = about_O(tub.mass_kg, tub.p_OCm_O, tub.I_Cm_O) +
                             about_O(2.3, plated.fixed_mass->p_O, Matrix3d::Zero());
  EXPECT_LT((about_O(b.mass_kg, b.p_OCm_O, b.I_Cm_O) - I_O_parts).norm(), 1e-12);

  const ObjectParams balled = with_loose_ball(built_in_object("plastic_bucket"));
  ASSERT_TRUE(balled.sliding_mass.has_value());
  EXPECT_EQ(balled.sliding_mass->mass_kg, 0.9);
  EXPECT_EQ(validate(balled), std::nullopt);
  EXPECT_NEAR(balled.sliding_mass->axis_O.dot(Vector3d::UnitY()), 1.0, 1e-12);
}

std::string object_source_path(const std::string& rel) { return std::string(DUALARM_SOURCE_DIR) + "/" + rel; }

TEST(Objects, ConfigFilesEqualTheBuiltIns) {
  for (const auto& name : built_in_object_names()) {
    SCOPED_TRACE(name);
    const ObjectParams file = load_object_file(object_source_path("config/objects/" + name + ".yaml"));
    EXPECT_TRUE(file == built_in_object(name));
  }
  const ObjectParams example = load_object_file(object_source_path("config/objects/example.yaml"));
  EXPECT_EQ(validate(example), std::nullopt);
  EXPECT_TRUE(example.fixed_mass.has_value());
  EXPECT_TRUE(example.sliding_mass.has_value());
  // Round trip of every form through the writer.
  for (const ObjectParams& p :
       {with_plate(built_in_object("plastic_tub")), with_loose_ball(built_in_object("plastic_bucket"))})
    EXPECT_TRUE(parse_object_yaml(object_to_yaml(p), "mem.yaml") == p);
}

const char* const kGoodYaml = R"(name: test_box
mass_kg: 0.5
com_m: [0, 0, 0]
inertia_kg_m2: {xx: 0.01, yy: 0.01, zz: 0.01, xy: 0, xz: 0, yz: 0}
contacts:
  left: {point_m: [0, 0.15, 0], normal: [0, 1, 0]}
  right: {point_m: [0, -0.15, 0], normal: [0, -1, 0]}
stiffness_curve:
  - [0, 0]
  - [0.01, 50]
  - [0.02, 200]
damping_n_s_m: 20
friction_mu: 0.7
pad_radius_m: 0.03
support_points_m:
  - [0.1, 0.1, -0.1]
  - [-0.1, 0.1, -0.1]
  - [0, -0.1, -0.1]
fixed_mass: {mass_kg: 1.0, position_m: [0, 0.05, -0.09]}
sliding_mass:
  mass_kg: 0.9
  axis: [0, 1, 0]
  center_m: [0, 0, -0.02]
  half_travel_m: 0.05
  wall_stiffness_n_m: 20000
  restitution: 0.3
  damping_n_s_m: 0.5
)";

// The contact stiffness and the friction are optional in a data sheet (a real cell's object may have
// neither measured): the file loads, validates, writes back without them and parses back equal;
// the squeeze gain then stays as configured (nothing to cap it by).
TEST(Objects, StiffnessAndFrictionAreOptionalInTheDataSheet) {
  std::string text = kGoodYaml;
  const auto cut = [&text](const std::string& from, const std::string& to) {
    const auto a = text.find(from);
    ASSERT_NE(a, std::string::npos) << from;
    text.erase(a, text.find(to, a) - a);
  };
  cut("stiffness_curve:", "damping_n_s_m:");
  cut("friction_mu:", "pad_radius_m:");
  const ObjectParams p = parse_object_yaml(text, "sheet.yaml");
  EXPECT_FALSE(p.stiffness.has_value());
  EXPECT_FALSE(p.friction_mu.has_value());
  EXPECT_EQ(validate(p), std::nullopt);
  const std::string written = object_to_yaml(p);
  EXPECT_EQ(written.find("stiffness_curve"), std::string::npos);
  EXPECT_EQ(written.find("friction_mu"), std::string::npos);
  EXPECT_TRUE(parse_object_yaml(written, "sheet.yaml") == p);
  // With one: not equal to the sheet without it.
  EXPECT_FALSE(parse_object_yaml(kGoodYaml, "full.yaml") == p);
  const GraspSettings settings;
  EXPECT_EQ(squeeze_gain_m_s_n(settings, p, 20.0, 8e-4), 8e-4);
  EXPECT_LT(squeeze_gain_m_s_n(settings, built_in_object("cooler"), 20.0, 8e-4), 8e-4);  // the cap, with a curve
}

struct BadField {
  const char* find;
  const char* replace;
  const char* field;  // expected in what() as "<file>: <field>: "
};

class ObjectFileRejects : public ::testing::TestWithParam<BadField> {};

TEST_P(ObjectFileRejects, NamingTheField) {
  const BadField& bad = GetParam();
  std::string text = kGoodYaml;
  const auto at = text.find(bad.find);
  ASSERT_NE(at, std::string::npos) << bad.find;
  text.replace(at, std::string(bad.find).size(), bad.replace);
  try {
    (void)parse_object_yaml(text, "bad.yaml");
    FAIL() << "accepted: " << bad.replace;
  } catch (const std::runtime_error& e) {
    const std::string expected = std::string("bad.yaml: ") + bad.field + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(expected, 0), 0U) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryField, ObjectFileRejects,
    ::testing::Values(
        BadField{"name: test_box", "name: \"\"", "name"}, BadField{"mass_kg: 0.5", "mass_kg: -0.5", "mass_kg"},
        BadField{"mass_kg: 0.5", "mass_kg: \"0.5\"", "mass_kg"}, BadField{"mass_kg: 0.5", "mass_kg: .nan", "mass_kg"},
        BadField{"com_m: [0, 0, 0]", "com_m: [0, 0]", "com_m"}, BadField{"xx: 0.01", "xx: -0.01", "inertia_kg_m2"},
        BadField{"xx: 0.01", "xx: 0.05", "inertia_kg_m2"},  // triangle inequality
        BadField{"xy: 0, ", "", "inertia_kg_m2.xy"},
        BadField{"normal: [0, 1, 0]", "normal: [0, 2, 0]", "contacts.left.normal"},
        BadField{"point_m: [0, -0.15, 0]", "point_m: [0, 0.15, 0]", "contacts.right.point_m"},
        BadField{"  right: {point_m: [0, -0.15, 0], normal: [0, -1, 0]}\n", "", "contacts.right"},
        BadField{"- [0, 0]", "- [0.001, 0]", "stiffness_curve[0]"},
        BadField{"- [0.02, 200]", "- [0.02, 40]", "stiffness_curve[2]"},
        BadField{"- [0.02, 200]", "- [0.01, 200]", "stiffness_curve[2]"},
        BadField{"- [0.01, 50]", "- [0.01]", "stiffness_curve[1]"},
        BadField{"damping_n_s_m: 20", "damping_n_s_m: -1", "damping_n_s_m"},
        BadField{"friction_mu: 0.7", "friction_mu: 0", "friction_mu"},
        BadField{"pad_radius_m: 0.03", "pad_radius_m: 0", "pad_radius_m"},
        BadField{"  - [0, -0.1, -0.1]", "  - [0, -0.1]", "support_points_m[2]"},
        BadField{"fixed_mass: {mass_kg: 1.0", "fixed_mass: {mass_kg: 0", "fixed_mass.mass_kg"},
        BadField{"position_m: [0, 0.05, -0.09]", "position_m: 3", "fixed_mass.position_m"},
        BadField{"  axis: [0, 1, 0]", "  axis: [0, 0, 0]", "sliding_mass.axis"},
        BadField{"  mass_kg: 0.9", "  mass_kg: 0", "sliding_mass.mass_kg"},
        BadField{"  half_travel_m: 0.05", "  half_travel_m: -1", "sliding_mass.half_travel_m"},
        BadField{"wall_stiffness_n_m: 20000", "wall_stiffness_n_m: 0", "sliding_mass.wall_stiffness_n_m"},
        BadField{"restitution: 0.3", "restitution: 1.5", "sliding_mass.restitution"},
        BadField{"  damping_n_s_m: 0.5", "  damping_n_s_m: -0.5", "sliding_mass.damping_n_s_m"},
        BadField{"friction_mu: 0.7", "friction_mu: 0.7\ncolour: red", "colour"},
        BadField{"friction_mu: 0.7", "friction_mu: 0.7\nfriction_mu: 0.8", "friction_mu"}));

TEST(Objects, UnreadableOrMalformedFiles) {
  try {
    (void)load_object_file("/nonexistent/object.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/object.yaml: ", 0), 0U);
  }
  EXPECT_THROW((void)parse_object_yaml("[1, 2", "x.yaml"), std::runtime_error);
  EXPECT_THROW((void)parse_object_yaml("- 1\n", "x.yaml"), std::runtime_error);
  EXPECT_NO_THROW((void)parse_object_yaml(kGoodYaml, "good.yaml"));
}

}  // namespace
}  // namespace dualarm::config

// `dualarm sim --scenario locate` (sim/locate_sim.hpp): both arms servo by vision to the
// pre-grasp alignment for every Table I object at random reachable placements, the alignment
// judged against the desired poses from the TRUE object pose; and a run repeats bit for bit.
//
// Placements per object in this suite: kPlacements = 1. One locate run renders and detects two
// 640x480 frames per 34 ms of simulated time until aligned (~4-5 s simulated, ~130 frame pairs):
// measured 18-40 s of wall time per run in Release on this shared 2-core host (load ~8), i.e. ~35-60
// min for the 20 placements x 5 objects, and ASan is slower still. So the suite runs one
// random placement per object, and the full sweep runs behind DUALARM_LOCATE_SWEEP=20 or
// scripts/locate_sweep.sh (docs/vision.md, "Visual servoing", has the command and its result).
#include <dualarm/sim/locate_sim.hpp>
#include <dualarm/config/tag_layout.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

namespace dualarm::firmware {
using namespace dualarm::sim;
namespace {

constexpr int kPlacements = 1;

int placements() {
  const char* env = std::getenv("DUALARM_LOCATE_SWEEP");
  if (env == nullptr) return kPlacements;
  const int n = std::atoi(env);
  return n > 0 ? n : kPlacements;
}

LocateSimSummary run(const control::DualArmModel& model, const std::string& object, std::uint64_t seed,
                     double max_time_s = 12.0) {
  LocateSimOptions o;
  o.max_time_s = max_time_s;
  o.object = config::built_in_object(object);
  o.layout = config::built_in_tag_layout(object);
  o.X_BO = random_placement(model, o.object, seed);
  o.seed = seed;
  return run_locate_sim(model, o);
}

class LocateEveryObject : public ::testing::TestWithParam<std::string> {};

TEST_P(LocateEveryObject, AlignsAtRandomReachablePlacements) {
#if defined(DUALARM_SANITIZE)
  // Under ASan + UBSan the instrumented renderer makes one locate run take minutes: the sanitizer
  // suite checks memory safety on one object (and the pinned locate hash, determinism.PinnedScenarioHashes); the Release suite runs
  // every object. Keeps the whole CI run well under its 30 minutes.
  if (GetParam() != "cardboard_box")
    GTEST_SKIP() << "under the sanitizers only the cardboard box runs (every object runs in Release)";
#endif
  const control::DualArmModel model(control::sda10_params());
  const int n = placements();
  double worst_t = 0.0, worst_pos = 0.0, worst_rot = 0.0, wall = 0.0;
  int aligned = 0;
  for (int i = 0; i < n; ++i) {
    const auto seed = static_cast<std::uint64_t>(1000 + i);
    const LocateSimSummary s = run(model, GetParam(), seed);
    wall += s.wall_time_s;
    EXPECT_EQ(s.status, "aligned") << GetParam() << " seed " << seed << " at (" << s.X_BO_true.p.transpose()
                                   << "): errors L " << s.arms[0].pos_err_m * 1e3 << " mm " << s.arms[0].rot_err_rad
                                   << " rad, R " << s.arms[1].pos_err_m * 1e3 << " mm " << s.arms[1].rot_err_rad;
    if (s.status != "aligned") continue;
    ++aligned;
    EXPECT_LT(s.aligned_after_s, 8.0) << seed;
    for (const auto& a : s.arms) {
      EXPECT_LE(a.pos_err_m, 0.002);
      EXPECT_LE(a.rot_err_rad, 0.02);
      worst_pos = std::max(worst_pos, a.pos_err_m);
      worst_rot = std::max(worst_rot, a.rot_err_rad);
    }
    worst_t = std::max(worst_t, s.aligned_after_s);
    EXPECT_GT(s.vision_rate_hz, 10.0);
    EXPECT_GT(s.measurements, 10U);
  }
  std::printf(
      "[ info     ] %s: %d of %d aligned, slowest %.2f s, worst final %.2f mm / %.4f rad, %.1f s wall "
      "per run\n",
      GetParam().c_str(), aligned, n, worst_t, worst_pos * 1e3, worst_rot, wall / n);
}

INSTANTIATE_TEST_SUITE_P(TableI, LocateEveryObject,
                         ::testing::Values("cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"));

// The large ball's two placements that did not align while the object was placed from one plane at
// a time (seeds 1012 and 1014 of the sweep: the estimate 1.0-1.2 mm and 0.007-0.008 rad off, the left
// pad 2.25 / 2.61 mm off for the whole run). With both planes' centres fixing the rotation across
// the squeeze axis (two_plane_object_pose) the estimate is within 0.1 mm and both align.
TEST(Locate, TheLargeBallsHardestPlacementsAlignWithTheTwoPlaneEstimate) {
#if defined(DUALARM_SANITIZE)
  GTEST_SKIP() << "Release only (CI time): under the sanitizers LocateEveryObject runs the same cycle";
#endif
  const control::DualArmModel model(control::sda10_params());
  for (const std::uint64_t seed : {1012U, 1014U}) {
    const LocateSimSummary s = run(model, "large_ball", seed);
    EXPECT_EQ(s.status, "aligned") << seed;
    EXPECT_LT(s.aligned_after_s, 8.0) << seed;
    EXPECT_LT(s.estimate_err_m, 3e-4) << seed;
    EXPECT_LT(s.estimate_err_rad, 2e-3) << seed;
    for (const auto& a : s.arms) EXPECT_LE(a.pos_err_m, 0.002) << seed;
  }
}

// The wrist cameras are the robot config's (camera_intrinsics): a robot whose right camera has
// 1.5x the resolution (960 x 720, f = 825 px) and a little distortion still aligns, so renderer,
// pipeline and servo all use the configured intrinsics (one of them on the defaults would place
// the object wrong by the scale of the image).
TEST(Locate, UsesTheRobotConfigsCameraIntrinsics) {
#if defined(DUALARM_SANITIZE)
  GTEST_SKIP() << "Release only (CI time): a locate run with a 960 x 720 camera";
#endif
  control::RobotModelParams params = control::sda10_params();
  control::CameraIntrinsics& K = params.camera_intrinsics[1];
  K.width_px = 960;
  K.height_px = 720;
  K.fx_px = K.fy_px = 825.0;
  K.cx_px = 479.5;
  K.cy_px = 359.5;
  K.distortion = {-0.05, 0.01, 0.0, 0.0, 0.0};
  const control::DualArmModel model(params);
  const LocateSimSummary s = run(model, "cardboard_box", 1000);
  EXPECT_EQ(s.camera_intrinsics[1].width_px, 960);  // rendered with the configured camera
  EXPECT_EQ(s.camera_intrinsics[1].fx_px, 825.0);
  EXPECT_EQ(s.camera_intrinsics[1].distortion[0], -0.05);
  EXPECT_EQ(s.camera_intrinsics[0].width_px, 640);
  EXPECT_EQ(s.status, "aligned");
  EXPECT_LT(s.estimate_err_m, 5e-4);
  for (const auto& a : s.arms) EXPECT_LE(a.pos_err_m, 0.002);
}

// Placements whose tag planes are out of the cameras' view from the observation pose (outside
// the random range of the sweep): the cardboard box at (0.69, 0, 0.97) and (0.57, 0, 0.90) m. No
// plane is accepted at first, so the tools search (LocateSearch) until one is, then align as
// usual (within the scenario's 12 s; the 8 s aim is for the tested range).
TEST(Locate, SearchFindsPlanesOutOfViewFromTheObservationPose) {
  const control::DualArmModel model(control::sda10_params());
  LocateSimOptions o;
  o.object = config::built_in_object("cardboard_box");
  o.layout = config::built_in_tag_layout("cardboard_box");
#if defined(DUALARM_SANITIZE)
  GTEST_SKIP()
      << "Release only (CI time): under the sanitizers ZeroAllocLocate.SearchWhileNoPlaneIsInView runs the search";
#endif
  const std::vector<control::Vector3d> places{{0.69, 0.0, 0.97}, {0.57, 0.0, 0.90}};
  for (const control::Vector3d& d : places) {
    control::Transform X;
    X.p = d;
    o.X_BO = X;
    const LocateSimSummary s = run_locate_sim(model, o);
    EXPECT_EQ(s.status, "aligned") << d.transpose() << ": " << s.arms[0].pos_err_m << " " << s.arms[1].pos_err_m;
    EXPECT_GE(s.search_legs, 1u) << d.transpose();
    for (const auto& a : s.arms) {
      EXPECT_LE(a.pos_err_m, 0.002);
      EXPECT_LE(a.rot_err_rad, 0.02);
    }
    std::printf("[ info     ] search: object at (%.2f, %.2f, %.2f) m, aligned after %.2f s, %u search legs\n", d.x(),
                d.y(), d.z(), s.aligned_after_s, s.search_legs);
  }
}

TEST(Locate, RandomPlacementsStayInTheirRange) {
  const control::DualArmModel model(control::sda10_params());
  const config::ObjectParams obj = config::built_in_object("cooler");
  const control::Transform X0 = default_placement(model, obj);
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const control::Transform X = random_placement(model, obj, seed);
    const control::Vector3d c0 = X0 * (0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O));
    const control::Vector3d c = X * (0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O));
    EXPECT_LE(std::abs(c.x() - c0.x()), 0.06 + 1e-12);
    EXPECT_LE(std::abs(c.y() - c0.y()), 0.02 + 1e-12);
    EXPECT_LE(std::abs(c.z() - c0.z()), 0.05 + 1e-12);
    EXPECT_LE(control::rotation_angle_between(X.R, X0.R), 15.0 * std::numbers::pi / 180.0 + 1e-12);
    EXPECT_NEAR(X.R.col(2).dot(control::Vector3d::UnitZ()), 1.0, 1e-12);  // upright
  }
}

}  // namespace
}  // namespace dualarm::firmware

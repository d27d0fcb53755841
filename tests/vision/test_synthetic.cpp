// Synthetic images from the simulated wrist camera: the renderer's ground truth against the
// pipeline (corners and the pixel convention, plane pose, vote, flips, rejection, determinism).
#include "scene.hpp"

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/vision/detector.hpp>
#include <dualarm/vision/plane_pose.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

namespace dualarm::vision {
namespace {

using control::Transform;
using hostsim::SimulatedCamera;

constexpr double kDeg = M_PI / 180.0;

struct Rig {
  control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
  control::CameraIntrinsics K = control::default_wrist_camera();
  std::unique_ptr<SimulatedCamera> camera;
  control::GrayFrame frame;

  explicit Rig(const hostsim::CameraEffects& e = {}, std::uint64_t seed = 7,
               const control::CameraIntrinsics* intrinsics = nullptr) {
    if (intrinsics != nullptr) K = *intrinsics;
    camera = std::make_unique<SimulatedCamera>(K, layout, e, seed);
    frame.allocate(K.width_px, K.height_px);
  }
  // Renders the object so that its left plane is at X_CP; returns X_CO.
  Transform show_left_plane(const Transform& X_CP, std::uint32_t sequence = 1) {
    const Transform X_CO = X_CP * layout.planes[0].X_OP.inverse();
    EXPECT_TRUE(camera->render(X_CO, sequence, frame));
    return X_CO;
  }
};

// One detector per decimation for the whole test program (building tag36h11's decode table
// takes ~0.1 s).
std::vector<TagDetection> detect(const control::GrayFrame& f, float decimate = 2.0F) {
  static TagDetector full([] {
    DetectorParams p;
    p.quad_decimate = 1.0F;
    return p;
  }());
  static TagDetector half;
  std::vector<TagDetection> out;
  (decimate == 1.0F ? full : half).detect(ImageView(f), RejectionParams{}, out);
  return out;
}

// Corner errors of the detections against the truth, for the tags fully in the image.
struct CornerStats {
  int tags_in_image = 0;
  int tags_matched = 0;
  Eigen::Vector2d mean_error = Eigen::Vector2d::Zero();
  double worst_px = 0.0;
};

CornerStats corner_stats(const std::vector<hostsim::TagTruth>& truth, const std::vector<TagDetection>& dets) {
  CornerStats s;
  int n = 0;
  for (const auto& t : truth) {
    if (!t.in_image) continue;
    ++s.tags_in_image;
    for (const auto& d : dets) {
      if (d.id != t.id) continue;
      ++s.tags_matched;
      for (std::size_t k = 0; k < 4; ++k) {
        const Eigen::Vector2d e = d.corners_px[k] - t.corners_px[k];
        s.mean_error += e;
        s.worst_px = std::max(s.worst_px, e.norm());
        ++n;
      }
    }
  }
  if (n > 0) s.mean_error /= n;
  return s;
}

// The detector's corners (converted to our convention) land on the renderer's true corners. A
// wrong half-pixel offset in either would show as a bias of 0.5 px in both coordinates. The tags
// are turned 17 deg about the optical axis: edges aligned with the pixel grid leave libapriltag's
// quad fit with a quantisation bias of ~0.2 px (measured), which is not what this test is about.
TEST(Synthetic, DetectedCornersMatchTheTruthSubPixel) {
  Rig rig;
  for (double tilt_deg : {0.0, 30.0, 50.0}) {
    for (float decimate : {1.0F, 2.0F}) {
      const Transform X_CO = rig.show_left_plane(
          test::view_of_plane(0.4, tilt_deg * kDeg, 0.7, 0.01, -0.02, 17.0 * kDeg));
      const CornerStats s = corner_stats(rig.camera->truth(X_CO), detect(rig.frame, decimate));
      EXPECT_EQ(s.tags_in_image, 5) << "tilt " << tilt_deg;  // the left plane's; the right faces away
      EXPECT_EQ(s.tags_matched, 5) << "tilt " << tilt_deg << " decimate " << decimate;
      EXPECT_LT(s.mean_error.norm(), 0.1) << "bias " << s.mean_error.transpose() << " tilt " << tilt_deg;
      EXPECT_LT(s.worst_px, 0.3) << "tilt " << tilt_deg << " decimate " << decimate;
    }
  }
}

// With lens distortion the renderer curves the edges; corners stay close to the true ones.
TEST(Synthetic, CornersWithLensDistortion) {
  control::CameraIntrinsics K = control::default_wrist_camera();
  K.distortion = {-0.12, 0.05, 0.001, -0.0005, 0.0};
  Rig rig({}, 7, &K);
  const Transform X_CO = rig.show_left_plane(test::view_of_plane(0.35, 20 * kDeg, 0.3, 0.06, 0.04));
  const CornerStats s = corner_stats(rig.camera->truth(X_CO), detect(rig.frame, 1.0F));
  EXPECT_EQ(s.tags_matched, s.tags_in_image);
  EXPECT_GE(s.tags_in_image, 5);
  EXPECT_LT(s.worst_px, 0.4);
  // And the pose accounts for the distortion.
  const PlaneEstimate est = estimate_plane(rig.layout.planes[0], 0, detect(rig.frame, 1.0F), K);
  ASSERT_TRUE(est.valid);
  const Transform X_CP_true = X_CO * rig.layout.planes[0].X_OP;
  EXPECT_LT((est.X_CP.p - X_CP_true.p).norm(), 0.002);
  EXPECT_LT(rotation_angle_rad(est.X_CP.R, X_CP_true.R), 1.0 * kDeg);
}

// Each tag's two IPPE solutions: one of them is the true pose (the tag frame's axes and corner
// order agree with OpenCV's object points).
TEST(Synthetic, OneOfTheTwoTagSolutionsIsTheTruth) {
  Rig rig;
  const Transform X_CO = rig.show_left_plane(test::view_of_plane(0.5, 35 * kDeg, 1.2));
  const auto truth = rig.camera->truth(X_CO);
  const auto dets = detect(rig.frame);
  int checked = 0;
  for (const auto& d : dets) {
    for (const auto& t : truth) {
      if (t.id != d.id) continue;
      const double size = rig.layout.planes[0].tag(static_cast<std::size_t>(t.layout_index)).size_m;
      TagPose pose;
      ASSERT_TRUE(solve_tag_pose(d, size, rig.K, pose));
      ASSERT_EQ(pose.num_solutions, 2);
      double best_angle = 10.0;
      double best_dist = 10.0;
      for (std::size_t s = 0; s < 2; ++s) {
        best_angle = std::min(best_angle, rotation_angle_rad(pose.X_CG[s].R, t.X_CG.R));
        best_dist = std::min(best_dist, (pose.X_CG[s].p - t.X_CG.p).norm());
      }
      EXPECT_LT(best_angle, 3.0 * kDeg) << "tag " << d.id;
      EXPECT_LT(best_dist, 0.005) << "tag " << d.id;
      EXPECT_LE(pose.reprojection_rms_px[0], pose.reprojection_rms_px[1]);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5);
}

// The aim of the issue at 0.5 m: voted and refined plane pose within 2 mm and 1 deg, with noise
// and blur, over several tilts; every tag votes.
TEST(Synthetic, PlanePoseAtHalfAMetre) {
  hostsim::CameraEffects e;
  e.noise_sigma = 2.0;
  e.blur_sigma_px = 0.6;
  Rig rig(e);
  std::uint32_t seq = 1;
  for (double tilt_deg : {0.0, 20.0, 40.0, 60.0}) {
    for (double axis : {0.0, 1.0, 2.2}) {
      const Transform X_CP_true = test::view_of_plane(0.5, tilt_deg * kDeg, axis, 0.02, 0.01);
      rig.show_left_plane(X_CP_true, seq++);
      const PlaneEstimate est = estimate_plane(rig.layout.planes[0], 0, detect(rig.frame), rig.K);
      ASSERT_TRUE(est.valid) << "tilt " << tilt_deg;
      // At 60 deg the 3.5 cm supports are foreshortened to ~15 px and some fail to decode.
      EXPECT_GE(est.num_accepted, tilt_deg < 50.0 ? 5 : 3) << "tilt " << tilt_deg << " axis " << axis;
      EXPECT_EQ(est.num_votes, est.num_accepted) << "tilt " << tilt_deg << " axis " << axis;
      EXPECT_TRUE(est.refined);
      EXPECT_LT((est.X_CP.p - X_CP_true.p).norm(), 0.002) << "tilt " << tilt_deg << " axis " << axis;
      EXPECT_LT(rotation_angle_rad(est.X_CP.R, X_CP_true.R), 1.0 * kDeg) << "tilt " << tilt_deg << " axis " << axis;
      EXPECT_GT(est.confidence, 0.5);
      // The target tag's pose follows from the plane's.
      const Transform X_CG_true = X_CP_true * rig.layout.planes[0].target.X_PG();
      EXPECT_LT((est.X_CG_target.p - X_CG_true.p).norm(), 0.002);
    }
  }
}

// Far and nearly fronto-parallel, single tags often pick the mirrored solution; with the target
// and four supports the vote never does (the "no flips with three or more supports").
TEST(Synthetic, VoteNeverFlipsWhereSingleTagsDo) {
  hostsim::CameraEffects e;
  e.noise_sigma = 3.0;
  e.blur_sigma_px = 0.8;
  Rig rig(e, 11);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> tilt(0.0, 12.0 * kDeg);
  std::uniform_real_distribution<double> axis(0.0, 2.0 * M_PI);
  std::uniform_real_distribution<double> off(-0.05, 0.05);
  int single_tag_solutions = 0;
  int single_tag_flips = 0;
  int plane_flips = 0;
  int planes = 0;
  for (std::uint32_t i = 0; i < 40; ++i) {
    const Transform X_CP_true = test::view_of_plane(0.9, tilt(rng), axis(rng), off(rng), off(rng));
    rig.show_left_plane(X_CP_true, i + 1);
    const PlaneEstimate est = estimate_plane(rig.layout.planes[0], 0, detect(rig.frame), rig.K);
    if (!est.valid || est.num_accepted < 4) continue;  // the target and >= 3 supports
    ++planes;
    if (normal_angle_rad(est.X_CP.R, X_CP_true.R) > 5.0 * kDeg) ++plane_flips;
    for (std::size_t k = 0; k < est.num_tags; ++k) {
      const auto& v = est.tags[k];
      const Transform X_CP_single = v.pose.X_CG[0] *
                                    rig.layout.planes[0].tag(static_cast<std::size_t>(v.layout_index)).X_PG().inverse();
      ++single_tag_solutions;
      if (normal_angle_rad(X_CP_single.R, X_CP_true.R) > 5.0 * kDeg) ++single_tag_flips;
    }
  }
  EXPECT_GE(planes, 35);
  EXPECT_EQ(plane_flips, 0);
  // The test is only meaningful where the ambiguity is real.
  EXPECT_GT(single_tag_flips, single_tag_solutions / 20) << single_tag_flips << " of " << single_tag_solutions;
}

// A support tag half outside the image is never used: not detected, or rejected as cut.
TEST(Synthetic, TagCutByTheBorderIsRejected) {
  Rig rig;
  // Shift the plane so that the top-right support (id 2, at (+6, +6) cm) straddles the right edge.
  const Transform X_CO = rig.show_left_plane(test::view_of_plane(0.45, 0.0, 0.0, 0.29 - 0.06, 0.0));
  const auto truth = rig.camera->truth(X_CO);
  bool id2_cut = false;
  for (const auto& t : truth) {
    if (t.id != 2) continue;
    id2_cut = !t.in_image;
    double umax = 0.0;
    for (const auto& c : t.corners_px) umax = std::max(umax, c.x());
    EXPECT_GT(umax, rig.K.width_px - 0.5);  // the scene does what the test says
  }
  ASSERT_TRUE(id2_cut);
  const auto dets = detect(rig.frame);
  for (const auto& d : dets)
    if (d.id == 2) {
      EXPECT_EQ(d.reject, RejectReason::kAtBorder);
    }
  const PlaneEstimate est = estimate_plane(rig.layout.planes[0], 0, dets, rig.K);
  ASSERT_TRUE(est.valid);
  for (std::size_t k = 0; k < est.num_tags; ++k) EXPECT_NE(est.tags[k].id, 2);
}

TEST(Rejection, MarginHammingAndBorderRules) {
  RejectionParams p;
  TagDetection d;
  d.decision_margin = 100.0F;
  d.corners_px = {Eigen::Vector2d(100, 100), Eigen::Vector2d(140, 100), Eigen::Vector2d(140, 60),
                  Eigen::Vector2d(100, 60)};
  apply_rejection(p, 640, 480, d);
  EXPECT_EQ(d.reject, RejectReason::kNone);
  d.decision_margin = p.min_decision_margin - 1.0F;
  apply_rejection(p, 640, 480, d);
  EXPECT_EQ(d.reject, RejectReason::kWeakDecode);
  d.decision_margin = 100.0F;
  d.hamming = p.max_hamming + 1;
  apply_rejection(p, 640, 480, d);
  EXPECT_EQ(d.reject, RejectReason::kHamming);
  d.hamming = 0;
  d.corners_px[1].x() = 639.5 - p.border_margin_px + 0.1;  // just inside the margin band
  apply_rejection(p, 640, 480, d);
  EXPECT_EQ(d.reject, RejectReason::kAtBorder);
  d.corners_px[1].x() = 639.5 - p.border_margin_px - 0.1;
  apply_rejection(p, 640, 480, d);
  EXPECT_EQ(d.reject, RejectReason::kNone);
}

// Same seed and sequence: identical frames; another seed or sequence: different noise.
TEST(Synthetic, RenderingIsDeterministicWithASeed) {
  hostsim::CameraEffects e;
  e.noise_sigma = 4.0;
  e.blur_sigma_px = 0.7;
  e.vignetting = 0.2;
  e.gamma = 2.2;
  Rig a(e, 42);
  Rig b(e, 42);
  Rig c(e, 43);
  const Transform X_CP = test::view_of_plane(0.6, 25 * kDeg, 0.4);
  a.show_left_plane(X_CP, 5);
  b.show_left_plane(X_CP, 5);
  c.show_left_plane(X_CP, 5);
  EXPECT_EQ(a.frame.pixels, b.frame.pixels);
  EXPECT_NE(a.frame.pixels, c.frame.pixels);
  b.show_left_plane(X_CP, 6);
  EXPECT_NE(a.frame.pixels, b.frame.pixels);
}

// The whole-pixel shortcut of the supersampled renderer never changes a pixel: frames with it and
// with every sample evaluated are bit-identical, for plain and distorted lenses, tags turned on
// their sheet, close (sheet over the border, across cell edges) and far views, 2 to 4 samples.
TEST(Synthetic, WholePixelShortcutGivesTheSameFrames) {
  struct Case {
    int supersample;
    bool distorted, yawed;
    double d_min_m, d_max_m;
  };
  for (const Case& c : {Case{2, false, false, 0.25, 0.9}, Case{3, true, false, 0.2, 0.7},
                        Case{4, false, true, 0.3, 0.8}, Case{2, true, true, 0.12, 0.35}}) {
    hostsim::CameraEffects e;
    e.supersample = c.supersample;
    control::CameraIntrinsics K = control::default_wrist_camera();
    if (c.distorted) {
      K.distortion[0] = -0.12;
      K.distortion[1] = 0.03;
    }
    control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
    if (c.yawed)
      for (auto& plane : layout.planes) {
        plane.target.yaw_rad = 0.3;
        if (!plane.support.empty()) plane.support[0].yaw_rad = -0.7;
      }
    SimulatedCamera fast(K, layout, e, 3);
    SimulatedCamera every_sample(K, layout, e, 3);
    every_sample.set_whole_pixel_shortcut(false);
    control::GrayFrame a, b;
    a.allocate(K.width_px, K.height_px);
    b.allocate(K.width_px, K.height_px);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (std::uint32_t i = 1; i <= 6; ++i) {
      const double d = c.d_min_m + (c.d_max_m - c.d_min_m) * uni(rng);
      const Transform X_CP = test::view_of_plane(d, 60 * kDeg * uni(rng), 2 * M_PI * uni(rng),
                                                 0.2 * d * (uni(rng) - 0.5), 0.2 * d * (uni(rng) - 0.5),
                                                 2 * M_PI * uni(rng));
      const Transform X_CO = X_CP * layout.planes[0].X_OP.inverse();
      ASSERT_TRUE(fast.render(X_CO, i, a));
      ASSERT_TRUE(every_sample.render(X_CO, i, b));
      EXPECT_EQ(a.pixels, b.pixels) << "supersample " << c.supersample << " distorted " << c.distorted << " yawed "
                                    << c.yawed << " view " << i << " at " << d << " m";
    }
  }
}

// Gain and vignetting act as documented: a darker corner, a brighter frame.
TEST(Synthetic, GainAndVignetting) {
  hostsim::CameraEffects e;
  e.vignetting = 0.5;
  Rig rig(e);
  rig.show_left_plane(test::view_of_plane(5.0, 0.0));  // tiny and central: background elsewhere
  const double centre = rig.frame.at(320, 240);
  const double corner = rig.frame.at(0, 0);
  EXPECT_NEAR(corner / 255.0, 0.35 * 0.5, 0.01);
  (void)centre;
  e.vignetting = 0.0;
  e.gain = 2.0;
  Rig bright(e);
  bright.show_left_plane(test::view_of_plane(5.0, 0.0));
  EXPECT_NEAR(bright.frame.at(0, 0) / 255.0, 0.7, 0.01);
}

// The CameraSource side: frames only after a scene, one per period, with time and sequence.
TEST(SimulatedCameraSource, GrabFollowsTheSceneAndTheFrameRate) {
  Rig rig;
  EXPECT_EQ(rig.camera->grab(rig.frame, 0), control::CameraStatus::kNoFrame);
  control::GrayFrame wrong;
  wrong.allocate(320, 240);
  EXPECT_EQ(rig.camera->grab(wrong, 0), control::CameraStatus::kWrongSize);
  const Transform X_CO = test::view_of_plane(0.5, 0.2) * rig.layout.planes[0].X_OP.inverse();
  rig.camera->set_scene(X_CO, 1'000'000'000);
  ASSERT_EQ(rig.camera->grab(rig.frame, 0), control::CameraStatus::kOk);
  EXPECT_EQ(rig.frame.sequence, 1U);
  EXPECT_EQ(rig.frame.t_ns, 1'000'000'000);
  rig.camera->set_scene(X_CO, 1'010'000'000);  // 10 ms later: within the 33 ms period
  EXPECT_EQ(rig.camera->grab(rig.frame, 0), control::CameraStatus::kNoFrame);
  rig.camera->set_scene(X_CO, 1'040'000'000);
  ASSERT_EQ(rig.camera->grab(rig.frame, 0), control::CameraStatus::kOk);
  EXPECT_EQ(rig.frame.sequence, 2U);
  EXPECT_EQ(detect(rig.frame).size(), 5U);
}

}  // namespace
}  // namespace dualarm::vision

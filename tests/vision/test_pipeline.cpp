// The pipeline thread, its queue to the cycle, the age rule, pose composition in the base frame
// and the V4L2 camera's error path.
#include "scene.hpp"

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/spsc_ring.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/vision/pipeline.hpp>
#include <dualarm/vision/v4l2_camera.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace dualarm::vision {
namespace {

using control::Transform;
constexpr double kDeg = M_PI / 180.0;

TEST(SpscRing, FifoBoundedAndSafeAcrossThreads) {
  control::SpscRing<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push(i));
  EXPECT_FALSE(q.try_push(99));  // full: refused, nothing overwritten
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.try_pop(v));

  control::SpscRing<std::uint64_t, 64> big;
  constexpr std::uint64_t kN = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN;)
      if (big.try_push(i)) ++i;
  });
  std::uint64_t expected = 0;
  std::uint64_t x = 0;
  while (expected < kN)
    if (big.try_pop(x)) {
      ASSERT_EQ(x, expected);
      ++expected;
    }
  producer.join();
}

TEST(ResultReader, KeepsTheNewestAndDropsStaleResults) {
  ResultQueue q;
  ResultReader reader(100'000'000);  // 100 ms
  EXPECT_EQ(reader.update(q, 0), ReadStatus::kNone);
  EXPECT_FALSE(reader.has_current(0));
  VisionResult r;
  r.t_capture_ns = 1'000'000'000;
  r.sequence = 1;
  ASSERT_TRUE(q.try_push(r));
  r.t_capture_ns = 1'050'000'000;
  r.sequence = 2;
  ASSERT_TRUE(q.try_push(r));
  EXPECT_EQ(reader.update(q, 1'120'000'000), ReadStatus::kFresh);  // 1 is 120 ms old: dropped
  EXPECT_EQ(reader.latest().sequence, 2U);
  EXPECT_EQ(reader.dropped_stale(), 1U);
  EXPECT_TRUE(reader.has_current(1'150'000'000));
  EXPECT_FALSE(reader.has_current(1'150'000'001));  // ages out without a new one
  r.t_capture_ns = 1'100'000'000;
  r.sequence = 3;
  ASSERT_TRUE(q.try_push(r));
  EXPECT_EQ(reader.update(q, 1'300'000'000), ReadStatus::kStale);
  EXPECT_EQ(reader.latest().sequence, 2U);
}

TEST(FlangePoseHistory, NearestInTime) {
  FlangePoseHistory<4> h;
  Transform X;
  EXPECT_FALSE(h.at(0, control::Arm::kLeft, X));
  for (int i = 0; i < 6; ++i) {
    std::array<Transform, 2> X_BF{};
    X_BF[0].p.x() = i;
    X_BF[1].p.x() = -i;
    h.push(i * 2'000'000, X_BF);
  }
  EXPECT_FALSE(h.at(3'000'000, control::Arm::kLeft, X));  // older than the 4 kept (4..10 ms)
  ASSERT_TRUE(h.at(6'900'000, control::Arm::kLeft, X));
  EXPECT_EQ(X.p.x(), 3.0);
  ASSERT_TRUE(h.at(50'000'000, control::Arm::kRight, X));
  EXPECT_EQ(X.p.x(), -5.0);
}

// The object in the base frame from the left wrist camera at the SDA10's home configuration:
// forward kinematics, the camera mount and the plane estimate compose to the true pose.
TEST(Composition, ObjectAndTargetInTheBaseFrame) {
  const control::DualArmModel model(control::sda10_params());
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  const auto arm = control::Arm::kLeft;
  const Transform X_BF = kin.X_BF[static_cast<std::size_t>(control::arm_index(arm))];
  const Transform X_FC = model.X_FC(arm);
  const control::TagLayout layout = config::built_in_tag_layout("plastic_tub");
  const Transform X_CP = test::view_of_plane(0.5, 20 * kDeg, 0.5);
  const Transform X_BO_true = X_BF * X_FC * X_CP * layout.planes[0].X_OP.inverse();

  hostsim::SimulatedCamera camera(control::default_wrist_camera(), layout);
  control::GrayFrame frame;
  frame.allocate(640, 480);
  const Transform X_BC = X_BF * X_FC;
  ASSERT_LE((X_BC.p - kin.X_BC[0].p).norm(), 1e-12);  // the model's own camera pose agrees
  ASSERT_TRUE(camera.render(X_BC.inverse() * X_BO_true, 1, frame));
  FrameProcessor proc(camera.intrinsics(), layout, PipelineParams{});
  VisionResult r;
  proc.process(frame, r);
  ASSERT_TRUE(r.planes[0].valid);
  EXPECT_FALSE(r.planes[1].valid);  // the right contact faces away
  EXPECT_EQ(r.planes[0].voter_mask, 0x1FU);
  const Transform X_BO = object_in_base(X_BF, X_FC, r.planes[0].X_CP, layout.planes[0].X_OP);
  EXPECT_LT((X_BO.p - X_BO_true.p).norm(), 0.002);
  EXPECT_LT(rotation_angle_rad(X_BO.R, X_BO_true.R), 1.0 * kDeg);
  const Transform X_BG = target_in_base(X_BF, X_FC, r.planes[0].X_CG_target);
  const Transform X_BG_true = X_BO_true * layout.planes[0].X_OP * layout.planes[0].target.X_PG();
  EXPECT_LT((X_BG.p - X_BG_true.p).norm(), 0.002);
}

// The thread: results appear in the queue with the scene's capture time and a correct pose.
TEST(CameraPipeline, DeliversResultsThroughTheQueue) {
  const control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
  hostsim::SimulatedCamera camera(control::default_wrist_camera(), layout);
  const Transform X_CP_true = test::view_of_plane(0.45, 25 * kDeg, 0.3);
  const Transform X_CO = X_CP_true * layout.planes[0].X_OP.inverse();
  PipelineParams params;
  params.arm = control::Arm::kRight;
  CameraPipeline pipeline(camera, layout, params);
  pipeline.start();
  ResultReader reader(10'000'000'000);
  std::int64_t t_ns = 5'000'000'000;
  int fresh = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (fresh < 3 && std::chrono::steady_clock::now() < deadline) {
    camera.set_scene(X_CO, t_ns);
    t_ns += 40'000'000;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (reader.update(pipeline.results(), t_ns) == ReadStatus::kFresh) {
      ++fresh;
      const VisionResult& r = reader.latest();
      EXPECT_EQ(r.arm, control::Arm::kRight);
      EXPECT_LT(r.t_capture_ns, t_ns);
      EXPECT_EQ((r.t_capture_ns - 5'000'000'000) % 40'000'000, 0);  // a scene time, as set
      ASSERT_TRUE(r.planes[0].valid);
      EXPECT_LT((r.planes[0].X_CP.p - X_CP_true.p).norm(), 0.002);
      EXPECT_EQ(r.planes[0].num_votes, 5);
    }
  }
  pipeline.stop();
  EXPECT_EQ(fresh, 3);
  const PipelineStats s = pipeline.stats();
  EXPECT_GE(s.frames, 3U);
  EXPECT_EQ(s.grab_errors, 0U);
}

TEST(V4l2Camera, NonexistentDeviceGivesAClearError) {
  V4l2CameraParams p;
  p.device = "/dev/video_dualarm_nonexistent";
  try {
    V4l2Camera cam(p);
    FAIL() << "opened a nonexistent device";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/dev/video_dualarm_nonexistent"), std::string::npos) << what;
    EXPECT_NE(what.find("cannot open"), std::string::npos) << what;
  }
  p.device = "/dev/null";  // exists, is a character device, is not a camera
  EXPECT_THROW(V4l2Camera{p}, std::runtime_error);
  p.device = "/etc/hostname";
  EXPECT_THROW(V4l2Camera{p}, std::runtime_error);
  p.device = "/dev/video0";
  p.width_px = 1280;  // the calibration is for 640 x 480
  EXPECT_THROW(V4l2Camera{p}, std::runtime_error);
}

}  // namespace
}  // namespace dualarm::vision

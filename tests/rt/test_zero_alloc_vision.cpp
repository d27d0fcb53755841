// The cycle stays allocation- and lock-free with vision running: a camera pipeline thread renders,
// detects and estimates (allocating on its own thread), while every control cycle publishes the
// camera's scene, records the flange poses, drains the result queue with the age rule and places
// the object in the base frame at capture time.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/firmware/executive.hpp>
#include <dualarm/firmware/runner.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>
#include <dualarm/vision/pipeline.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace dualarm::rt_test {
namespace {

using control::Transform;

TEST(ZeroAllocVision, CycleWithTheVisionPipelineRunning) {
  const control::DualArmModel model(control::sda10_params());
  hostsim::PlantParams plant;
  plant.noise_std_rad = 1e-5;
  hostsim::SimulatedRobot robot(model, plant, model.q_home());
  firmware::CycleOptions options;
  options.control.period_s = plant.period_s;
  firmware::CycleCore core(model, robot, options.stale_cycles_max, nullptr);
  firmware::ControlCycle cycle(core, options.control);
  ASSERT_TRUE(core.initialize());
  cycle.start();
  control::KinematicsData kin0;
  control::forward_kinematics(model, model.q_home(), kin0);
  control::TaskTarget hold;
  hold.X_BT = kin0.X_BT;
  cycle.set_target(hold);

  // The box 0.5 m in front of the left wrist camera at home, its left plane facing it.
  const control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
  Transform X_CP;
  X_CP.R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  X_CP.R = X_CP.R * Eigen::AngleAxisd(0.3, control::Vector3d::UnitX()).toRotationMatrix();
  X_CP.p = control::Vector3d(0.0, 0.0, 0.5);
  const Transform X_BO_true = kin0.X_BC[0] * X_CP * layout.planes[0].X_OP.inverse();

  hostsim::SimulatedCamera camera(control::default_wrist_camera(), layout);
  vision::CameraPipeline pipeline(camera, layout, vision::PipelineParams{});
  vision::ResultReader reader(2'000'000'000);  // lockstep runs ~4x faster than the wall clock here
  vision::FlangePoseHistory<1024> history;
  const Transform X_FC = model.X_FC(control::Arm::kLeft);

  std::uint64_t fresh = 0;
  std::uint64_t placed = 0;
  double worst_error_m = 0.0;
  const auto per_cycle = [&](const firmware::CycleClock& clock) {
    (void)cycle.step(clock, false);
    const firmware::ControlCycle& c = cycle;
    const auto t_ns = static_cast<std::int64_t>(c.cycles()) * 2'000'000;
    const control::KinematicsData& kin = c.kinematics();
    history.push(t_ns, kin.X_BF);
    camera.set_scene(kin.X_BC[0].inverse() * X_BO_true, t_ns);
    if (reader.update(pipeline.results(), t_ns) == vision::ReadStatus::kFresh) {
      ++fresh;
      const vision::VisionResult& r = reader.latest();
      Transform X_BF;
      if (r.planes[0].valid && history.at(r.t_capture_ns, control::Arm::kLeft, X_BF)) {
        const Transform X_BO = vision::object_in_base(X_BF, X_FC, r.planes[0].X_CP, layout.planes[0].X_OP);
        worst_error_m = std::max(worst_error_m, (X_BO.p - X_BO_true.p).norm());
        ++placed;
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));  // let the pipeline keep up
    return true;
  };

  // Warm-up (first touches) outside tracking, with the pipeline already running.
  pipeline.start();
  firmware::LockstepRunOptions lo;
  lo.period_s = plant.period_s;
  lo.max_cycles = 200;
  ASSERT_EQ(firmware::run_lockstep(lo, per_cycle), 200U);
  lo.max_cycles = 4000;
  reset_first_event();
  AllocationCounts counts;
  std::uint64_t n = 0;
  {
    ScopedAllocationTracking t;
    n = firmware::run_lockstep(lo, per_cycle);
    counts = t.stop();
  }
  pipeline.stop();
  EXPECT_TRUE(counts.clean()) << "malloc " << counts.malloc_calls << " new " << counts.new_calls << " free "
                              << counts.free_calls << " delete " << counts.delete_calls << " mutex "
                              << counts.mutex_locks;
  if (!counts.clean()) print_first_event(stderr);
  EXPECT_EQ(n, 4000U);
  // Vision really ran meanwhile and its results were right.
  EXPECT_GE(fresh, 5U);
  EXPECT_GE(placed, 5U);
  EXPECT_LT(worst_error_m, 0.003);
  EXPECT_GE(pipeline.stats().frames, fresh);
  std::printf(
      "[ info     ] %llu cycles with vision: %llu fresh results, object placed %llu times, worst "
      "position error %.2f mm, %llu frames processed\n",
      static_cast<unsigned long long>(n), static_cast<unsigned long long>(fresh),
      static_cast<unsigned long long>(placed), worst_error_m * 1e3,
      static_cast<unsigned long long>(pipeline.stats().frames));
}

}  // namespace
}  // namespace dualarm::rt_test

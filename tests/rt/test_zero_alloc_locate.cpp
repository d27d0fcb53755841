// The visual-servoing cycle (firmware/locate_cycle.hpp, LocateCycle) stays allocation- and lock-free
// with both wrist cameras' pipelines running: each cycle publishes the cameras' scenes, reads both
// result queues (age rule), places the object in B at capture time, filters it, computes the
// desired poses and the three potentials, solves and commands. The pipeline threads allocate on
// their own threads only.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/firmware/executive.hpp>
#include <dualarm/sim/locate_sim.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>
#include <dualarm/config/tag_layout.hpp>
#include <dualarm/vision/pipeline.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

namespace dualarm::rt_test {
namespace {

using control::Arm;
using control::Transform;

TEST(ZeroAllocLocate, ServoCycleWithBothCameraPipelinesRunning) {
  const control::DualArmModel model(control::sda10_params());
  const config::ObjectParams object = config::built_in_object("cardboard_box");
  const control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
  const Transform X_BO = sim::random_placement(model, object, 3);
  hostsim::PlantParams plant;
  plant.noise_std_rad = 1e-5;
  hostsim::SimulatedRobot robot(model, plant, sim::observation_pose(model, 0.12));
  const control::CameraIntrinsics K = control::default_wrist_camera();
  hostsim::CameraEffects fx;
  fx.supersample = 1;  // the property is the cycle's, not the image's: the cheapest frames
  std::array<std::unique_ptr<hostsim::SimulatedCamera>, 2> cameras;
  std::array<std::unique_ptr<vision::CameraPipeline>, 2> pipelines;
  for (Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    cameras[a] = std::make_unique<hostsim::SimulatedCamera>(K, layout, fx, 5 + a, 30.0);
    vision::PipelineParams pp;
    pp.arm = arm;
    pipelines[a] = std::make_unique<vision::CameraPipeline>(*cameras[a], layout, pp);
  }
  control::TaskControlParams cp;
  cp.period_s = plant.period_s;
  // Lockstep runs faster than the wall clock here: a generous age bound keeps results usable.
  firmware::CycleCore core(model, robot, firmware::CycleOptions{}.stale_cycles_max, nullptr);
  firmware::LocateCycle cycle(core, layout, firmware::servo_object(model, object, layout), control::VisualServoParams{},
                              cp, {K, K}, firmware::LocateGate{}, 2'000'000'000);
  ASSERT_TRUE(core.initialize());
  cycle.start();

  std::uint64_t n = 0, published = 0;
  int faults = 0;
  bool vision_stalled = false;
  // A new scene every 34 cycles (68 ms, 15 Hz: half the cameras' rate, half the sanitizer
  // build's rendering). The pipelines render and detect
  // while the cycle keeps stepping; the cycle waits only when a pipeline is more than two frames
  // behind, so that vision keeps pace with simulated time however slow the host (ASan, a loaded
  // CI machine) and the servo sees the same frame rate everywhere.
  const auto run = [&](std::uint64_t cycles) {
    for (std::uint64_t i = 0; i < cycles; ++i, ++n) {
      const auto t_ns = static_cast<std::int64_t>(n) * 2'000'000;
      if (n % 34 == 0) {
        const auto w0 = std::chrono::steady_clock::now();
        const auto behind = [&](const vision::CameraPipeline& p) {
          const vision::PipelineStats st = p.stats();
          return st.pushed + st.queue_full + 2 < published;
        };
        for (auto& p : pipelines)
          while (behind(*p) && !vision_stalled) {
            std::this_thread::sleep_for(std::chrono::microseconds(200));
            vision_stalled = std::chrono::steady_clock::now() - w0 > std::chrono::seconds(20);
          }
        const control::KinematicsData& kin = cycle.kinematics();
        for (std::size_t a = 0; a < 2; ++a) cameras[a]->set_scene(kin.X_BC[a].inverse() * X_BO, t_ns);
        ++published;
      }
      firmware::CycleClock clock;
      clock.n = n;
      clock.t_ns = t_ns;
      clock.t_s = static_cast<double>(t_ns) * 1e-9;
      const firmware::LocateCycleResult r = cycle.step(clock, pipelines[0]->results(), pipelines[1]->results(), false);
      if (r.fault != firmware::CycleFault::kNone) ++faults;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  };
  for (auto& p : pipelines) p->start();
  run(100);  // warm-up (first touches), the pipelines already running
  reset_first_event();
  AllocationCounts counts;
  const std::uint64_t before = cycle.measurements();
  const std::uint64_t fresh_before = cycle.fresh_results();
  const std::array<control::Vector3d, 2> p0{cycle.kinematics().X_BT[0].p, cycle.kinematics().X_BT[1].p};
  {
    ScopedAllocationTracking t;
    run(3000);
    counts = t.stop();
  }
  for (auto& p : pipelines) p->stop();
  EXPECT_TRUE(counts.clean()) << "malloc " << counts.malloc_calls << " new " << counts.new_calls << " free "
                              << counts.free_calls << " delete " << counts.delete_calls << " mutex "
                              << counts.mutex_locks;
  if (!counts.clean()) print_first_event(stderr);
  EXPECT_EQ(faults, 0);
  EXPECT_FALSE(vision_stalled) << "a pipeline delivered nothing for 20 s";
  // Vision really fed the servo meanwhile, and the servo moved the arms toward the object.
  EXPECT_GE(cycle.fresh_results() - fresh_before, 10U);
  EXPECT_GE(cycle.measurements() - before, 3U);
  EXPECT_TRUE(cycle.filter().valid());
  for (std::size_t a = 0; a < 2; ++a) EXPECT_GT((cycle.kinematics().X_BT[a].p - p0[a]).norm(), 0.05) << a;
  EXPECT_LT(std::max(cycle.terms().pos_err_m[0], cycle.terms().pos_err_m[1]), 0.05);
  std::printf(
      "[ info     ] 3000 servo cycles with two pipelines: %llu fresh results, %llu plane measurements used, "
      "tools moved %.0f / %.0f mm, final errors against the estimate %.2f / %.2f mm\n",
      static_cast<unsigned long long>(cycle.fresh_results() - fresh_before),
      static_cast<unsigned long long>(cycle.measurements() - before),
      (cycle.kinematics().X_BT[0].p - p0[0]).norm() * 1e3, (cycle.kinematics().X_BT[1].p - p0[1]).norm() * 1e3,
      cycle.terms().pos_err_m[0] * 1e3, cycle.terms().pos_err_m[1] * 1e3);
}

// Nothing in view: after LocateSearch::delay_s the cycle moves the tools through the search
// offsets, still without allocation or lock.
TEST(ZeroAllocLocate, SearchWhileNoPlaneIsInView) {
  const control::DualArmModel model(control::sda10_params());
  const config::ObjectParams object = config::built_in_object("cardboard_box");
  const control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
  hostsim::PlantParams plant;
  hostsim::SimulatedRobot robot(model, plant, sim::observation_pose(model, 0.12));
  const control::CameraIntrinsics K = control::default_wrist_camera();
  control::TaskControlParams cp;
  cp.period_s = plant.period_s;
  firmware::CycleCore core(model, robot, firmware::CycleOptions{}.stale_cycles_max, nullptr);
  firmware::LocateCycle cycle(core, layout, firmware::servo_object(model, object, layout), control::VisualServoParams{},
                              cp, {K, K});
  ASSERT_TRUE(core.initialize());
  cycle.start();
  std::array<vision::ResultQueue, 2> empty;
  const control::Vector3d p0 = cycle.kinematics().X_BT[0].p;
  int faults = 0, searching = 0;
  const auto run = [&](std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t n = from; n < to; ++n) {
      firmware::CycleClock clock;
      clock.n = n;
      clock.t_ns = static_cast<std::int64_t>(n) * 2'000'000;
      clock.t_s = static_cast<double>(clock.t_ns) * 1e-9;
      const firmware::LocateCycleResult r = cycle.step(clock, empty[0], empty[1], false);
      if (r.fault != firmware::CycleFault::kNone) ++faults;
      if (r.searching) ++searching;
    }
  };
  run(0, 500);  // past the delay: the first search leg under way (first touches)
  reset_first_event();
  AllocationCounts counts;
  {
    ScopedAllocationTracking t;
    run(500, 4000);
    counts = t.stop();
  }
  EXPECT_TRUE(counts.clean()) << "malloc " << counts.malloc_calls << " new " << counts.new_calls << " mutex "
                              << counts.mutex_locks;
  if (!counts.clean()) print_first_event(stderr);
  EXPECT_EQ(faults, 0);
  EXPECT_GT(searching, 3000);
  EXPECT_GE(cycle.search_legs(), 2u);  // offsets reached and left
  EXPECT_FALSE(cycle.filter().valid());
  EXPECT_GT((cycle.kinematics().X_BT[0].p - p0).norm(), 0.02);  // the tools did move
}

}  // namespace
}  // namespace dualarm::rt_test

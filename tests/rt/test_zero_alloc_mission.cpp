// The whole scenario's cycle (firmware/mission.hpp, MissionCycle) stays allocation- and lock-free
// through every state of Fig. 11 and every transition the supervisor commits: locate with both
// camera pipelines running, approach, squeeze, lift, home, the operator's teleoperation, pause,
// resume, home, release and exit, with the operator thread feeding the gesture queue. The pipeline
// threads allocate on their own threads only.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/sim/builtin_operator.hpp>
#include <dualarm/sim/mission_sim.hpp>
#include <dualarm/hostsim/grasp_world.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <memory>
#include <thread>

namespace dualarm::rt_test {
namespace {

using control::Arm;
using control::MissionState;

TEST(ZeroAllocMission, EveryStateAndTransitionWithAllThreadsRunning) {
  const control::DualArmModel model(control::sda10_params());
  const config::ObjectParams object = config::built_in_object("cardboard_box");
  const control::TagLayout layout = config::built_in_tag_layout("cardboard_box");
  const control::Transform X_BO = firmware::default_placement(model, object);
  hostsim::GraspWorldParams wp;
  hostsim::GraspWorld world(model, object, wp, sim::observation_pose(model, 0.12), X_BO);

  firmware::GraspCycleOptions copt;
  for (Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    copt.X_FS[a] = world.X_FS(arm);
    copt.tools[a] = world.tool_load(arm);
  }
  copt.cycle.control.period_s = wp.plant.period_s;
  copt.monitor.period_s = wp.plant.period_s;
  copt.approach_speed_m_s = 0.006;
  firmware::MissionParams mp;
  mp.X_BO_home = X_BO;
  mp.X_BO_home.p.z() += mp.lift_m;
  mp.table_z_m = X_BO.p.z();

  const control::CameraIntrinsics K = control::default_wrist_camera();
  hostsim::CameraEffects fx;
  fx.supersample = 1;
  std::array<std::unique_ptr<hostsim::SimulatedCamera>, 2> cameras;
  std::array<std::unique_ptr<vision::CameraPipeline>, 2> pipelines;
  for (Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    cameras[a] = std::make_unique<hostsim::SimulatedCamera>(K, layout, fx, 5 + a, 30.0);
    vision::PipelineParams pp;
    pp.arm = arm;
    pp.idle_sleep_ns = 200'000;
    pipelines[a] = std::make_unique<vision::CameraPipeline>(*cameras[a], layout, pp);
  }
  hostsim::SimulatedOperator op(hostsim::parse_operator_script(sim::kBuiltInMissionOperatorYaml, "built-in"));
  vision::OperatorPipeline operator_thread;
  auto ring = std::make_unique<firmware::TelemetryRing>();
  firmware::MissionCycle cycle(model, world, world, layout, firmware::servo_object(model, object, layout),
                               control::VisualServoParams{}, copt, {K, K}, mp, ring.get());
  ASSERT_TRUE(cycle.initialize());
  for (auto& p : pipelines) p->start();
  operator_thread.start();

  std::array<vision::ResultQueue, 2> to_cycle;
  vision::OperatorQueue op_to_cycle;
  firmware::TelemetryRow row;
  std::uint64_t published = 0, submitted = 0, rows = 0;
  std::int64_t op_t0 = -1;
  std::array<bool, control::kNumMissionStates> visited{};
  firmware::CycleClock clock;
  clock.period_us = 2000.0;
  control::SkeletonFrame frame;
  AllocationCounts counts;
  std::uint64_t n = 0;
  {
    ScopedAllocationTracking t;
    for (; n < 60'000 && !cycle.supervisor().finished(); ++n) {
      const auto t_ns = static_cast<std::int64_t>(n) * 2'000'000;
      const MissionState s = cycle.supervisor().state();
      visited[static_cast<std::size_t>(s)] = true;
      if (s == MissionState::kLocate && n % 17 == 0) {
        // Publish the scene, wait until both pipelines delivered it (no allocation: a spin).
        for (std::size_t a = 0; a < 2; ++a)
          cameras[a]->set_scene(cycle.locate().kinematics().X_BC[a].inverse() * world.physics().X_BO(), t_ns);
        ++published;
        for (auto& p : pipelines) {
          while (p->stats().pushed + p->stats().queue_full < published) std::this_thread::yield();
          vision::VisionResult r;
          while (p->results().try_pop(r))
            (void)to_cycle[static_cast<std::size_t>(control::arm_index(r.arm))].try_push(r);
        }
      }
      if (op_t0 < 0 && s == MissionState::kReady) op_t0 = t_ns;
      if (op_t0 >= 0) {
        op.advance_to(t_ns - op_t0);
        while (op.read(frame) == control::LinkStatus::kOk) {
          frame.t_capture_ns += op_t0;
          if (operator_thread.submit(frame)) ++submitted;
        }
        while (operator_thread.processed() < submitted) std::this_thread::yield();
        vision::OperatorCommand c;
        while (operator_thread.commands().try_pop(c)) (void)op_to_cycle.try_push(c);
      }
      clock.n = n;
      clock.t_s = static_cast<double>(n) * 0.002;
      clock.t_ns = t_ns;
      cycle.set_truth(world.physics().X_BO());
      (void)cycle.step(clock, to_cycle[0], to_cycle[1], op_to_cycle, true);
      while (ring->try_pop(row)) ++rows;  // the logger's side, inline: no file I/O here
    }
    counts = t.stop();
  }
  for (auto& p : pipelines) p->stop();
  operator_thread.stop();
  EXPECT_TRUE(counts.clean()) << "malloc " << counts.malloc_calls << " new " << counts.new_calls << " free "
                              << counts.free_calls << " delete " << counts.delete_calls << " mutex "
                              << counts.mutex_locks;
  if (!counts.clean()) print_first_event(stderr);
  // It really went through the whole scenario.
  EXPECT_EQ(cycle.supervisor().state(), MissionState::kExit) << control::to_string(cycle.supervisor().state());
  for (MissionState s : {MissionState::kLocate, MissionState::kApproach, MissionState::kSqueeze, MissionState::kLift,
                         MissionState::kHome, MissionState::kReady, MissionState::kTeleop, MissionState::kPause,
                         MissionState::kRelease, MissionState::kReleased})
    EXPECT_TRUE(visited[static_cast<std::size_t>(s)]) << control::to_string(s);
  EXPECT_GT(cycle.operator_commands(), 500u);
  EXPECT_EQ(rows, n);
  std::printf("[ info     ] %llu mission cycles, %u transitions, %llu operator commands, %llu frames published\n",
              static_cast<unsigned long long>(n), cycle.supervisor().transitions(),
              static_cast<unsigned long long>(cycle.operator_commands()), static_cast<unsigned long long>(published));
}

}  // namespace
}  // namespace dualarm::rt_test

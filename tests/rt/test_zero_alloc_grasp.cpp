// The grasp cycle is real-time safe: the `dualarm sim --scenario setpoints --object plastic_bucket`
// stack (GraspWorld + GraspCycle + a live TelemetryLogger), driven through approach, squeeze, lift,
// weight latch and a 36-degree rotation target, makes no heap allocation, no free and takes no
// mutex on the cycle thread; nor does it while injected faults (friction drop, stale F/T sensor)
// make the grasp monitors latch. GraspWorld::write advances the plant, the object physics and the
// F/T sensors, so the whole simulated world runs inside the tracked region too.
// STYLE.md sec. 4; the interposer is tests/rt/alloc_interposer.cpp.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/control/grasp_monitor.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>
#include <dualarm/firmware/mission_factory.hpp>
#include <dualarm/firmware/telemetry.hpp>
#include <dualarm/hostsim/grasp_world.hpp>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>

namespace dualarm::rt_test {
namespace {

using control::Arm;
using control::GraspFault;
using control::kArms;
using control::Transform;
using control::Vector3d;
using firmware::CycleFault;
using firmware::GraspCycle;
using firmware::GraspCycleOptions;
using firmware::GraspCycleResult;
using firmware::GraspPhase;
using firmware::TelemetryRing;

double deg(double d) { return d * std::numbers::pi / 180.0; }

Transform rotated(const Transform& X, const Vector3d& axis_B, double angle_rad, const Vector3d& shift_B) {
  return Transform{Eigen::AngleAxisd(angle_rad, axis_B).toRotationMatrix() * X.R, X.p + shift_B};
}

// The grasp phase alone on the world of `--scenario setpoints --object plastic_bucket` with the
// CLI's defaults: the built-in model and object, the object between the pads at home with a 15 mm
// gap, the grasp's options by the factory's rule (grasp_cycle_options: the world's sensor frames
// and tool loads, gravity, the plant's period, K_f = 8e-4 capped by the object's stiffness), a
// TelemetryRing with a live TelemetryLogger writing a CSV. (The mission's own sequence runs under
// the interposer in test_zero_alloc_mission.cpp; this one drives the phase's commands directly.)
struct GraspStack {
  static constexpr double kGapM = 0.015;

  explicit GraspStack(const char* name)
      : model(control::sda10_params()),
        object(config::built_in_object("plastic_bucket")),
        X_BO0(initial_object_pose(model, object)),
        world(std::make_unique<hostsim::GraspWorld>(model, object, world_params, model.q_home(), X_BO0)),
        options(make_options(*world, object, world_params)),
        ring(std::make_unique<TelemetryRing>()),
        log_path(temp_csv(name)),
        logger(std::make_unique<firmware::TelemetryLogger>(*ring, log_path.string())),
        core(std::make_unique<firmware::CycleCore>(model, *world, options.cycle.stale_cycles_max, ring.get())),
        cycle(std::make_unique<GraspCycle>(*core, *world, options)) {
    if (!core->initialize()) throw std::runtime_error("the simulated robot gave no measurement");
    cycle->start();
  }
  ~GraspStack() {
    logger->stop();
    std::error_code ec;
    std::filesystem::remove(log_path, ec);
  }
  GraspStack(const GraspStack&) = delete;
  GraspStack& operator=(const GraspStack&) = delete;

  static Transform initial_object_pose(const control::DualArmModel& m, const config::ObjectParams& obj) {
    control::KinematicsData kin;
    control::forward_kinematics(m, m.q_home(), kin);
    const Vector3d mid = 0.5 * (kin.X_BT[0].p + kin.X_BT[1].p);
    const Vector3d c_mid_O = 0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O);
    const double span_pads = (kin.X_BT[0].p - kin.X_BT[1].p).norm();
    const double span_obj = config::contact_distance_m(obj);
    if (span_obj + 2.0 * kGapM > span_pads + 1e-9 || span_obj < 0.1)
      throw std::invalid_argument(obj.name + " does not fit between the pads at home");
    return Transform{control::Matrix3d::Identity(), mid - c_mid_O};
  }

  static GraspCycleOptions make_options(const hostsim::GraspWorld& w, const config::ObjectParams& obj,
                                        const hostsim::GraspWorldParams& wp) {
    // The options by the rule every mission gets them (firmware/mission_factory.hpp).
    GraspCycleOptions base;
    base.squeeze.gain_m_s_n = 8e-4;  // `dualarm sim`'s --squeeze-gain default
    std::array<firmware::FtMount, control::kNumArms> mounts{};
    for (Arm arm : kArms) mounts[static_cast<std::size_t>(control::arm_index(arm))] = {w.X_FS(arm), w.tool_load(arm)};
    config::GraspSettings settings;
    settings.g_B = wp.physics.gravity_B;
    return firmware::grasp_cycle_options(base, obj, mounts, settings, wp.plant.period_s, true);
  }

  double period_s() const noexcept { return world_params.plant.period_s; }

  std::uint64_t stop_logger() {
    logger->stop();
    return logger->rows_written();
  }

  control::DualArmModel model;
  config::ObjectParams object;
  hostsim::GraspWorldParams world_params{};
  Transform X_BO0;
  std::unique_ptr<hostsim::GraspWorld> world;
  GraspCycleOptions options;
  std::unique_ptr<TelemetryRing> ring;
  std::filesystem::path log_path;
  std::unique_ptr<firmware::TelemetryLogger> logger;
  std::unique_ptr<firmware::CycleCore> core;
  std::unique_ptr<GraspCycle> cycle;
};

// A script of the phase's commands (the steps the mission's sequence takes, in the order of its
// cycle), cut down to the first set-point of `setpoints` (Fig. 19: the object turned 36 deg about x
// and raised 8 cm from the lift pose), then held. Fixed-size state only: it runs under tracking.
struct GraspScript {
  enum class Stage : std::uint8_t { kWait, kApproach, kSqueeze, kLift, kMotion };

  explicit GraspScript(GraspStack& s) : stack(&s) {}

  // Before the step of cycle n (script, set_truth, step, script).
  void before_step(double t) noexcept {
    GraspCycle& c = *stack->cycle;
    if (stage == Stage::kWait && t >= 0.2) {
      c.start_approach(stack->X_BO0);
      stage = Stage::kApproach;
    } else if (stage == Stage::kApproach && c.phase() == GraspPhase::kGrasp) {
      grasped = true;
      t_grasp_s = t;
      stage = Stage::kSqueeze;
    }
  }

  void after_step(double t, const GraspCycleResult& r) noexcept {
    GraspCycle& c = *stack->cycle;
    ++cycles;
    if (r.phase == GraspPhase::kGrasp) ++grasp_cycles;
    if (r.grasp_fault) ++grasp_fault_cycles;
    if (r.base.fault != CycleFault::kNone) ++cycle_fault_cycles;
    const Transform X_true = stack->world->physics().X_BO();
    z_max = std::max(z_max, X_true.p.z());
    if (stage == Stage::kSqueeze) {
      const bool ok = std::abs(r.squeeze.e_L_n) < 1.0 && std::abs(r.squeeze.e_R_n) < 1.0;
      settle_since = ok ? (settle_since < 0.0 ? t : settle_since) : -1.0;
      if ((settle_since >= 0.0 && t - settle_since >= 0.3) || t - t_grasp_s > 4.0) {
        X_lift = c.object_estimate();
        X_lift.p.z() += 0.10;
        c.set_object_target(X_lift);
        t_lift_s = t;
        stage = Stage::kLift;
      }
    } else if (stage == Stage::kLift) {
      if (!lifted && c.object_estimate().p.z() > X_lift.p.z() - 0.08) {
        c.set_lifted(true);
        lifted = true;
      }
      if (r.object_position_error_m < 0.003 && latch_at < 0.0) latch_at = t + 0.3;
      if (latch_at >= 0.0 && t >= latch_at) {
        c.latch_weight();
        latched = true;
        X_rot = rotated(X_lift, Vector3d::UnitX(), deg(36.0), Vector3d(0.0, 0.0, 0.08));
        c.set_object_target(X_rot);
        stage = Stage::kMotion;
      }
    } else if (stage == Stage::kMotion) {
      ++motion_cycles;
      const bool here = r.object_position_error_m < 0.003 && r.object_rotation_error_rad < 0.01;
      if (here) {
        if (t_reached_s < 0.0) t_reached_s = t;
        ++reached_cycles;
      }
      max_true_rotation_rad = std::max(max_true_rotation_rad, control::rotation_angle_between(X_true.R, X_lift.R));
    }
  }

  GraspStack* stack;
  Stage stage = Stage::kWait;
  bool grasped = false, lifted = false, latched = false;
  double t_grasp_s = -1.0, t_lift_s = -1.0, t_reached_s = -1.0;
  double settle_since = -1.0, latch_at = -1.0;
  double z_max = -1e9, max_true_rotation_rad = 0.0;
  Transform X_lift{}, X_rot{};
  std::uint64_t cycles = 0, grasp_cycles = 0, motion_cycles = 0, reached_cycles = 0;
  std::uint64_t grasp_fault_cycles = 0, cycle_fault_cycles = 0;
};

// Faults applied from inside the tracked region, as `dualarm sim`'s --fault slip@T and ft-stale@T.
struct FaultPlan {
  std::uint64_t slip_at = 0;   ///< absolute cycle: world.physics().set_friction_scale(0.1)
  std::uint64_t stale_at = 0;  ///< absolute cycle: world.sensor(kLeft).set_stale(true)
};

// Steps cycles [first, first + count) with the script (and the faults, if any), with the lockstep
// runner's back-pressure so that the logger keeps up and every row is written.
void run_cycles(GraspStack& s, GraspScript& script, std::uint64_t first, std::uint64_t count,
                const FaultPlan* faults) noexcept {
  firmware::CycleClock clock;
  clock.period_us = s.period_s() * 1e6;
  for (std::uint64_t n = first; n < first + count; ++n) {
    const double t = static_cast<double>(n) * s.period_s();
    if (faults != nullptr) {
      if (n == faults->slip_at) s.world->physics().set_friction_scale(0.1);
      if (n == faults->stale_at) s.world->sensor(Arm::kLeft).set_stale(true);
    }
    script.before_step(t);
    while (s.ring->size() >= TelemetryRing::capacity()) std::this_thread::yield();
    clock.t_s = t;
    s.cycle->set_truth(s.world->physics().X_BO());
    const GraspCycleResult r = s.cycle->step(clock, false);
    script.after_step(t, r);
  }
}

constexpr std::uint64_t kNominalCycles = 12000;  // 24 s: grasp, lift, latch, 36 deg, hold
constexpr std::uint64_t kFaultCycles = 2000;     // 4 s
constexpr std::uint64_t kSlipAfter = 200;        // friction drop 0.4 s into the fault run
constexpr std::uint64_t kStaleAfter = 1000;      // left sensor stops 2 s into the fault run

TEST(ZeroAllocGrasp, SetpointsScenarioThenInjectedFaults) {
  ASSERT_TRUE(mutex_interposed()) << "the interposer is not installed: nothing would be counted";
  GraspStack s("setpoints");
  GraspScript script(s);
  const double z0 = s.world->physics().X_BO().p.z();
  const auto wall0 = std::chrono::steady_clock::now();

  // 1. The scenario from cycle 0 (hold, approach, contact, squeeze, lift, latch, rotation), all tracked.
  reset_first_event();
  AllocationCounts c;
  {
    ScopedAllocationTracking t;
    run_cycles(s, script, 0, kNominalCycles, nullptr);
    c = t.stop();
  }
  expect_clean(c, "GraspCycle::step + GraspWorld (setpoints, plastic_bucket)");
  const double z1 = s.world->physics().X_BO().p.z();
  std::printf(
      "[ info     ] nominal: %llu cycles; grasp at %.2f s, lift at %.2f s, 36 deg reached at %.2f s; "
      "object z %+.1f mm (max %+.1f mm), true rotation %.1f deg, weight %.2f N\n",
      static_cast<unsigned long long>(kNominalCycles), script.t_grasp_s, script.t_lift_s, script.t_reached_s,
      (z1 - z0) * 1e3, (script.z_max - z0) * 1e3, script.max_true_rotation_rad * 180.0 / std::numbers::pi,
      s.cycle->weight_estimate_n());
  std::printf("[ info     ] squeeze gain K_f %.3g m/s/N after the factory's stiffness cap of 8e-4\n",
              s.options.squeeze.gain_m_s_n);
  EXPECT_EQ(script.cycles, kNominalCycles);
  EXPECT_EQ(s.cycle->cycles(), kNominalCycles);
  EXPECT_TRUE(script.grasped);
  EXPECT_EQ(s.cycle->phase(), GraspPhase::kGrasp);
  EXPECT_GT(script.grasp_cycles, kNominalCycles / 2);
  EXPECT_TRUE(script.lifted);
  EXPECT_TRUE(script.latched);
  EXPECT_EQ(script.stage, GraspScript::Stage::kMotion);
  EXPECT_GT(z1 - z0, 0.05) << "the object was not lifted";
  EXPECT_GT(script.t_reached_s, 0.0) << "the 36 deg target was never reached";
  EXPECT_GT(script.max_true_rotation_rad, deg(30.0)) << "the true object did not turn";
  EXPECT_EQ(script.grasp_fault_cycles, 0u);
  EXPECT_FALSE(s.cycle->grasp_faults().any());
  EXPECT_EQ(script.cycle_fault_cycles, 0u);
  EXPECT_EQ(s.cycle->fault(), CycleFault::kNone);
  EXPECT_EQ(s.cycle->telemetry_dropped(), 0u);

  // 2. Injected faults from inside the tracked region: the monitors latch, still nothing allocates.
  FaultPlan faults;
  faults.slip_at = kNominalCycles + kSlipAfter;
  faults.stale_at = kNominalCycles + kStaleAfter;
  reset_first_event();
  {
    ScopedAllocationTracking t;
    run_cycles(s, script, kNominalCycles, kFaultCycles, &faults);
    c = t.stop();
  }
  expect_clean(c, "GraspCycle::step + GraspWorld with injected faults");
  const control::GraspFaults& gf = s.cycle->grasp_faults();
  const double t_slip = static_cast<double>(faults.slip_at) * s.period_s();
  const double t_stale = static_cast<double>(faults.stale_at) * s.period_s();
  std::printf(
      "[ info     ] faults: slip %s (%s) %.1f ms after the friction drop; ft_stale %s %.1f ms after the "
      "sensor stopped; contact_lost %s; cycle fault %s\n",
      gf[GraspFault::kSlip] ? "latched" : "not latched", control::to_string(gf.slip_cause),
      (gf.t_detected(GraspFault::kSlip) - t_slip) * 1e3, gf[GraspFault::kFtStale] ? "latched" : "not latched",
      (gf.t_detected(GraspFault::kFtStale) - t_stale) * 1e3, gf[GraspFault::kContactLost] ? "yes" : "no",
      firmware::to_string(s.cycle->fault()));
  EXPECT_EQ(script.cycles, kNominalCycles + kFaultCycles);
  ASSERT_TRUE(gf[GraspFault::kSlip]);
  EXPECT_GE(gf.t_detected(GraspFault::kSlip), t_slip);
  EXPECT_LT(gf.t_detected(GraspFault::kSlip), t_stale) << "slip must be seen before the sensor goes stale";
  ASSERT_TRUE(gf[GraspFault::kFtStale]);
  EXPECT_GE(gf.t_detected(GraspFault::kFtStale), t_stale);
  EXPECT_LT(gf.t_detected(GraspFault::kFtStale), t_stale + 0.05);
  EXPECT_GT(script.grasp_fault_cycles, 0u);

  // Telemetry: every row of both runs reached the file (header + rows).
  const std::uint64_t rows = s.stop_logger();
  EXPECT_EQ(rows, kNominalCycles + kFaultCycles);
  EXPECT_EQ(s.cycle->telemetry_dropped(), 0u);
  EXPECT_EQ(count_lines(s.log_path), 1 + kNominalCycles + kFaultCycles);
  std::printf("[ info     ] %llu telemetry rows; %.2f s wall for %llu cycles\n", static_cast<unsigned long long>(rows),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(),
              static_cast<unsigned long long>(kNominalCycles + kFaultCycles));
}

}  // namespace
}  // namespace dualarm::rt_test

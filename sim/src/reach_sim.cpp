#include <dualarm/sim/reach_sim.hpp>

#include <dualarm/firmware/runner.hpp>

#include <chrono>
#include <exception>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>

namespace dualarm::sim {
using namespace dualarm::firmware;

using control::Arm;
using control::kArms;

control::TaskTarget default_target(const control::DualArmModel& model) {
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  control::TaskTarget target;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    const double side = arm == Arm::kLeft ? 1.0 : -1.0;
    const control::Matrix3d turn = (Eigen::AngleAxisd(side * 0.15, control::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.1, control::Vector3d::UnitY()))
                                       .toRotationMatrix();
    target.X_BT[a].R = turn * kin.X_BT[a].R;
    target.X_BT[a].p = kin.X_BT[a].p + control::Vector3d(0.06, side * 0.03, 0.10);
  }
  return target;
}

namespace {

// Tracks convergence; runs on the cycle thread (no allocation).
struct ConvergenceTracker {
  double period_s;
  double tol_p, tol_r, settle_s, max_duration_s;
  std::FILE* progress;
  double in_tol_since = -1.0;
  double max_err_in_tol = 0.0;
  std::uint64_t velocity_limited = 0, position_limited = 0;
  double next_progress_s = 1.0;

  bool operator()(const ControlCycle& cycle, const CycleResult& r) noexcept {
    const double t = static_cast<double>(cycle.cycles()) * period_s;
    const bool ok = r.pos_err_m[0] <= tol_p && r.pos_err_m[1] <= tol_p && r.rot_err_rad[0] <= tol_r &&
                    r.rot_err_rad[1] <= tol_r;
    if (cycle.last_output().velocity_scale < 1.0) ++velocity_limited;
    if (cycle.last_output().position_limited) ++position_limited;
    if (ok) {
      if (in_tol_since < 0.0) {
        in_tol_since = t;
        max_err_in_tol = 0.0;
      }
      max_err_in_tol = std::max({max_err_in_tol, r.pos_err_m[0], r.pos_err_m[1]});
    } else {
      in_tol_since = -1.0;
    }
    if (progress != nullptr && t + 1e-9 >= next_progress_s) {
      std::fprintf(
          progress,
          "[sim] t = %5.1f s  position error L %7.2f mm  R %7.2f mm  rotation error L %6.4f rad  R %6.4f rad%s\n", t,
          r.pos_err_m[0] * 1e3, r.pos_err_m[1] * 1e3, r.rot_err_rad[0], r.rot_err_rad[1],
          ok ? "  (within tolerance)" : "");
      next_progress_s += 1.0;
    }
    if (r.fault != CycleFault::kNone) return false;
    if (in_tol_since >= 0.0 && t - in_tol_since >= settle_s) return false;
    return t < max_duration_s;
  }
};

}  // namespace

SimSummary run_sim(const control::DualArmModel& model, const SimOptions& options) {
  if (!(options.max_duration_s > 0.0)) throw std::invalid_argument("max_duration_s: must be positive");
  if (!(options.settle_s >= 0.0)) throw std::invalid_argument("settle_s: must be non-negative");
  const control::Vector15d q0 = options.q0.value_or(model.q_home());
  hostsim::SimulatedRobot robot(model, options.plant, q0);
  auto ring = std::make_unique<TelemetryRing>();
  std::unique_ptr<TelemetryLogger> logger;
  if (!options.log_path.empty()) logger = std::make_unique<TelemetryLogger>(*ring, options.log_path);

  std::unique_ptr<WireRig> rig;
  if (options.wire) {
    WireRigOptions wo = options.wire_options;
    wo.period_s = options.plant.period_s;
    rig = std::make_unique<WireRig>(robot, nullptr, wo);
  }
  const bool realtime = options.realtime || options.wire;
  CycleOptions cycle_options = options.cycle;
  cycle_options.control.period_s = options.plant.period_s;
  if (options.wire) cycle_options.stale_cycles_max = static_cast<int>(options.wire_options.loss_cycles);
  CycleCore core(model, rig ? rig->link() : static_cast<control::RobotLink&>(robot), cycle_options.stale_cycles_max,
                 logger ? ring.get() : nullptr);
  ControlCycle cycle(core, cycle_options.control);
  const auto start = [&] {
    if (!core.initialize())
      throw std::runtime_error(rig ? "the robot link gave no measurement" : "the simulated robot gave no measurement");
    cycle.start();
    cycle.set_target(options.target);
  };
  // With --wire the link is connected on the cycle thread, after its real-time set-up (mlockall
  // and friends take long enough to trip the robot's watchdog if the session were already open).
  if (!rig) start();

  ConvergenceTracker tracker{options.plant.period_s, options.tolerance_position_m, options.tolerance_rotation_rad,
                             options.settle_s,       options.max_duration_s,       options.progress};
  const bool log_compute = realtime;
  const auto step = [&](const CycleClock& clock) noexcept { return tracker(cycle, cycle.step(clock, log_compute)); };
  const auto max_cycles = static_cast<std::uint64_t>(std::ceil(options.max_duration_s / options.plant.period_s)) + 1;

  SimSummary s;
  s.realtime = realtime;
  const auto wall0 = std::chrono::steady_clock::now();
  if (realtime) {
    // The cycle gets its own thread, set up for real time (policy decides warn or refuse).
    run_on_cycle_thread(options.realtime_request, [&](const RealtimeReport& report) {
      for (const auto& st : report.steps) {
        s.realtime_setup += std::string(to_string(st.step)) + ": " + to_string(st.status) +
                            (st.detail.empty() ? "" : " (" + st.detail + ")") + "\n";
      }
      if (report.any_failed() && !report.refused()) {
        std::fprintf(stderr, "dualarm sim: warning: real-time set-up incomplete (%s); continuing without it\n",
                     report.first_failure().c_str());
      }
      if (report.refused()) {
        s.realtime_refused = true;
        s.fault = "realtime_refused: " + report.first_failure();
        return;
      }
      if (rig) {
        rig->start();  // connects the HSC link (throws on timeout)
        start();
      }
      RealtimeRunOptions ro;
      ro.period_s = options.plant.period_s;
      ro.max_cycles = max_cycles;
      s.cycles = run_realtime(ro, core.timing(), step);
    });
  } else {
    LockstepRunOptions lo;
    lo.period_s = options.plant.period_s;
    lo.max_cycles = max_cycles;
    lo.ring = logger ? ring.get() : nullptr;
    s.cycles = run_lockstep(lo, step);
  }
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (rig) {
    rig->stop();
    s.wire = true;
    s.wire_summary = rig->summary();
  }
  if (logger) {
    logger->stop();
    s.telemetry_written = logger->rows_written();
  }

  s.simulated_time_s = static_cast<double>(s.cycles) * options.plant.period_s;
  if (!s.realtime_refused) s.fault = to_string(cycle.fault());
  s.converged = cycle.fault() == CycleFault::kNone && tracker.in_tol_since >= 0.0 &&
                s.simulated_time_s - tracker.in_tol_since >= options.settle_s - 1e-9;
  s.time_to_converge_s = tracker.in_tol_since;
  s.max_error_after_converge_m = tracker.max_err_in_tol;
  control::KinematicsData kin;
  control::forward_kinematics(model, cycle.q_measured(), kin);
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    s.final_error[a].position_error_m = (kin.X_BT[a].p - options.target.X_BT[a].p).norm();
    s.final_error[a].rotation_error_rad = control::rotation_angle_between(kin.X_BT[a].R, options.target.X_BT[a].R);
  }
  s.telemetry_dropped = cycle.telemetry_dropped();
  s.velocity_limited_cycles = tracker.velocity_limited;
  s.position_limited_cycles = tracker.position_limited;
  const TimingStats& t = cycle.timing();
  s.compute_p50_us = t.compute.percentile_us(50.0);
  s.compute_p99_us = t.compute.percentile_us(99.0);
  s.compute_max_us = static_cast<double>(t.compute.max_ns()) * 1e-3;
  if (realtime) {
    s.deadline_misses = t.misses;
    s.deadline_late = t.late;
    s.wake_p50_us = t.wake.percentile_us(50.0);
    s.wake_p99_us = t.wake.percentile_us(99.0);
    s.wake_max_us = static_cast<double>(t.wake.max_ns()) * 1e-3;
    s.period_min_us = static_cast<double>(t.period.min_ns()) * 1e-3;
    s.period_max_us = static_cast<double>(t.period.max_ns()) * 1e-3;
  }
  return s;
}

}  // namespace dualarm::sim

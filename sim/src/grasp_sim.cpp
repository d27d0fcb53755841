#include <dualarm/sim/grasp_sim.hpp>

#include <dualarm/firmware/mission_factory.hpp>
#include <dualarm/firmware/runner.hpp>

#include <dualarm/config/grasp_settings.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>

namespace dualarm::sim {
using namespace dualarm::firmware;

using control::Arm;
using control::kArms;
using control::Transform;
using control::Vector3d;

namespace {

double deg(double d) { return d * std::numbers::pi / 180.0; }

Transform rotated(const Transform& X, const Vector3d& axis_B, double angle_rad, const Vector3d& shift_B) {
  return Transform{Eigen::AngleAxisd(angle_rad, axis_B).toRotationMatrix() * X.R, X.p + shift_B};
}

constexpr double kSinusoidDurationS = 45.0;

// The motion after lift, per scenario (targets of the object frame in B).
std::vector<ObjectWaypoint> motion_plan(const std::string& scenario, const Transform& X_lift) {
  const Vector3d ex = Vector3d::UnitX();
  std::vector<ObjectWaypoint> w;
  if (scenario == "grasp") {
    w.push_back({X_lift, 2.0});
  } else if (scenario == "setpoints") {  // Fig. 19
    w = setpoints_waypoints(X_lift);
  } else if (scenario == "tilt") {  // Fig. 21: one sensor ends up carrying most of the weight
    w = {{rotated(X_lift, ex, deg(35.0), Vector3d::Zero()), 3.0},
         {rotated(X_lift, ex, deg(60.0), Vector3d::Zero()), 12.0}};
  } else if (scenario == "sinusoid") {  // Fig. 22: the sinusoid law of run_grasp_sim
    w = {{X_lift, kSinusoidDurationS}};
  } else {
    throw std::invalid_argument("--scenario '" + scenario + "': one of grasp, setpoints, tilt, sinusoid");
  }
  return w;
}

}  // namespace

void apply_due_world_faults(hostsim::GraspWorld& world, std::vector<InjectedFault>& pending, double t_s) {
  for (auto it = pending.begin(); it != pending.end();) {
    if (t_s + 1e-12 < it->t_s) {
      ++it;
      continue;
    }
    if (it->kind == "slip") world.physics().set_friction_scale(0.1);
    else if (it->kind == "crush") world.physics().set_stiffness_scale(6.0);
    else if (it->kind == "ft-stale") world.sensor(Arm::kLeft).set_stale(true);
    else if (it->kind == "robot-silent") world.set_silent(true);
    else if (it->kind == "object-gone") {
      // Someone takes the object away: it is put down 3 m in front, out of the arms' reach.
      control::Transform X = world.physics().X_BO();
      X.p.x() += 3.0;
      world.physics().reset(X);
    } else if (it->kind == "ft-nan") {
      // The left sensor's samples turn non-finite. In lockstep no driver stands between the sensor
      // and the cycle (the RDT and CAN drivers drop such samples), so the cycle itself must keep
      // them from the robot.
      world.sensor(Arm::kLeft).set_bias(control::Vector6d::Constant(std::numeric_limits<double>::quiet_NaN()));
    } else if (it->kind == "ft-bias") {
      control::Vector6d b = control::Vector6d::Zero();
      b[5] = 15.0;
      world.sensor(Arm::kLeft).set_bias(b);
    }
    it = pending.erase(it);
  }
}

std::vector<ObjectWaypoint> setpoints_waypoints(const Transform& X_lift) {
  const Vector3d ex = Vector3d::UnitX(), ez = Vector3d::UnitZ();
  const Transform a = rotated(X_lift, ex, deg(36.0), Vector3d(0.0, 0.0, 0.08));
  const Transform b = rotated(a, ex, deg(-72.0), Vector3d(0.0, 0.04, 0.0));
  const Transform c = rotated(X_lift, ez, deg(25.0), Vector3d(0.0, -0.06, -0.06));
  return {{a, 6.0}, {b, 7.0}, {c, 6.0}};
}

GraspSimSummary run_grasp_sim(const control::DualArmModel& model, const GraspSimOptions& o) {
  GraspSimSummary s;
  s.scenario = o.scenario;
  s.object = o.object.name;
  const std::vector<ObjectWaypoint> probe = motion_plan(o.scenario, Transform{});  // validates the name
  (void)probe;

  // Place the object between the pads at home: its left contact a gap in front of the left pad.
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  const Vector3d mid = 0.5 * (kin.X_BT[0].p + kin.X_BT[1].p);
  const Vector3d c_mid_O = 0.5 * (o.object.contacts[0].p_O + o.object.contacts[1].p_O);
  const double span_pads = (kin.X_BT[0].p - kin.X_BT[1].p).norm();
  const double span_obj = config::contact_distance_m(o.object);
  if (span_obj + 2.0 * o.gap_m > span_pads + 1e-9 || span_obj < 0.1)
    throw std::invalid_argument(o.object.name + ": contact distance " + std::to_string(span_obj) +
                                " m does not fit between the pads at home (" + std::to_string(span_pads) + " m)");
  Transform X_BO0{control::Matrix3d::Identity(), mid - c_mid_O};

  hostsim::GraspWorld world(model, o.object, o.world, model.q_home(), X_BO0);

  // World faults are applied to the world at their time: here in lockstep, on the simulator's
  // thread with --wire. Wire faults go to the rig.
  std::vector<InjectedFault> pending, wire_faults;
  for (const auto& f : o.faults) (is_wire_fault(f.kind) ? wire_faults : pending).push_back(f);
  if (!wire_faults.empty() && !o.wire)
    throw std::invalid_argument("--fault " + wire_faults.front().kind + ": a wire fault needs --wire");
  for (const auto& f : pending) {
    if (o.wire && f.kind == "robot-silent")
      throw std::invalid_argument("--fault robot-silent is the lockstep fault; with --wire use hsc-stop");
    if (o.wire && f.kind == "ft-nan")
      throw std::invalid_argument(
          "--fault ft-nan is a lockstep fault (over the wire the drivers drop non-finite samples)");
  }
  const auto apply_world_faults = [&world](std::vector<InjectedFault>& list, double t) {
    apply_due_world_faults(world, list, t);
  };
  std::unique_ptr<WireRig> rig;
  std::vector<InjectedFault> sim_pending;  // owned by the simulator thread while it runs
  hostsim::TripleBuffer<Transform> truth;  // the object's true pose, simulator -> cycle (logs only)
  if (o.wire) {
    WireRigOptions wo = o.wire_options;
    wo.faults = wire_faults;
    wo.period_s = o.world.plant.period_s;
    sim_pending = pending;
    pending.clear();
    rig = std::make_unique<WireRig>(world, &world, wo, [&world, &sim_pending, &truth, &apply_world_faults](double t) {
      apply_world_faults(sim_pending, t);
      truth.write(world.physics().X_BO());
    });
  }
  // The mission, from the one factory (as `dualarm run` and the whole scenario build it): its
  // grasp sequence (approach, squeeze, lift, home) is the one every scenario runs. The object's
  // pose is known (the pads start facing its contacts, gap_m out), so locate is skipped; after
  // the lift the scenario's motion runs from the home pose, where the lift ends.
  MissionOptions mo;
  mo.grasp = o.cycle;
  mo.settings.g_B = o.world.physics.gravity_B;
  mo.settings.auto_squeeze_gain = o.auto_squeeze_gain;
  mo.compensation = o.compensation;
  mo.period_s = o.world.plant.period_s;
  mo.stale_cycles_max = o.wire ? static_cast<int>(o.wire_options.loss_cycles) : o.cycle.cycle.stale_cycles_max;
  mo.approach_speed_min_m_s = 0.0;  // the pads start 15 mm out: the grasp's own 4 mm/s
  mo.mission.X_BO_known = X_BO0;
  mo.table_z_m = X_BO0.p.z();
  MissionDevices devices;
  devices.robot = rig ? &rig->link() : static_cast<control::RobotLink*>(&world);
  devices.ft = rig ? &rig->ft() : static_cast<control::FtSource*>(&world);
  for (Arm arm : kArms)
    devices.ft_mounts[static_cast<std::size_t>(control::arm_index(arm))] = {world.X_FS(arm), world.tool_load(arm)};
  devices.cameras = {model.camera_intrinsics(Arm::kLeft), model.camera_intrinsics(Arm::kRight)};

  auto ring = std::make_unique<TelemetryRing>();
  std::unique_ptr<TelemetryLogger> logger;
  if (!o.log_path.empty()) logger = std::make_unique<TelemetryLogger>(*ring, o.log_path);
  Mission mission = make_mission(model, o.object, control::TagLayout{}, mo, devices, logger ? ring.get() : nullptr);
  MissionCycle& cycle = *mission.cycle;
  const auto start = [&] {
    if (!cycle.initialize())
      throw std::runtime_error(rig ? "the robot link gave no measurement" : "the simulated robot gave no measurement");
  };
  if (!rig) start();

  const double dt = o.world.plant.period_s;
  const double t_max = 90.0;
  ObjectPlan plan(motion_plan(o.scenario, mission.params.X_BO_home));
  double next_progress = 1.0, sq_sum = 0.0, sq_max = 0.0, stop_at = -1.0, ready_at = -1.0;
  std::uint64_t sq_n = 0;
  bool done = false;
  const double first_fault_t = o.faults.empty() ? -1.0 : o.faults.front().t_s;
  std::array<vision::ResultQueue, control::kNumArms> no_vision;
  vision::OperatorQueue no_operator;

  auto realtime_timing_stats = std::make_unique<TimingStats>();  // with --wire: the runner's
  TimingStats& realtime_timing = *realtime_timing_stats;
  const auto wall0 = std::chrono::steady_clock::now();
  Transform X_BO_truth = world.physics().X_BO();
  std::uint64_t n0 = 0;  // with --wire: the simulator's tick when the loop starts
  double cycle_fault_t = -1.0, timed_out_at = -1.0;
  const bool sinusoid = o.scenario == "sinusoid";
  using control::MissionState;
  // One cycle of the scenario: the world's faults (lockstep), the mission, the motion after the
  // lift, the statistics. @return false when the scenario is over.
  const auto scenario_cycle = [&](const CycleClock& runner_clock) {
    CycleClock clock = runner_clock;
    clock.period_us = dt * 1e6;
    double t = clock.t_s;
    if (rig) {
      // The wall clock paces the cycle. The script's time is the simulator's (the world's), so
      // fault onsets and detections share one time base whatever deadlines the cycle missed.
      if (runner_clock.n == 0) n0 = rig->simulator_ticks();
      t = static_cast<double>(std::max(n0, rig->simulator_ticks())) * dt;
      (void)truth.read(X_BO_truth);
    } else {
      apply_world_faults(pending, t);  // the world, not the controller, is changed
      X_BO_truth = world.physics().X_BO();
    }
    clock.t_s = t;
    clock.t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    cycle.set_truth(X_BO_truth);
    // The state this cycle runs in (what its telemetry row carries as sup_state).
    const MissionState state = cycle.supervisor().state();
    const MissionStep ms = cycle.step(clock, no_vision[0], no_vision[1], no_operator, rig != nullptr);
    if (state == MissionState::kSqueeze && !s.grasped) {
      s.grasped = true;
      s.t_grasp_s = t;
    }
    if (state == MissionState::kLift && s.t_lift_s < 0.0) s.t_lift_s = t;
    if (state == MissionState::kHome) s.lifted = true;
    // The motion after the lift, from the home pose, once the object is held there.
    if (state == MissionState::kReady && !done) {
      if (ready_at < 0.0) ready_at = t;
      if (sinusoid) {
        // Fig. 22: a slow sinusoid (the paper's impacts came about 22 s apart), here 15 degrees
        // about the forward axis with a 20 s period, so the ball rolls from wall to wall.
        const double tau = t - ready_at;
        cycle.set_object_goal(rotated(mission.params.X_BO_home, Vector3d::UnitX(),
                                      deg(15.0) * std::sin(2.0 * std::numbers::pi * tau / 20.0), Vector3d::Zero()));
        done = tau > kSinusoidDurationS;
      } else {
        done = plan.update(cycle, t);
        if (plan.timed_out() && timed_out_at < 0.0) timed_out_at = t;
      }
      s.completed = done && !plan.timed_out();
    }
    // The squeeze error while carried (lift, home, the motion), as the whole scenario's summary
    // and the report's window count it.
    const bool carried = state == MissionState::kLift || state == MissionState::kHome || state == MissionState::kReady;
    if (carried && ms.grasp.phase == GraspPhase::kGrasp && !done) {
      for (double e : {ms.grasp.squeeze.e_L_n, ms.grasp.squeeze.e_R_n}) {
        sq_sum += e * e;
        sq_max = std::max(sq_max, std::abs(e));
        ++sq_n;
      }
    }
    if (o.progress != nullptr && t + 1e-9 >= next_progress) {
      std::fprintf(
          o.progress,
          "[sim %s] t = %5.1f s  %-8s squeeze L %6.2f N R %6.2f N (set %5.1f / %5.1f)  object error %6.2f mm\n",
          o.scenario.c_str(), t, control::to_string(state), ms.grasp.squeeze.f_L_n, ms.grasp.squeeze.f_R_n,
          ms.grasp.setpoints.f_L_n, ms.grasp.setpoints.f_R_n, ms.grasp.object_position_error_m * 1e3);
      next_progress += 1.0;
    }
    // A loop break ends the run 0.2 s later (so the log shows the aftermath).
    if (ms.grasp.base.fault != CycleFault::kNone && cycle_fault_t < 0.0) cycle_fault_t = t;
    if (cycle.supervisor().finished() && stop_at < 0.0) stop_at = t + 0.2;
    if (stop_at >= 0.0 && t >= stop_at) return false;
    return !done;
  };
  const auto max_cycles = static_cast<std::uint64_t>(t_max / dt);
  std::uint64_t n = 0;
  if (rig) {
    // As `sim --realtime`: the cycle gets its own thread, set up for real time (warn if refused).
    run_on_cycle_thread(o.realtime_request, [&](const RealtimeReport& report) {
      if (report.any_failed() && o.progress != nullptr)
        std::fprintf(o.progress, "dualarm sim: warning: real-time set-up incomplete (%s); continuing without it\n",
                     report.first_failure().c_str());
      // Connect only now, after the real-time set-up, and start cycling at once: a long pause
      // between the two would trip the robot's watchdog.
      rig->start();
      start();
      RealtimeRunOptions ro;
      ro.period_s = dt;
      ro.max_cycles = max_cycles;
      n = run_realtime(ro, realtime_timing, [&](const CycleClock& c) { return scenario_cycle(c); });
    });
  } else {
    LockstepRunOptions lo;
    lo.period_s = dt;
    lo.max_cycles = max_cycles;
    lo.ring = logger ? ring.get() : nullptr;
    n = run_lockstep(lo, [&](const CycleClock& c) { return scenario_cycle(c); });
  }
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (rig) {
    rig->stop();  // the world is ours again
    s.wire = true;
    s.wire_summary = rig->summary();
    s.deadline_misses = realtime_timing.misses;
  }
  if (logger) {
    logger->stop();
    s.telemetry_written = logger->rows_written();
  }
  s.telemetry_dropped = cycle.telemetry_dropped();
  s.cycles = n;
  s.simulated_time_s = rig ? world.time_s() : static_cast<double>(n) * dt;
  const GraspCycle& grasp = cycle.grasp();
  for (std::size_t i = 0; i < control::kNumGraspFaults; ++i) {
    if (!grasp.grasp_faults().active[i]) continue;
    DetectedFault f;
    f.code = control::to_string(static_cast<control::GraspFault>(i));
    if (static_cast<control::GraspFault>(i) == control::GraspFault::kSlip)
      f.cause = control::to_string(grasp.grasp_faults().slip_cause);
    if (static_cast<control::GraspFault>(i) == control::GraspFault::kCrush)
      f.cause = control::to_string(grasp.grasp_faults().crush_cause);
    f.t_s = grasp.grasp_faults().t_detected_s[i];
    if (first_fault_t >= 0.0) f.detected_after_ms = (f.t_s - first_fault_t) * 1e3;
    s.faults.push_back(f);
  }
  // Off the cycle: what the run found (the cycle lambda only records times).
  if (timed_out_at >= 0.0) s.faults.push_back({"target_not_reached", "", timed_out_at, -1.0});
  s.cycle_fault = to_string(cycle.core().fault());
  if (cycle.core().fault() != CycleFault::kNone)
    s.faults.push_back({to_string(cycle.core().fault()), "", cycle_fault_t,
                        first_fault_t >= 0.0 ? (cycle_fault_t - first_fault_t) * 1e3 : -1.0});
  // A loop break the monitors did not raise (grasp_failed: nothing touched the pads).
  const control::BreakCause cause = cycle.supervisor().cause();
  if (cause == control::BreakCause::kGraspFailed || cause == control::BreakCause::kTargetNotReached)
    s.faults.push_back({control::to_string(cause), "", s.simulated_time_s, -1.0});
  if (!s.faults.empty() || !s.grasped || !s.completed) s.status = "fault";
  if (sq_n > 0) {
    s.squeeze_error_rms_n = std::sqrt(sq_sum / static_cast<double>(sq_n));
    s.squeeze_error_max_n = sq_max;
  }
  const Transform X_true = world.physics().X_BO();
  const Transform& X_d = grasp.object_target();
  s.pose_error_final_m = (X_true.p - X_d.p).norm();
  s.pose_error_final_rad = control::rotation_angle_between(X_true.R, X_d.R);
  s.slip_m = world.physics().contact(Arm::kLeft).slip_distance_m + world.physics().contact(Arm::kRight).slip_distance_m;
  s.weight_estimate_n = grasp.weight_estimate_n();
  s.weight_true_n = world.physics().total_mass_kg() * o.world.physics.gravity_B.norm();
  s.compute_p50_us = cycle.core().timing().compute.percentile_us(50.0);
  s.compute_p99_us = cycle.core().timing().compute.percentile_us(99.0);
  return s;
}

}  // namespace dualarm::sim

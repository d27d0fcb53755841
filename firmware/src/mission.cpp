#include <dualarm/firmware/mission.hpp>

#include <dualarm/firmware/delay_line.hpp>

#include <dualarm/firmware/grasp_sim.hpp>
#include <dualarm/firmware/timing.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::MissionState;
using control::OperatorEvent;
using control::Reaction;
using control::Transform;
using control::Vector3d;

namespace {

std::size_t idx(Arm a) noexcept { return static_cast<std::size_t>(control::arm_index(a)); }

// A streak: returns true once `ok` has held for `settle_s`.
bool settled(bool ok, double t, double& since, double settle_s) noexcept {
  if (!ok) {
    since = -1.0;
    return false;
  }
  if (since < 0.0) since = t;
  return t - since >= settle_s;
}

// Moves X towards the goal by at most step_p [m] and step_r [rad]. @return true once there.
bool move_toward(Transform& X, const Transform& goal, double step_p, double step_r) noexcept {
  const Vector3d dp = goal.p - X.p;
  const double d = dp.norm();
  X.p = d > step_p ? Vector3d(X.p + dp * (step_p / d)) : goal.p;
  Eigen::AngleAxisd aa(control::Matrix3d(goal.R * X.R.transpose()));
  const bool rot_there = aa.angle() <= step_r;
  if (rot_there) {
    X.R = goal.R;
  } else {
    aa.angle() = step_r;
    X.R = aa.toRotationMatrix() * X.R;
    X.R = Eigen::Quaterniond(X.R).normalized().toRotationMatrix();
  }
  return d <= step_p && rot_there;
}

}  // namespace

MissionCycle::MissionCycle(const control::DualArmModel& model, control::RobotLink& link, control::FtSource& ft,
                           const control::TagLayout& layout, const control::ServoObject& object,
                           const control::VisualServoParams& servo, const GraspCycleOptions& grasp_options,
                           const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics,
                           const MissionParams& params, TelemetryRing* ring, LocateGate gate)
    : model_(model),
      object_(object),
      servo_(servo),
      p_(params),
      dt_(grasp_options.cycle.control.period_s),
      ring_(ring),
      locate_(model, link, layout, object, servo, grasp_options.cycle.control, intrinsics, gate),
      grasp_(model, link, ft, grasp_options, ring),
      sup_(params.supervisor),
      teleop_(params.teleop) {
  if (!(dt_ > 0.0)) throw std::invalid_argument("mission: the cycle period must be > 0");
  locate_.set_stale_cycles_max(grasp_options.cycle.stale_cycles_max);
}

bool MissionCycle::initialize() { return locate_.initialize(); }

void MissionCycle::react(Reaction r) noexcept {
  switch (r) {
    case Reaction::kNone: break;
    case Reaction::kHoldPosition: grasp_.hold_here(); break;
    case Reaction::kHoldKeepSqueeze:
    case Reaction::kEaseSqueeze:
      if (grasp_.phase() == GraspPhase::kGrasp) {
        X_cmd_ = X_goal_ = grasp_.object_estimate();
        grasp_.set_object_target(X_cmd_);
        if (r == Reaction::kEaseSqueeze)
          grasp_.set_squeeze_setpoint(grasp_.squeeze_setpoint_n() * p_.supervisor.ease_fraction);
      } else {
        grasp_.hold_here();
      }
      break;
    case Reaction::kStop: stopped_ = true; break;
    case Reaction::kCount: break;
  }
}

void MissionCycle::enter(MissionState s, const control::SupervisorOutput& out) noexcept {
  since_s_ = -1.0;
  switch (s) {
    case MissionState::kApproach:
      grasp_.take_over(locate_.measurement(), locate_.q_command());
      grasp_active_ = true;
      X_cmd_ = locate_.filter().estimate();
      grasp_.start_approach(X_cmd_);
      break;
    case MissionState::kSqueeze: X_cmd_ = X_goal_ = grasp_.object_target(); break;
    case MissionState::kLift:
      X_cmd_ = grasp_.object_target();
      X_lift_ = X_cmd_;
      X_lift_.p.z() += p_.lift_m;
      X_goal_ = X_lift_;
      latch_at_s_ = -1.0;
      lift_latched_ = false;
      break;
    case MissionState::kHome:
      teleop_.release(X_cmd_);
      X_goal_ = p_.X_BO_home;
      break;
    case MissionState::kReady: X_goal_ = X_cmd_; break;
    case MissionState::kTeleop: teleop_.clutch(X_cmd_, hands_); break;
    case MissionState::kPause:
      teleop_.release(X_cmd_);  // hold the last command: no jump to the (lagging) estimate
      X_goal_ = X_cmd_;
      break;
    case MissionState::kRelease:
      X_goal_ = X_cmd_;
      X_goal_.p.z() = p_.table_z_m;  // set down where it is
      release_opening_ = false;
      release_since_s_ = -1.0;
      break;
    case MissionState::kSafeHold:
    case MissionState::kStopped:
      if (!grasp_active_) {  // from locate, nothing held yet: hold the arms where they are
        grasp_.take_over(locate_.measurement(), locate_.q_command());
        grasp_active_ = true;
      }
      react(out.reaction);
      break;
    default: break;
  }
}

void MissionCycle::locate_row(const CycleClock& clock, const LocateCycleResult& r, double compute_us) noexcept {
  if (ring_ == nullptr) return;
  CycleResult base;
  base.control_status = r.control_status;
  base.read_status = r.read_status;
  base.write_status = r.write_status;
  const control::TaskControlOutput& out = locate_.last_output();
  for (Arm arm : kArms) {
    const int row = control::task_row(arm);
    base.pos_err_m[idx(arm)] = out.error.segment<3>(row + 3).norm();
    base.rot_err_rad[idx(arm)] = 2.0 * std::asin(std::min(1.0, out.error.segment<3>(row).norm()));
  }
  fill_motion_row(row_, cycles_, clock, base, locate_.measurement(), locate_.q_command(), out.dq_rad, out,
                  r.faulted ? kFlagFault : 0u, compute_us);
  row_.sup_state = static_cast<std::uint8_t>(sup_.state());
  if (!ring_->try_push(row_)) ++telemetry_dropped_;
}

MissionStep MissionCycle::step(const CycleClock& clock, std::int64_t t_ns, vision::ResultQueue& left,
                               vision::ResultQueue& right, vision::OperatorQueue& operator_commands,
                               bool log_compute_time) noexcept {
  const std::int64_t t0 = monotonic_now_ns();
  MissionStep ms;
  const double t = clock.t_s;

  // 1. The operator: every command since the last cycle; the first gesture is kept until used.
  vision::OperatorCommand c;
  while (operator_commands.try_pop(c)) {
    ++operator_commands_;
    tracked_ = c.tracked;
    if (c.hands.valid) hands_ = c.hands;
    if (!c.tracked) hands_.valid = false;
    if (c.event != OperatorEvent::kNone && pending_event_ == OperatorEvent::kNone) pending_event_ = c.event;
  }
  control::SupervisorInput in;
  in.t_s = t;
  in.operator_tracked = tracked_;
  in.event = pending_event_;
  pending_event_ = OperatorEvent::kNone;

  const MissionState s = sup_.state();
  if (stopped_) {
    // Nothing more goes to the robot.
  } else if (!grasp_active_) {
    // 2a. Visual servoing.
    ms.locate = locate_.step(t_ns, left, right);
    if (ms.locate.faulted) {
      if (ms.locate.control_status != control::Status::kOk) in.control_fault = true;
      else in.robot_link_lost = true;
    }
    if (locate_.filter().valid()) {
      const control::TaskTarget target = control::desired_tool_poses(locate_.filter().estimate(), object_, servo_.standoff_m);
      bool within = true;
      for (Arm arm : kArms) {
        const Transform& X = locate_.kinematics().X_BT[idx(arm)];
        within = within && (X.p - target.X_BT[idx(arm)].p).norm() <= p_.align_tol_pos_m &&
                 control::rotation_angle_between(X.R, target.X_BT[idx(arm)].R) <= p_.align_tol_rot_rad;
      }
      in.aligned = settled(within, t, since_s_, p_.align_settle_s);
    }
    const std::int64_t t1 = monotonic_now_ns();
    locate_row(clock, ms.locate,
               log_compute_time ? static_cast<double>(t1 - t0) * 1e-3 : std::numeric_limits<double>::quiet_NaN());
  } else {
    // 2b. The grasp states: the object's command first, then the cycle.
    ms.grasp_cycle = true;
    bool goal_reached = true;
    switch (s) {
      case MissionState::kLift:
      case MissionState::kHome:
      case MissionState::kReady:
      case MissionState::kPause:
      case MissionState::kSafeHold:
        goal_reached = move_toward(X_cmd_, X_goal_, p_.max_speed_m_s * dt_, p_.max_rate_rad_s * dt_);
        grasp_.set_object_target(X_cmd_);
        break;
      case MissionState::kTeleop:
        X_cmd_ = teleop_.step(hands_, dt_);
        grasp_.set_object_target(X_cmd_);
        break;
      case MissionState::kRelease:
        if (!release_opening_) {
          goal_reached = move_toward(X_cmd_, X_goal_, p_.max_speed_m_s * dt_, p_.max_rate_rad_s * dt_);
          grasp_.set_object_target(X_cmd_);
        }
        break;
      default: break;
    }
    grasp_.annotate(cycles_, static_cast<std::uint8_t>(s), X_cmd_);
    ms.grasp = grasp_.step(clock, log_compute_time);
    const GraspCycleResult& g = ms.grasp;
    const bool at_target =
        goal_reached && g.object_position_error_m <= p_.at_target_m && g.object_rotation_error_rad <= p_.at_target_rad;
    at_goal_ = at_target;
    switch (s) {
      case MissionState::kApproach:
        in.in_contact = g.phase == GraspPhase::kGrasp;
        in.approach_exhausted = g.approach_exhausted;
        break;
      case MissionState::kSqueeze: {
        const bool ok = std::abs(g.squeeze.e_L_n) < p_.squeeze_band_n && std::abs(g.squeeze.e_R_n) < p_.squeeze_band_n;
        in.squeeze_settled = settled(ok, t, since_s_, p_.squeeze_settle_s) || t - sup_.entered_s() > p_.squeeze_max_s;
        break;
      }
      case MissionState::kLift:
        if (grasp_.object_estimate().p.z() > X_lift_.p.z() - 0.8 * p_.lift_m) grasp_.set_lifted(true);
        if (goal_reached && g.object_position_error_m < 0.003 && latch_at_s_ < 0.0) latch_at_s_ = t + 0.3;
        if (latch_at_s_ >= 0.0 && t >= latch_at_s_ && !lift_latched_) {
          grasp_.latch_weight();
          lift_latched_ = true;
        }
        in.lifted = lift_latched_;
        break;
      case MissionState::kHome: in.at_target = settled(at_target, t, since_s_, p_.at_target_settle_s); break;
      case MissionState::kRelease:
        if (!release_opening_) {
          // Set down: on the table when the object stops sinking (the table carries it).
          if (settled(at_target || (goal_reached && g.object_position_error_m < 0.012), t, release_since_s_,
                      p_.at_target_settle_s)) {
            grasp_.start_release(p_.release_distance_m);
            release_opening_ = true;
          }
        } else {
          in.at_target = grasp_.phase() == GraspPhase::kRelease && g.release_error_m <= p_.release_tol_m;
        }
        break;
      default: break;
    }
    const control::GraspFaults& f = grasp_.grasp_faults();
    using GF = control::GraspFault;
    const auto active = [&f](GF k) { return f.active[static_cast<std::size_t>(k)]; };
    in.slip = active(GF::kSlip);
    in.crush = active(GF::kCrush);
    in.contact_lost = active(GF::kContactLost);
    in.sensor_fault = active(GF::kFtStale) || active(GF::kFtSaturation) || active(GF::kInvalidInput);
    in.force_regulation = active(GF::kForceRegulation);
    if (g.base.fault == CycleFault::kControl) in.control_fault = true;
    else if (g.base.fault != CycleFault::kNone) in.robot_link_lost = true;
  }

  // 3. The supervisor commits at most one transition.
  ms.sup = sup_.step(in);
  if (ms.sup.changed) enter(ms.sup.state, ms.sup);
  ms.tracked = tracked_;
  ms.X_BO_cmd = X_cmd_;
  ++cycles_;
  return ms;
}

// ---------------------------------------------------------------------------------------------

namespace {

template <typename F>
void wait_for(F done, const char* what) {
  const auto w0 = std::chrono::steady_clock::now();
  while (!done()) {
    if (std::chrono::steady_clock::now() - w0 > std::chrono::seconds(10))
      throw std::runtime_error(std::string("mission: ") + what + " did not deliver within 10 s");
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

// What a camera's pipeline would deliver for X_CO if it were perfect: every plane with at least
// three of its tags facing the camera and inside the image, at its true pose.
vision::VisionResult ground_truth_result(const hostsim::SimulatedCamera& camera, Arm arm, const Transform& X_CO,
                                         std::int64_t t_ns, std::uint32_t sequence) {
  vision::VisionResult r;
  r.arm = arm;
  r.t_capture_ns = t_ns;
  r.sequence = sequence;
  const control::TagLayout& layout = camera.layout();
  r.num_planes = std::min(layout.planes.size(), vision::kMaxPlanes);
  std::array<int, vision::kMaxPlanes> seen{};
  for (const hostsim::TagTruth& t : camera.truth(X_CO)) {
    if (!t.facing || !t.in_image || t.plane_index < 0 || static_cast<std::size_t>(t.plane_index) >= r.num_planes) continue;
    const auto pi = static_cast<std::size_t>(t.plane_index);
    ++seen[pi];
    ++r.num_detections;
    r.planes[pi].voter_mask |= 1U << static_cast<unsigned>(t.layout_index);
    if (t.layout_index == 0) r.planes[pi].X_CG_target = t.X_CG;
  }
  for (std::size_t i = 0; i < r.num_planes; ++i) {
    vision::PlaneResult& p = r.planes[i];
    p.valid = seen[i] >= 3;
    p.X_CP = X_CO * layout.planes[i].X_OP;
    p.num_accepted = p.num_votes = seen[i];
    p.confidence = p.valid ? 1.0 : 0.0;
  }
  return r;
}

}  // namespace

MissionSummary run_mission_sim(const control::DualArmModel& model, const MissionSimOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  MissionSummary s;
  s.object = o.object.name;
  s.operator_name = o.operator_feed.name;
  const Transform X_BO0 = o.X_BO ? *o.X_BO : default_placement(model, o.object);
  const control::ServoObject servo_obj = servo_object(model, o.object, o.layout);
  if (o.frame_cycles < 1) throw std::invalid_argument("frame_cycles must be >= 1");

  // The world: the robot at the observation pose, the object on its table.
  hostsim::GraspWorldParams wp = o.world;
  wp.plant.seed = o.seed;
  const control::Vector15d q0 = observation_pose(model, o.back_m);
  hostsim::GraspWorld world(model, o.object, wp, q0, X_BO0);

  std::vector<InjectedFault> pending;
  for (const auto& f : o.faults) {
    if (is_wire_fault(f.kind)) throw std::invalid_argument("--fault " + f.kind + ": wire faults need --wire (not in the full scenario)");
    pending.push_back(f);
  }
  const auto apply_world_faults = [&world, &pending](double t) { apply_due_world_faults(world, pending, t); };

  // The grasp cycle's options, as the grasp scenarios make them.
  GraspCycleOptions copt = grasp_cycle_options_for(o.cycle, world, o.object, wp, o.compensation, true);
  const double g = wp.physics.gravity_B.norm();
  copt.approach_speed_m_s = std::max(copt.approach_speed_m_s, 0.006);

  // Home: the object centred in front of the robot, upright, lifted; the table under where it stood.
  MissionParams mp = o.mission;
  const Transform X_default = default_placement(model, o.object);
  mp.X_BO_home = X_default;
  mp.X_BO_home.p.z() += mp.lift_m;
  mp.table_z_m = X_BO0.p.z();
  // The home must be reachable from any placement in the documented range.

  // Vision: one simulated camera and one pipeline per wrist (as the locate scenario); with
  // ground-truth vision the cameras only say what they would see, and there are no pipelines.
  const std::array<control::CameraIntrinsics, control::kNumArms> K{model.camera_intrinsics(Arm::kLeft),
                                                                   model.camera_intrinsics(Arm::kRight)};
  const double publish_hz = 1.0 / (wp.plant.period_s * o.frame_cycles);
  std::array<std::unique_ptr<hostsim::SimulatedCamera>, control::kNumArms> cameras;
  std::array<std::unique_ptr<vision::CameraPipeline>, control::kNumArms> pipelines;
  for (Arm arm : kArms) {
    cameras[idx(arm)] = std::make_unique<hostsim::SimulatedCamera>(K[idx(arm)], o.layout, o.effects, o.seed * 2 + idx(arm), publish_hz * 1.01);
    vision::PipelineParams pp;
    pp.arm = arm;
    pp.idle_sleep_ns = 200'000;
    if (!o.ground_truth_vision)
      pipelines[idx(arm)] = std::make_unique<vision::CameraPipeline>(*cameras[idx(arm)], o.layout, pp);
  }
  auto op_pipeline = std::make_unique<vision::OperatorPipeline>(o.operator_pipeline);

  auto ring = std::make_unique<TelemetryRing>();
  std::unique_ptr<TelemetryLogger> logger;
  if (!o.log_path.empty()) logger = std::make_unique<TelemetryLogger>(*ring, o.log_path);
  auto cycle = std::make_unique<MissionCycle>(model, world, world, o.layout, servo_obj, o.servo, copt,
                                              K, mp,
                                              logger ? ring.get() : nullptr, o.gate);
  if (!cycle->initialize()) throw std::runtime_error("mission: the simulated robot gave no measurement");

  std::array<vision::ResultQueue, control::kNumArms> to_cycle;
  std::array<DelayLine<vision::VisionResult, 16, &vision::VisionResult::t_capture_ns>, control::kNumArms> delay;
  vision::OperatorQueue op_to_cycle;
  DelayLine<vision::OperatorCommand, 64, &vision::OperatorCommand::t_ns> op_delay;
  const auto period_ns = static_cast<std::int64_t>(std::llround(wp.plant.period_s * 1e9));
  const auto latency_ns = static_cast<std::int64_t>(std::llround(o.latency_s * 1e9));
  const auto op_latency_ns = static_cast<std::int64_t>(std::llround(o.operator_latency_s * 1e9));
  for (auto& p : pipelines)
    if (p) p->start();
  op_pipeline->start();

  const double dt = wp.plant.period_s;
  const auto max_cycles = static_cast<std::uint64_t>(std::ceil(o.max_time_s / dt));
  std::uint64_t n = 0, published = 0, submitted = 0;
  std::int64_t op_t0_ns = -1;      // simulation time at which the operator's script starts
  std::int64_t next_tick_ns = 0;
  double end_at = -1.0, next_progress = 0.0;
  double sq_sum = 0.0, sq_max = 0.0, tr_sum = 0.0, tr_max = 0.0, tr_rsum = 0.0, tr_rmax = 0.0;
  std::uint64_t sq_n = 0, tr_n = 0;
  control::Vector3d last_cmd_p = control::Vector3d::Zero();
  bool have_last_cmd = false;
  double estimate_err = -1.0;
  const double first_fault_t = o.faults.empty() ? -1.0 : o.faults.front().t_s;
  control::KinematicsData kin_true;
  CycleClock clock;
  clock.period_us = dt * 1e6;
  control::SkeletonFrame frame;

  double fault_t0 = o.faults_from == MissionState::kLocate ? 0.0 : -1.0;
  const std::vector<ObjectWaypoint> pick_plan = o.pick ? setpoints_waypoints(mp.X_BO_home) : std::vector<ObjectWaypoint>{};
  std::size_t next_wp = 0;
  double wp_since = -1.0;
  bool plan_done = false;
  for (; n < max_cycles; ++n) {
    const std::int64_t t_ns = static_cast<std::int64_t>(n) * period_ns;
    const double t = static_cast<double>(n) * dt;
    const MissionState state = cycle->supervisor().state();
    if (fault_t0 < 0.0 && state == o.faults_from) fault_t0 = t;
    if (fault_t0 >= 0.0) apply_world_faults(t - fault_t0);

    // Vision, while locating: publish the scene, wait for both pipelines (deterministic).
    if (state == MissionState::kLocate && n % static_cast<std::uint64_t>(o.frame_cycles) == 0) {
      control::forward_kinematics(model, world.robot().q_true(), kin_true);
      ++published;
      for (Arm arm : kArms) {
        const Transform X_CO = kin_true.X_BC[idx(arm)].inverse() * world.physics().X_BO();
        if (o.ground_truth_vision)
          (void)delay[idx(arm)].push(ground_truth_result(*cameras[idx(arm)], arm, X_CO, t_ns, static_cast<std::uint32_t>(published)));
        else
          cameras[idx(arm)]->set_scene(X_CO, t_ns);
      }
      for (Arm arm : kArms) {
        if (!pipelines[idx(arm)]) continue;  // ground-truth vision: pushed above
        vision::CameraPipeline& p = *pipelines[idx(arm)];
        wait_for([&] {
          const vision::PipelineStats st = p.stats();
          if (st.grab_errors > 0) throw std::runtime_error("mission: camera grab error");
          return st.pushed + st.queue_full >= published;
        }, "a vision pipeline");
        vision::VisionResult r;
        while (p.results().try_pop(r)) (void)delay[idx(arm)].push(r);
      }
    }
    for (Arm arm : kArms) delay[idx(arm)].deliver(t_ns, latency_ns, to_cycle[idx(arm)]);

    // The operator steps in once the object is held at home.
    if (op_t0_ns < 0 && state == MissionState::kReady) op_t0_ns = t_ns;
    if (op_t0_ns >= 0 && o.operator_feed.source != nullptr) {
      o.operator_feed.advance_to(t_ns - op_t0_ns);
      bool any = false;
      while (o.operator_feed.source->read(frame) == control::LinkStatus::kOk) {
        frame.t_capture_ns += op_t0_ns;
        if (!op_pipeline->submit(frame)) throw std::runtime_error("mission: operator input queue full");
        ++submitted;
        any = true;
      }
      if (!any && t_ns >= next_tick_ns) {
        if (op_pipeline->submit_tick(t_ns)) ++submitted;
        next_tick_ns = t_ns + 33'000'000;
      }
      if (any) next_tick_ns = t_ns + 33'000'000;
      wait_for([&] { return op_pipeline->processed() >= submitted; }, "the operator thread");
      vision::OperatorCommand c;
      while (op_pipeline->commands().try_pop(c)) (void)op_delay.push(c);
    }
    op_delay.deliver(t_ns, op_latency_ns, op_to_cycle);

    clock.t_s = t;
    while (logger && ring->size() >= TelemetryRing::capacity()) std::this_thread::yield();
    cycle->set_truth(world.physics().X_BO());
    const MissionStep ms = cycle->step(clock, t_ns, to_cycle[0], to_cycle[1], op_to_cycle, false);
    if (ms.sup.changed) {
      MissionTransition tr;
      tr.t_s = t;
      tr.from = control::to_string(ms.sup.previous);
      tr.to = control::to_string(ms.sup.state);
      tr.event = control::to_string(ms.sup.accepted);
      tr.cause = control::to_string(ms.sup.cause);
      s.transitions.push_back(tr);
      if (ms.sup.previous == MissionState::kLocate && cycle->locate().filter().valid())
        estimate_err = (cycle->locate().filter().estimate().p - world.physics().X_BO().p).norm();
      if (o.progress != nullptr)
        std::fprintf(o.progress, "[sim] t = %6.2f s  %s -> %s%s%s\n", t, tr.from.c_str(), tr.to.c_str(),
                     ms.sup.accepted != OperatorEvent::kNone ? "  (gesture: " : "",
                     ms.sup.accepted != OperatorEvent::kNone ? (tr.event + ")").c_str() : "");
    }
    // Statistics: squeeze while carried, tracking while teleoperated.
    const MissionState now = ms.sup.state;
    if (ms.grasp_cycle && !plan_done && (now == MissionState::kLift || now == MissionState::kHome || now == MissionState::kReady ||
                           now == MissionState::kTeleop || now == MissionState::kPause)) {
      for (double e : {ms.grasp.squeeze.e_L_n, ms.grasp.squeeze.e_R_n}) {
        sq_sum += e * e;
        sq_max = std::max(sq_max, std::abs(e));
        ++sq_n;
      }
    }
    if (now == MissionState::kTeleop) {
      const Transform& X_true = world.physics().X_BO();
      const double ep = (X_true.p - ms.X_BO_cmd.p).norm();
      const double er = control::rotation_angle_between(X_true.R, ms.X_BO_cmd.R);
      tr_sum += ep * ep;
      tr_rsum += er * er;
      tr_max = std::max(tr_max, ep);
      tr_rmax = std::max(tr_rmax, er);
      ++tr_n;
      if (have_last_cmd) s.operator_travel_m += (ms.X_BO_cmd.p - last_cmd_p).norm();
      last_cmd_p = ms.X_BO_cmd.p;
      have_last_cmd = true;
    } else {
      have_last_cmd = false;
    }
    if (o.progress != nullptr && t + 1e-9 >= next_progress) {
      std::fprintf(o.progress, "[sim] t = %6.2f s  state %-9s squeeze L %6.2f N R %6.2f N  operator %s\n", t,
                   control::to_string(now), ms.grasp.squeeze.f_L_n, ms.grasp.squeeze.f_R_n,
                   ms.tracked ? "tracked" : "not tracked");
      next_progress += 2.0;
    }
    // The pick plan: each waypoint from home, held once reached.
    if (!pick_plan.empty() && now == MissionState::kReady && !plan_done) {
      if (wp_since < 0.0 && next_wp < pick_plan.size()) {
        cycle->set_object_goal(pick_plan[next_wp].X_BO);
        wp_since = 0.0;
      } else if (wp_since == 0.0 && cycle->at_goal()) {
        wp_since = t;
      } else if (wp_since > 0.0 && t - wp_since >= pick_plan[next_wp].hold_s) {
        wp_since = -1.0;
        if (++next_wp == pick_plan.size()) {
          plan_done = true;
          end_at = t;
          if (o.progress != nullptr) std::fprintf(o.progress, "[sim] t = %6.2f s  pick: every waypoint reached and held\n", t);
        } else if (o.progress != nullptr) {
          std::fprintf(o.progress, "[sim] t = %6.2f s  pick: waypoint %zu of %zu\n", t, next_wp + 1, pick_plan.size());
        }
      }
    }
    if (cycle->supervisor().finished() && end_at < 0.0) end_at = t + o.linger_s;
    // The operator's script ran out without an exit: give the robot a few seconds, then stop.
    if (end_at < 0.0 && o.operator_feed.source != nullptr && op_t0_ns >= 0 &&
        t - static_cast<double>(op_t0_ns) * 1e-9 > o.operator_feed.duration_s + 10.0)
      end_at = t;
    if (end_at >= 0.0 && t >= end_at) {
      ++n;
      break;
    }
  }
  for (auto& p : pipelines)
    if (p) p->stop();
  op_pipeline->stop();
  if (logger) {
    logger->stop();
    s.telemetry_written = logger->rows_written();
  }
  s.telemetry_dropped = cycle->telemetry_dropped();

  const control::Supervisor& sup = cycle->supervisor();
  s.final_state = control::to_string(sup.state());
  s.cause = control::to_string(sup.cause());
  s.reaction = control::to_string(sup.reaction());
  s.time_in_state_s = sup.time_in_state_s();
  s.status = sup.state() == MissionState::kExit || plan_done ? "completed"
             : (sup.state() == MissionState::kSafeHold || sup.state() == MissionState::kStopped) ? "loop_break"
                                                                                                : "incomplete";
  s.gestures_ignored = sup.ignored_events();
  s.gestures = op_pipeline->recognizer().counters().recognised;
  for (std::size_t i = 0; i < control::kNumGraspFaults; ++i) {
    if (!cycle->grasp().grasp_faults().active[i]) continue;
    DetectedFault f;
    f.code = control::to_string(static_cast<control::GraspFault>(i));
    if (static_cast<control::GraspFault>(i) == control::GraspFault::kSlip)
      f.cause = control::to_string(cycle->grasp().grasp_faults().slip_cause);
    if (static_cast<control::GraspFault>(i) == control::GraspFault::kCrush)
      f.cause = control::to_string(cycle->grasp().grasp_faults().crush_cause);
    f.t_s = cycle->grasp().grasp_faults().t_detected_s[i];
    if (first_fault_t >= 0.0 && fault_t0 >= 0.0) f.detected_after_ms = (f.t_s - fault_t0 - first_fault_t) * 1e3;
    s.faults.push_back(f);
  }
  if (cycle->grasp().fault() != CycleFault::kNone) s.faults.push_back({to_string(cycle->grasp().fault()), "", -1.0, -1.0});
  if (sq_n > 0) {
    s.squeeze_error_rms_n = std::sqrt(sq_sum / static_cast<double>(sq_n));
    s.squeeze_error_max_n = sq_max;
  }
  if (tr_n > 0) {
    s.tracking_error_rms_m = std::sqrt(tr_sum / static_cast<double>(tr_n));
    s.tracking_error_rms_rad = std::sqrt(tr_rsum / static_cast<double>(tr_n));
    s.tracking_error_max_m = tr_max;
    s.tracking_error_max_rad = tr_rmax;
  }
  s.weight_estimate_n = cycle->grasp().weight_estimate_n();
  s.weight_true_n = world.physics().total_mass_kg() * g;
  s.estimate_err_m = estimate_err;
  s.cycles = n;
  s.simulated_time_s = static_cast<double>(n) * dt;
  s.compute_p50_us = cycle->grasp().timing().compute.percentile_us(50.0);
  s.compute_p99_us = cycle->grasp().timing().compute.percentile_us(99.0);
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return s;
}

}  // namespace dualarm::firmware

// The whole scenario in lockstep (mission_sim.hpp).
#include <dualarm/sim/mission_sim.hpp>

#include <dualarm/firmware/mission_factory.hpp>
#include <dualarm/firmware/runner.hpp>
#include <dualarm/firmware/timing.hpp>
#include <dualarm/sim/delay_line.hpp>
#include <dualarm/sim/wrist_cameras.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>

namespace dualarm::sim {

using namespace dualarm::firmware;
using control::Arm;
using control::kArms;
using control::MissionState;
using control::OperatorEvent;
using control::Transform;

namespace {

std::size_t idx(Arm a) noexcept { return static_cast<std::size_t>(control::arm_index(a)); }

}  // namespace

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
    if (!t.facing || !t.in_image || t.plane_index < 0 || static_cast<std::size_t>(t.plane_index) >= r.num_planes)
      continue;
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
  if (o.frame_cycles < 1) throw std::invalid_argument("frame_cycles must be >= 1");

  // The world: the robot at the observation pose, the object on its table.
  hostsim::GraspWorldParams wp = o.world;
  wp.plant.seed = o.seed;
  const control::Vector15d q0 = observation_pose(model, o.back_m);
  hostsim::GraspWorld world(model, o.object, wp, q0, X_BO0);

  std::vector<InjectedFault> pending;
  for (const auto& f : o.faults) {
    if (is_wire_fault(f.kind))
      throw std::invalid_argument("--fault " + f.kind + ": wire faults need --wire (not in the full scenario)");
    pending.push_back(f);
  }
  const auto apply_world_faults = [&world, &pending](double t) { apply_due_world_faults(world, pending, t); };

  const double g = wp.physics.gravity_B.norm();
  // Vision: one simulated camera and one pipeline per wrist (as the locate scenario); with
  // ground-truth vision the cameras only say what they would see, and there are no pipelines.
  const std::array<control::CameraIntrinsics, control::kNumArms> K{model.camera_intrinsics(Arm::kLeft),
                                                                   model.camera_intrinsics(Arm::kRight)};
  const double publish_hz = 1.0 / (wp.plant.period_s * o.frame_cycles);
  WristCameras wrist = make_wrist_cameras(K, o.layout, o.effects, o.seed, publish_hz, !o.ground_truth_vision);
  auto& cameras = wrist.cameras;
  auto& pipelines = wrist.pipelines;
  auto op_pipeline = std::make_unique<vision::OperatorPipeline>(o.operator_pipeline);

  auto ring = std::make_unique<TelemetryRing>();
  std::unique_ptr<TelemetryLogger> logger;
  if (!o.log_path.empty()) logger = std::make_unique<TelemetryLogger>(*ring, o.log_path);
  // The mission, from the one factory (as `dualarm run` builds it); the devices are the world's.
  MissionOptions mo;
  mo.grasp = o.cycle;
  mo.mission = o.mission;
  mo.settings.g_B = wp.physics.gravity_B;
  mo.compensation = o.compensation;
  mo.servo = o.servo;
  mo.gate = o.gate;
  mo.period_s = wp.plant.period_s;
  mo.stale_cycles_max = o.cycle.cycle.stale_cycles_max;
  mo.table_z_m = X_BO0.p.z();  // the simulated table is where the object stands
  MissionDevices devices;
  devices.robot = &world;
  devices.ft = &world;
  for (Arm arm : kArms) devices.ft_mounts[idx(arm)] = {world.X_FS(arm), world.tool_load(arm)};
  devices.cameras = K;
  Mission mission = make_mission(model, o.object, o.layout, mo, devices, logger ? ring.get() : nullptr);
  MissionCycle* cycle = mission.cycle.get();
  const MissionParams& mp = mission.params;
  if (!cycle->initialize()) throw std::runtime_error("mission: the simulated robot gave no measurement");

  std::array<vision::ResultQueue, control::kNumArms> to_cycle;
  std::array<DelayLine<vision::VisionResult, 16, &vision::VisionResult::t_capture_ns>, control::kNumArms> delay;
  vision::OperatorQueue op_to_cycle;
  DelayLine<vision::OperatorCommand, 64, &vision::OperatorCommand::t_ns> op_delay;
  const auto latency_ns = static_cast<std::int64_t>(std::llround(o.latency_s * 1e9));
  const auto op_latency_ns = static_cast<std::int64_t>(std::llround(o.operator_latency_s * 1e9));
  for (auto& p : pipelines)
    if (p) p->start();
  op_pipeline->start();

  const double dt = wp.plant.period_s;
  const auto max_cycles = static_cast<std::uint64_t>(std::ceil(o.max_time_s / dt));
  std::uint64_t published = 0, submitted = 0;
  std::int64_t op_t0_ns = -1;  // simulation time at which the operator's script starts
  std::int64_t next_tick_ns = 0;
  double end_at = -1.0, next_progress = 0.0;
  double sq_sum = 0.0, sq_max = 0.0, tr_sum = 0.0, tr_max = 0.0, tr_rsum = 0.0, tr_rmax = 0.0;
  std::uint64_t sq_n = 0, tr_n = 0;
  control::Vector3d last_cmd_p = control::Vector3d::Zero();
  bool have_last_cmd = false;
  double estimate_err = -1.0;
  const double first_fault_t = o.faults.empty() ? -1.0 : o.faults.front().t_s;
  control::KinematicsData kin_true;

  control::SkeletonFrame frame;

  double fault_t0 = o.faults_from == MissionState::kLocate ? 0.0 : -1.0;
  ObjectPlan pick_plan(o.pick ? setpoints_waypoints(mp.X_BO_home) : std::vector<ObjectWaypoint>{});
  bool plan_done = false;
  LockstepRunOptions lo;
  lo.period_s = dt;
  lo.max_cycles = max_cycles;
  lo.ring = logger ? ring.get() : nullptr;
  const std::uint64_t n = run_lockstep(lo, [&](const CycleClock& clock) {
    const std::int64_t t_ns = clock.t_ns;
    const double t = clock.t_s;
    const MissionState state = cycle->supervisor().state();
    if (fault_t0 < 0.0 && state == o.faults_from) fault_t0 = t;
    if (fault_t0 >= 0.0) apply_world_faults(t - fault_t0);

    // Vision, while locating: publish the scene, wait for both pipelines (deterministic).
    if (state == MissionState::kLocate && clock.n % static_cast<std::uint64_t>(o.frame_cycles) == 0) {
      control::forward_kinematics(model, world.robot().q_true(), kin_true);
      ++published;
      for (Arm arm : kArms) {
        const Transform X_CO = kin_true.X_BC[idx(arm)].inverse() * world.physics().X_BO();
        if (o.ground_truth_vision)
          (void)delay[idx(arm)].push(
              ground_truth_result(*cameras[idx(arm)], arm, X_CO, t_ns, static_cast<std::uint32_t>(published)));
        else cameras[idx(arm)]->set_scene(X_CO, t_ns);
      }
      for (Arm arm : kArms) {
        if (!pipelines[idx(arm)]) continue;  // ground-truth vision: pushed above
        vision::CameraPipeline& p = *pipelines[idx(arm)];
        wait_for(
            [&] {
              const vision::PipelineStats st = p.stats();
              if (st.grab_errors > 0) throw std::runtime_error("mission: camera grab error");
              return st.pushed + st.queue_full >= published;
            },
            "a vision pipeline");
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

    cycle->set_truth(world.physics().X_BO());
    const MissionStep ms = cycle->step(clock, to_cycle[0], to_cycle[1], op_to_cycle, false);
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
    if (ms.grasp_cycle && !plan_done &&
        (now == MissionState::kLift || now == MissionState::kHome || now == MissionState::kReady ||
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
      const std::size_t before = pick_plan.next();
      plan_done = pick_plan.update(*cycle, t);
      if (plan_done) {
        end_at = t;
        if (o.progress != nullptr)
          std::fprintf(
              o.progress, "[sim] t = %6.2f s  pick: %s\n", t,
              pick_plan.timed_out() ? "a waypoint was not reached within 60 s" : "every waypoint reached and held");
      } else if (pick_plan.next() != before && o.progress != nullptr) {
        std::fprintf(o.progress, "[sim] t = %6.2f s  pick: waypoint %zu of %zu\n", t, pick_plan.next() + 1,
                     pick_plan.size());
      }
    }
    if (cycle->supervisor().finished() && end_at < 0.0) end_at = t + o.linger_s;
    // The operator's script ran out without an exit: give the robot a few seconds, then stop.
    if (end_at < 0.0 && o.operator_feed.source != nullptr && op_t0_ns >= 0 &&
        t - static_cast<double>(op_t0_ns) * 1e-9 > o.operator_feed.duration_s + 10.0)
      end_at = t;
    if (end_at >= 0.0 && t >= end_at) return false;
    return true;
  });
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
  s.status = sup.state() == MissionState::kExit || (plan_done && !pick_plan.timed_out())         ? "completed"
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
  if (cycle->grasp().fault() != CycleFault::kNone)
    s.faults.push_back({to_string(cycle->grasp().fault()), "", -1.0, -1.0});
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

}  // namespace dualarm::sim

// `dualarm sim --scenario locate`: visual servoing to the pre-grasp alignment (locate_sim.hpp).
#include <dualarm/firmware/locate_sim.hpp>

#include <dualarm/firmware/delay_line.hpp>
#include <dualarm/firmware/executive.hpp>

#include <dualarm/hostsim/simulated_robot.hpp>
#include <dualarm/vision/plane_pose.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <thread>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::Transform;
using control::Vector3d;

namespace {

constexpr auto idx(Arm arm) noexcept { return static_cast<std::size_t>(control::arm_index(arm)); }

// splitmix64: a portable, seeded sequence (std distributions differ between libraries).
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() noexcept {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) noexcept {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
};

}  // namespace

LocateCycle::LocateCycle(const control::DualArmModel& model, control::RobotLink& link, const control::TagLayout& layout,
                         const control::ServoObject& object, const control::VisualServoParams& servo,
                         const control::TaskControlParams& control_params,
                         const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics, LocateGate gate,
                         std::int64_t max_result_age_ns)
    : model_(model),
      link_(link),
      object_(object),
      servo_(servo),
      gate_(gate),
      controller_(model, control_params),
      readers_{vision::ResultReader(max_result_age_ns), vision::ResultReader(max_result_age_ns)} {
  if (auto e = control::validate(servo)) throw std::invalid_argument(e->field + ": " + e->message);
  num_planes_ = std::min(layout.planes.size(), kLocateMaxPlanes);
  for (std::size_t i = 0; i < num_planes_; ++i) X_OP_[i] = layout.planes[i].X_OP;
  for (Arm arm : kArms) half_fov_[idx(arm)] = control::half_field_of_view(intrinsics[idx(arm)]);
}

bool LocateCycle::initialize() {
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (link_.read(meas_) == control::LinkStatus::kOk && meas_.q_rad.allFinite()) {
      q_cmd_ = meas_.q_rad;
      control::forward_kinematics(model_, meas_.q_rad, kin_);
      X_BT_start_ = kin_.X_BT;  // where a search starts from
      return true;
    }
  }
  return false;
}

void LocateCycle::use(const vision::VisionResult& r) noexcept {
  const Arm arm = r.arm;
  Transform X_BF;
  if (!history_.at(r.t_capture_ns, arm, X_BF)) return;
  const std::size_t n = std::min(r.num_planes, num_planes_);
  for (std::size_t i = 0; i < n; ++i) {
    const vision::PlaneResult& p = r.planes[i];
    if (!p.valid || p.num_votes < gate_.min_votes || p.confidence < gate_.min_confidence) continue;
    if (!p.X_CP.R.allFinite() || !p.X_CP.p.allFinite()) continue;  // never into the estimate (nor the targets)
    const Transform X_BP = X_BF * model_.X_FC(arm) * p.X_CP;
    p_BP_latest_[i] = X_BP.p;
    plane_seen_[i] = true;
    const Transform X_BO_plane = X_BP * X_OP_[i].inverse();  // vision::object_in_base()
    // Both contact planes seen: their centres fix the rotation across the squeeze axis.
    const bool both = num_planes_ >= 2 && plane_seen_[0] && plane_seen_[1];
    filter_.update(both ? control::two_plane_object_pose(X_BO_plane, p_BP_latest_[0], p_BP_latest_[1], X_OP_[0].p,
                                                         X_OP_[1].p)
                        : X_BO_plane);
    ++measurements_;
  }
}

LocateCycleResult LocateCycle::step(std::int64_t t_ns, vision::ResultQueue& left, vision::ResultQueue& right) noexcept {
  LocateCycleResult res;
  std::uint32_t flags = 0;
  if (read_joint_angles(link_, meas_, stale_cycles_max_, stale_cycles_, res.read_status, flags) != CycleFault::kNone)
    faulted_ = true;
  control::Vector15d dq = control::Vector15d::Zero();
  if (!faulted_) {
    control::forward_kinematics(model_, meas_.q_rad, kin_);
    control::forward_kinematics(model_, q_cmd_, kin_cmd_);
    history_.push(t_ns, kin_.X_BF);
    const std::uint64_t before = measurements_;
    std::array<vision::ResultQueue*, control::kNumArms> queues{&left, &right};
    for (Arm arm : kArms) {
      vision::ResultReader& reader = readers_[idx(arm)];
      if (reader.update(*queues[idx(arm)], t_ns) == vision::ReadStatus::kFresh) {
        ++res.fresh_results;
        ++fresh_;
        use(reader.latest());
      }
    }
    res.measurements = static_cast<int>(measurements_ - before);
    res.have_estimate = filter_.valid();
    if (t_first_ns_ < 0) t_first_ns_ = t_ns;
    if (!filter_.valid() && search_.enabled &&
        static_cast<double>(t_ns - t_first_ns_) * 1e-9 >= search_.delay_s) {
      // 3a. Search: the next offset's poses, reached and held for dwell_s, then the one after.
      res.searching = true;
      bool there = true;
      for (Arm arm : kArms) {
        search_target_.X_BT[idx(arm)] = X_BT_start_[idx(arm)];
        search_target_.X_BT[idx(arm)].p += search_.offsets_B_m[search_leg_];
        there = there && (kin_.X_BT[idx(arm)].p - search_target_.X_BT[idx(arm)].p).norm() <= search_.arrive_m;
      }
      if (there && arrived_ns_ < 0) {
        arrived_ns_ = t_ns;
        ++search_legs_;
      }
      if (arrived_ns_ >= 0 && static_cast<double>(t_ns - arrived_ns_) * 1e-9 >= search_.dwell_s) {
        search_leg_ = (search_leg_ + 1) % search_.offsets_B_m.size();
        arrived_ns_ = -1;
      }
      res.control_status = controller_.step(kin_, q_cmd_, kin_cmd_, search_target_, out_);
      if (res.control_status == control::Status::kOk && out_.dq_rad.allFinite()) {
        dq = out_.dq_rad;
      } else {
        faulted_ = true;
      }
    } else if (filter_.valid()) {
      control::servo_rhs(kin_, filter_.estimate(), object_, servo_, half_fov_[0], controller_.gains(),
                         controller_.error_limits(), Ja_, rhs_, terms_);
      if (terms_.fov_active) ++fov_cycles_;
      if (terms_.object_active) ++object_cycles_;
      if (terms_.body_active) ++body_cycles_;
      res.control_status = controller_.solve(kin_, q_cmd_, kin_cmd_, Ja_, rhs_, out_);
      if (res.control_status == control::Status::kOk && out_.dq_rad.allFinite()) {
        dq = out_.dq_rad;
      } else {
        faulted_ = true;
      }
    }
  }
  res.write_status = link_.write(dq);
  if (res.write_status == control::LinkStatus::kOk) {
    q_cmd_ += dq;
  } else {
    faulted_ = true;
  }
  res.faulted = faulted_;
  return res;
}

control::ServoObject servo_object(const control::DualArmModel& model, const config::ObjectParams& object,
                                  const control::TagLayout& layout) {
  control::ServoObject s;
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  for (Arm arm : kArms) {
    const std::size_t a = idx(arm);
    s.contacts[a] = {object.contacts[a].p_O, object.contacts[a].n_O};
    s.x_hint_O[a] = kin.X_BT[a].R.col(0);
    bool found = false;
    for (const control::TagPlane& plane : layout.planes) {
      if (plane.contact == static_cast<int>(a)) {
        s.X_OG_target[a] = plane.X_OP * plane.target.X_PG();
        found = true;
        break;
      }
    }
    if (!found)
      throw std::invalid_argument("tag layout of " + object.name + ": no plane for contact " + std::to_string(a));
  }
  return s;
}

control::Vector15d observation_pose(const control::DualArmModel& model, double back_m) {
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  control::TaskTarget target;
  for (Arm arm : kArms) {
    const std::size_t a = idx(arm);
    target.X_BT[a] = kin.X_BT[a];
    // Back out along the pad's own axis (away from what it faces).
    target.X_BT[a].p -= back_m * kin.X_BT[a].R.col(2);
  }
  control::TaskControlParams p;
  p.joint_velocity_limit_rad_s = 1.0;
  control::TaskSpaceController ctl(model, p);
  control::Vector15d q = model.q_home();
  control::TaskControlOutput out;
  for (int i = 0; i < 20000; ++i) {
    control::forward_kinematics(model, q, kin);
    if (ctl.step(kin, q, kin, target, out) != control::Status::kOk) break;
    q += out.dq_rad;
    if (out.error.norm() < 1e-7) break;
  }
  control::forward_kinematics(model, q, kin);
  for (Arm arm : kArms) {
    const std::size_t a = idx(arm);
    if ((kin.X_BT[a].p - target.X_BT[a].p).norm() > 1e-4)
      throw std::runtime_error("observation pose: the arms cannot back out by " + std::to_string(back_m) + " m");
  }
  return q;
}

Transform default_placement(const control::DualArmModel& model, const config::ObjectParams& object) {
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  const Vector3d mid = 0.5 * (kin.X_BT[0].p + kin.X_BT[1].p);
  const Vector3d c_mid_O = 0.5 * (object.contacts[0].p_O + object.contacts[1].p_O);
  return Transform{control::Matrix3d::Identity(), mid - c_mid_O};
}

Transform random_placement(const control::DualArmModel& model, const config::ObjectParams& object,
                           std::uint64_t seed) {
  SplitMix rng{seed * 0x2545F4914F6CDD1DULL + 17};
  const Transform X0 = default_placement(model, object);
  const Vector3d shift(rng.uniform(-0.06, 0.06), rng.uniform(-0.02, 0.02), rng.uniform(-0.05, 0.05));
  const double yaw = rng.uniform(-15.0, 15.0) * std::numbers::pi / 180.0;
  // Yaw about the contacts' midpoint (the object turns in place on the table).
  const Vector3d c_B = X0 * (0.5 * (object.contacts[0].p_O + object.contacts[1].p_O));
  const control::Matrix3d R = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  Transform X;
  X.R = R * X0.R;
  X.p = R * (X0.p - c_B) + c_B + shift;
  return X;
}

LocateSimSummary run_locate_sim(const control::DualArmModel& model, const LocateSimOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  LocateSimSummary s;
  s.object = o.object.name;
  const Transform X_BO = o.X_BO ? *o.X_BO : default_placement(model, o.object);
  s.X_BO_true = X_BO;
  const control::ServoObject object = servo_object(model, o.object, o.layout);
  const control::TaskTarget truth_target = control::desired_tool_poses(X_BO, object, o.servo.standoff_m);
  if (o.frame_cycles < 1) throw std::invalid_argument("frame_cycles must be >= 1");

  hostsim::PlantParams plant;
  plant.noise_std_rad = o.noise_std_rad;
  plant.seed = o.seed;
  const control::Vector15d q0 = observation_pose(model, o.back_m);
  hostsim::SimulatedRobot robot(model, plant, q0);

  const std::array<control::CameraIntrinsics, control::kNumArms> K{model.camera_intrinsics(Arm::kLeft),
                                                                   model.camera_intrinsics(Arm::kRight)};
  // The camera's frame period must not exceed the publishing period (one frame per publish).
  const double publish_hz = 1.0 / (plant.period_s * o.frame_cycles);
  std::array<std::unique_ptr<hostsim::SimulatedCamera>, control::kNumArms> cameras;
  std::array<std::unique_ptr<vision::CameraPipeline>, control::kNumArms> pipelines;
  for (Arm arm : kArms) {
    cameras[idx(arm)] = std::make_unique<hostsim::SimulatedCamera>(K[idx(arm)], o.layout, o.effects, o.seed * 2 + idx(arm),
                                                                   publish_hz * 1.01);
    vision::PipelineParams pp;
    pp.arm = arm;
    pp.idle_sleep_ns = 200'000;
    pipelines[idx(arm)] = std::make_unique<vision::CameraPipeline>(*cameras[idx(arm)], o.layout, pp);
  }
  control::TaskControlParams cp;
  cp.period_s = plant.period_s;
  LocateCycle cycle(model, robot, o.layout, object, o.servo, cp, K, o.gate);
  if (!cycle.initialize()) throw std::runtime_error("locate: no valid measurement from the simulated robot");
  std::array<vision::ResultQueue, control::kNumArms> to_cycle;
  std::array<DelayLine<vision::VisionResult, 16, &vision::VisionResult::t_capture_ns>, control::kNumArms> delay;
  const auto period_ns = static_cast<std::int64_t>(std::llround(plant.period_s * 1e9));
  const auto latency_ns = static_cast<std::int64_t>(std::llround(o.latency_s * 1e9));
  for (auto& p : pipelines) p->start();

  const auto max_cycles = static_cast<std::uint64_t>(std::ceil(o.max_time_s / plant.period_s));
  const auto settle_cycles = static_cast<std::uint64_t>(std::ceil(o.settle_s / plant.period_s));
  std::uint64_t streak = 0, n = 0;
  std::uint64_t published = 0;
  double wait_s_sum = 0.0;
  bool aligned = false;
  control::KinematicsData kin_true;
  for (; n < max_cycles; ++n) {
    const std::int64_t t_ns = static_cast<std::int64_t>(n) * period_ns;
    if (n % static_cast<std::uint64_t>(o.frame_cycles) == 0) {
      // Publish this frame's scene from the true configuration, then wait for both results.
      control::forward_kinematics(model, robot.q_true(), kin_true);
      for (Arm arm : kArms) cameras[idx(arm)]->set_scene(kin_true.X_BC[idx(arm)].inverse() * X_BO, t_ns);
      ++published;
      const auto w0 = std::chrono::steady_clock::now();
      for (Arm arm : kArms) {
        vision::CameraPipeline& p = *pipelines[idx(arm)];
        for (;;) {
          const vision::PipelineStats st = p.stats();
          if (st.pushed + st.queue_full >= published) break;
          if (st.grab_errors > 0) throw std::runtime_error("locate: camera grab error");
          if (std::chrono::steady_clock::now() - w0 > std::chrono::seconds(10))
            throw std::runtime_error("locate: the vision pipeline did not deliver a frame within 10 s");
          std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
        vision::VisionResult r;
        while (p.results().try_pop(r)) (void)delay[idx(arm)].push(r);
      }
      wait_s_sum += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    }
    for (Arm arm : kArms) delay[idx(arm)].deliver(t_ns, latency_ns, to_cycle[idx(arm)]);
    const LocateCycleResult res = cycle.step(t_ns, to_cycle[0], to_cycle[1]);
    if (res.faulted) {
      s.status = "fault";
      s.fault = res.control_status != control::Status::kOk ? "control" : "link";
      ++n;
      break;
    }
    // Alignment against the TRUE object's desired poses, at the true configuration.
    control::forward_kinematics(model, robot.q_true(), kin_true);
    bool within = true;
    for (Arm arm : kArms) {
      const std::size_t a = idx(arm);
      const double pe = (kin_true.X_BT[a].p - truth_target.X_BT[a].p).norm();
      const double re = control::rotation_angle_between(kin_true.X_BT[a].R, truth_target.X_BT[a].R);
      s.arms[a] = {pe, re, kin_true.X_BT[a].p};
      within = within && pe <= o.tol_pos_m && re <= o.tol_rot_rad;
    }
    if (o.trace != nullptr && o.trace_every > 0 && n % static_cast<std::uint64_t>(o.trace_every) == 0) {
      LocateTraceSample ts;
      ts.t_s = static_cast<double>(t_ns) * 1e-9;
      for (Arm arm : kArms) {
        const std::size_t a = idx(arm);
        ts.e_p_m[a] = kin_true.X_BT[a].p - truth_target.X_BT[a].p;
        const Eigen::AngleAxisd aa(control::Matrix3d(kin_true.X_BT[a].R * truth_target.X_BT[a].R.transpose()));
        ts.e_R_rad[a] = aa.angle() * aa.axis();
      }
      o.trace->push_back(ts);
    }
    streak = within ? streak + 1 : 0;
    if (o.progress != nullptr && n % 500 == 0)
      std::fprintf(o.progress, "t=%.1f s  err L %.1f mm %.3f rad  R %.1f mm %.3f rad  measurements %llu\n",
                   static_cast<double>(t_ns) * 1e-9, s.arms[0].pos_err_m * 1e3, s.arms[0].rot_err_rad,
                   s.arms[1].pos_err_m * 1e3, s.arms[1].rot_err_rad,
                   static_cast<unsigned long long>(cycle.measurements()));
    if (streak >= settle_cycles) {
      aligned = true;
      s.aligned_after_s = static_cast<double>(n + 1 - streak) * plant.period_s;
      ++n;
      break;
    }
  }
  for (auto& p : pipelines) p->stop();

  s.cycles = n;
  s.simulated_time_s = static_cast<double>(n) * plant.period_s;
  if (s.status != "fault") s.status = aligned ? "aligned" : "not_aligned";
  if (cycle.filter().valid()) {
    s.estimate_err_m = (cycle.filter().estimate().p - X_BO.p).norm();
    s.estimate_err_rad = control::rotation_angle_between(cycle.filter().estimate().R, X_BO.R);
  }
  for (Arm arm : kArms) s.camera_intrinsics[idx(arm)] = cameras[idx(arm)]->intrinsics();
  s.frames = published;
  s.measurements = cycle.measurements();
  s.search_legs = cycle.search_legs();
  s.vision_rate_hz = s.simulated_time_s > 0.0
                         ? static_cast<double>(cycle.fresh_results()) / s.simulated_time_s / double{control::kNumArms}
                         : 0.0;
  s.vision_latency_ms = o.latency_s * 1e3;
  s.processing_ms_mean = published > 0 ? wait_s_sum / static_cast<double>(published) * 1e3 : 0.0;
  s.fov_active_cycles = cycle.fov_active_cycles();
  s.object_active_cycles = cycle.object_active_cycles();
  s.body_active_cycles = cycle.body_active_cycles();
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return s;
}

}  // namespace dualarm::firmware

// The visual-servoing cycle (locate_cycle.hpp).
#include <dualarm/firmware/locate_cycle.hpp>

#include <dualarm/firmware/executive.hpp>
#include <dualarm/vision/plane_pose.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::Transform;
using control::Vector3d;

namespace {

constexpr auto idx(Arm arm) noexcept { return static_cast<std::size_t>(control::arm_index(arm)); }

}  // namespace

LocateCycle::LocateCycle(CycleCore& core, const control::TagLayout& layout, const control::ServoObject& object,
                         const control::VisualServoParams& servo, const control::TaskControlParams& control_params,
                         const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics, LocateGate gate,
                         std::int64_t max_result_age_ns)
    : core_(core),
      object_(object),
      servo_(servo),
      gate_(gate),
      controller_(core.model(), control_params),
      readers_{vision::ResultReader(max_result_age_ns), vision::ResultReader(max_result_age_ns)} {
  if (auto e = control::validate(servo)) throw std::invalid_argument(e->field + ": " + e->message);
  num_planes_ = std::min(layout.planes.size(), kLocateMaxPlanes);
  for (std::size_t i = 0; i < num_planes_; ++i) X_OP_[i] = layout.planes[i].X_OP;
  for (Arm arm : kArms) half_fov_[idx(arm)] = control::half_field_of_view(intrinsics[idx(arm)]);
}

void LocateCycle::start() noexcept { X_BT_start_ = core_.kinematics().X_BT; }

void LocateCycle::use(const vision::VisionResult& r) noexcept {
  const Arm arm = r.arm;
  Transform X_BF;
  if (!history_.at(r.t_capture_ns, arm, X_BF)) return;
  const std::size_t n = std::min(r.num_planes, num_planes_);
  for (std::size_t i = 0; i < n; ++i) {
    const vision::PlaneResult& p = r.planes[i];
    if (!p.valid || p.num_votes < gate_.min_votes || p.confidence < gate_.min_confidence) continue;
    if (!p.X_CP.R.allFinite() || !p.X_CP.p.allFinite()) continue;  // never into the estimate (nor the targets)
    const Transform X_BP = X_BF * core_.model().X_FC(arm) * p.X_CP;
    p_BP_latest_[i] = X_BP.p;
    plane_seen_[i] = true;
    const Transform X_BO_plane = X_BP * X_OP_[i].inverse();  // vision::object_in_base()
    // Both contact planes seen: their centres fix the rotation across the squeeze axis.
    const bool both = num_planes_ >= 2 && plane_seen_[0] && plane_seen_[1];
    filter_.update(
        both ? control::two_plane_object_pose(X_BO_plane, p_BP_latest_[0], p_BP_latest_[1], X_OP_[0].p, X_OP_[1].p)
             : X_BO_plane);
    ++measurements_;
  }
}

LocateCycleResult LocateCycle::step(const CycleClock& clock, vision::ResultQueue& left, vision::ResultQueue& right,
                                    bool log_compute_time) noexcept {
  LocateCycleResult res;
  const std::int64_t t_ns = clock.t_ns;
  res.read_status = core_.begin();
  control::Vector15d dq = control::Vector15d::Zero();
  if (core_.ok()) {
    core_.update_kinematics();
    const control::KinematicsData& kin = core_.kinematics();
    const control::KinematicsData& kin_cmd = core_.commanded_kinematics();
    history_.push(t_ns, kin.X_BF);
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
    bool control_ran = false;
    if (!filter_.valid() && search_.enabled && static_cast<double>(t_ns - t_first_ns_) * 1e-9 >= search_.delay_s) {
      // 3a. Search: the next offset's poses, reached and held for dwell_s, then the one after.
      res.searching = true;
      bool there = true;
      for (Arm arm : kArms) {
        search_target_.X_BT[idx(arm)] = X_BT_start_[idx(arm)];
        search_target_.X_BT[idx(arm)].p += search_.offsets_B_m[search_leg_];
        there = there && (kin.X_BT[idx(arm)].p - search_target_.X_BT[idx(arm)].p).norm() <= search_.arrive_m;
      }
      if (there && arrived_ns_ < 0) {
        arrived_ns_ = t_ns;
        ++search_legs_;
      }
      if (arrived_ns_ >= 0 && static_cast<double>(t_ns - arrived_ns_) * 1e-9 >= search_.dwell_s) {
        search_leg_ = (search_leg_ + 1) % search_.offsets_B_m.size();
        arrived_ns_ = -1;
      }
      res.control_status = controller_.step(kin, core_.q_cmd(), kin_cmd, search_target_, out_);
      control_ran = true;
    } else if (filter_.valid()) {
      control::servo_rhs(kin, filter_.estimate(), object_, servo_, half_fov_, controller_.gains(),
                         controller_.error_limits(), Ja_, rhs_, terms_);
      if (terms_.fov_active) ++fov_cycles_;
      if (terms_.object_active) ++object_cycles_;
      if (terms_.body_active) ++body_cycles_;
      res.control_status = controller_.solve(kin, core_.q_cmd(), kin_cmd, Ja_, rhs_, out_);
      control_ran = true;
    }
    if (control_ran) {
      if (res.control_status == control::Status::kOk) dq = out_.dq_rad;  // non-finite: the core's guard latches
      else core_.latch(CycleFault::kControl);
    }
  }
  res.write_status = core_.command(dq);
  res.fault = core_.fault();
  ++cycles_;

  // Telemetry: the motion columns, errors from the law's pose error.
  const std::int64_t compute_ns = core_.end_compute();
  if (core_.logging()) {
    CycleResult base;
    base.control_status = res.control_status;
    base.read_status = res.read_status;
    base.write_status = res.write_status;
    for (Arm arm : kArms) {
      const int row = control::task_row(arm);
      base.pos_err_m[idx(arm)] = out_.error.segment<3>(row + 3).norm();
      base.rot_err_rad[idx(arm)] = 2.0 * std::asin(std::min(1.0, out_.error.segment<3>(row).norm()));
    }
    std::uint32_t flags = core_.flags();
    if (!core_.ok()) flags |= kFlagFault;
    TelemetryRow& row = core_.row();
    fill_motion_row(
        row, annotated_ ? ann_cycle_ : cycles_ - 1, clock, base, core_.measurement(), core_.q_cmd(), dq, out_, flags,
        log_compute_time ? static_cast<double>(compute_ns) * 1e-3 : std::numeric_limits<double>::quiet_NaN());
    if (annotated_) row.sup_state = ann_state_;
    core_.push_row();
  }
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

Transform default_placement(const control::DualArmModel& model, const config::ObjectParams& object) {
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  const Vector3d mid = 0.5 * (kin.X_BT[0].p + kin.X_BT[1].p);
  const Vector3d c_mid_O = 0.5 * (object.contacts[0].p_O + object.contacts[1].p_O);
  return Transform{control::Matrix3d::Identity(), mid - c_mid_O};
}

}  // namespace dualarm::firmware

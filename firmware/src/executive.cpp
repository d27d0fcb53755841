#include <dualarm/firmware/executive.hpp>

#include <cmath>
#include <limits>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::Status;

void fill_motion_row(TelemetryRow& row, std::uint64_t cycle, const CycleClock& clock, const CycleResult& res,
                     const control::JointMeasurement& meas, const control::Vector15d& q_cmd,
                     const control::Vector15d& dq, const control::TaskControlOutput& out, std::uint32_t flags,
                     double compute_us) noexcept {
  if (out.velocity_scale < 1.0) flags |= kFlagVelocityLimited;
  if (out.position_limited) flags |= kFlagPositionLimited;
  if (out.wall_limited) flags |= kFlagWallLimited;
  row.cycle = cycle;
  row.t_s = clock.t_s;
  for (int i = 0; i < control::kNumJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    row.q_meas[k] = meas.q_rad[i];
    row.q_cmd[k] = q_cmd[i];
    row.dq[k] = dq[i];
  }
  for (int i = 0; i < control::kTaskDim; ++i) row.error[static_cast<std::size_t>(i)] = out.error[i];
  row.pos_err_m = res.pos_err_m;
  row.rot_err_rad = res.rot_err_rad;
  row.sigma_min = out.sigma_min;
  row.damping = out.damping;
  row.velocity_scale = out.velocity_scale;
  row.flags = flags;
  row.control_status = static_cast<std::uint8_t>(res.control_status);
  row.link_status = static_cast<std::uint8_t>(res.read_status);
  row.wake_latency_us = clock.wake_latency_us;
  row.period_us = clock.period_us;
  row.compute_us = compute_us;
  row.missed = clock.missed;
}

ControlCycle::ControlCycle(CycleCore& core, const control::TaskControlParams& control)
    : core_(core), controller_(core.model(), control) {}

void ControlCycle::start() noexcept { target_.X_BT = core_.kinematics().X_BT; }

CycleResult ControlCycle::step(const CycleClock& clock, bool log_compute_time) noexcept {
  CycleResult res;

  // 1. Measurement.
  res.read_status = core_.begin();

  // 2. Control (only on valid data and without a latched fault; otherwise hold).
  control::Vector15d dq = control::Vector15d::Zero();
  if (core_.ok()) {
    core_.update_kinematics();
    res.control_status = controller_.step(core_.kinematics(), core_.q_cmd(), core_.commanded_kinematics(), target_,
                                          out_);
    if (res.control_status == Status::kOk) {
      dq = out_.dq_rad;
    } else {
      core_.latch(CycleFault::kControl);
    }
  }
  // 3. NaN never reaches the robot; 4. command (a zero vector is the hold / keep-alive).
  res.write_status = core_.command(dq);
  res.fault = core_.fault();

  const control::KinematicsData& kin = core_.kinematics();
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    res.pos_err_m[a] = (kin.X_BT[a].p - target_.X_BT[a].p).norm();
    res.rot_err_rad[a] = control::rotation_angle_between(kin.X_BT[a].R, target_.X_BT[a].R);
  }
  ++cycles_;

  // 5. Telemetry.
  const std::int64_t compute_ns = core_.end_compute();
  if (core_.logging()) {
    std::uint32_t flags = core_.flags();
    if (!core_.ok()) flags |= kFlagFault;
    fill_motion_row(
        core_.row(), cycles_ - 1, clock, res, core_.measurement(), core_.q_cmd(), dq, out_, flags,
        log_compute_time ? static_cast<double>(compute_ns) * 1e-3 : std::numeric_limits<double>::quiet_NaN());
    core_.push_row();
  }
  return res;
}

}  // namespace dualarm::firmware

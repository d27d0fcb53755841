#include <dualarm/firmware/cycle_core.hpp>

namespace dualarm::firmware {

using control::LinkStatus;

const char* to_string(CycleFault f) noexcept {
  switch (f) {
    case CycleFault::kNone: return "none";
    case CycleFault::kLinkLost: return "link_lost";
    case CycleFault::kLinkStale: return "link_stale";
    case CycleFault::kNonFiniteMeasurement: return "non_finite_measurement";
    case CycleFault::kControl: return "control_error";
    case CycleFault::kLinkWrite: return "link_write";
  }
  return "unknown";
}

namespace {

// Step 1 of every cycle: read the joint angles and apply the link rules (kNoData for more than
// `stale_cycles_max` cycles: kLinkStale; kLost or an error: kLinkLost; NaN: kNonFiniteMeasurement).
// @return the fault to latch, or kNone. Real-time safe: no allocation, no locks, no throw.
CycleFault read_joint_angles(control::RobotLink& link, control::JointMeasurement& meas, int stale_cycles_max,
                             int& stale_cycles, LinkStatus& status, std::uint32_t& flags) noexcept {
  CycleFault fault = CycleFault::kNone;
  status = link.read(meas);
  if (status == LinkStatus::kOk) {
    stale_cycles = 0;
  } else if (status == LinkStatus::kNoData) {
    flags |= kFlagLinkNoData;
    if (++stale_cycles > stale_cycles_max) fault = CycleFault::kLinkStale;
  } else {
    fault = CycleFault::kLinkLost;
  }
  if (fault == CycleFault::kNone && !meas.q_rad.allFinite()) fault = CycleFault::kNonFiniteMeasurement;
  return fault;
}

}  // namespace

CycleCore::CycleCore(const control::DualArmModel& model, control::RobotLink& link, int stale_cycles_max,
                     TelemetryRing* ring)
    : model_(model),
      link_(link),
      stale_cycles_max_(stale_cycles_max),
      ring_(ring),
      timing_(std::make_unique<TimingStats>()) {}

bool CycleCore::initialize() {
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (link_.read(meas_) == LinkStatus::kOk && meas_.q_rad.allFinite()) {
      q_cmd_ = meas_.q_rad;
      control::forward_kinematics(model_, meas_.q_rad, kin_);
      control::forward_kinematics(model_, q_cmd_, kin_cmd_);
      stale_cycles_ = 0;
      return true;
    }
  }
  return false;
}

LinkStatus CycleCore::begin() noexcept {
  t0_ns_ = monotonic_now_ns();
  flags_ = 0;
  LinkStatus status = LinkStatus::kOk;
  latch(read_joint_angles(link_, meas_, stale_cycles_max_, stale_cycles_, status, flags_));
  if (status == LinkStatus::kNoData) ++no_data_reads_;
  return status;
}

void CycleCore::update_kinematics() noexcept {
  control::forward_kinematics(model_, meas_.q_rad, kin_);
  control::forward_kinematics(model_, q_cmd_, kin_cmd_);
}

void CycleCore::update_commanded_kinematics() noexcept { control::forward_kinematics(model_, q_cmd_, kin_cmd_); }

LinkStatus CycleCore::command(control::Vector15d& dq) noexcept {
  if (!dq.allFinite()) {
    dq.setZero();
    ++nonfinite_guarded_;
    latch(CycleFault::kControl);
  }
  const LinkStatus st = link_.write(dq);
  if (st == LinkStatus::kOk) {
    q_cmd_ += dq;
  } else {
    latch(CycleFault::kLinkWrite);
  }
  return st;
}

std::int64_t CycleCore::end_compute() noexcept {
  const std::int64_t dt = monotonic_now_ns() - t0_ns_;
  timing_->compute.add(dt);
  return dt;
}

}  // namespace dualarm::firmware

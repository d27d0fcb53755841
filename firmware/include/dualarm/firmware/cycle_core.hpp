#pragma once
/// @file What every phase of the 500 Hz cycle shares: the robot link and its staleness rule, the
/// measurement, the kinematics at the measured and at the commanded configuration, the commanded
/// joints q_cmd, the fault latch with the fault's real cause, the NaN guard and the write, the
/// telemetry row and its ring, and the compute-time statistics.
///
/// One CycleCore drives one robot. The phases (ControlCycle, LocateCycle, GraspCycle) each hold a
/// reference to the same core, so a hand-over from one phase to the next (locate -> approach in
/// the mission) moves nothing: the next phase simply starts using the core the previous one left.
///
/// A phase's step() is, in order:
///   core.begin()                 read the joint angles, apply the link rules, latch
///   core.update_kinematics()     forward kinematics at q_meas and at q_cmd
///   ... the phase's own law ...  (only while core.ok(); otherwise dq = 0: hold)
///   core.command(dq)             NaN guard, write, q_cmd += dq on success
///   core.end_compute()           the compute time of this cycle
///   fill core.row(), core.push_row()
/// All of it is real-time safe: no allocation, no locks, no exceptions, no blocking calls.

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/firmware/telemetry.hpp>
#include <dualarm/firmware/timing.hpp>

#include <cstdint>
#include <memory>

namespace dualarm::firmware {

/// Bits of TelemetryRow::flags.
enum CycleFlags : std::uint32_t {
  kFlagVelocityLimited = 1u << 0,
  kFlagPositionLimited = 1u << 1,
  kFlagWallLimited = 1u << 2,
  kFlagLinkNoData = 1u << 3,
  kFlagFault = 1u << 4,
};

/// Why the cycle latched a fault (it then holds: zero increments, every cycle).
enum class CycleFault : std::uint8_t {
  kNone = 0,
  kLinkLost,              ///< the robot link declared loss
  kLinkStale,             ///< no fresh measurement for stale_cycles_max cycles
  kNonFiniteMeasurement,  ///< NaN/Inf joint angles from the link
  kControl,               ///< the controller returned an error status, or a non-finite increment
  kLinkWrite,             ///< the link refused or failed a write
};
const char* to_string(CycleFault f) noexcept;

/// Clock facts of one cycle, filled by the runner.
struct CycleClock {
  std::uint64_t n = 0;    ///< the cycle's index since the runner started
  double t_s = 0.0;       ///< cycle time [s] (lockstep: n * period; real time: deadline - start)
  std::int64_t t_ns = 0;  ///< the same in ns
  double wake_latency_us = 0.0;
  double period_us = 0.0;
  std::uint32_t missed = 0;
};

/// The shared state of the cycle (see the file comment). Constructed at start-up; every member
/// function but initialize() is real-time safe.
class CycleCore {
 public:
  /// @param stale_cycles_max cycles without a fresh measurement before kLinkStale
  /// @param ring telemetry ring, or nullptr for none. The model and link must outlive the core.
  CycleCore(const control::DualArmModel& model, control::RobotLink& link, int stale_cycles_max, TelemetryRing* ring);

  /// Reads the first measurement (up to three tries) and anchors q_cmd to it; kinematics at it.
  /// Start-up only. @return false if the link gave no valid measurement.
  [[nodiscard]] bool initialize();

  /// Starts a cycle: the compute timer, the flags, the read and its link rules (kNoData for more
  /// than stale_cycles_max cycles: kLinkStale; kLost or an error: kLinkLost; NaN angles:
  /// kNonFiniteMeasurement), latched.
  /// @return the read status. @note Real-time safe.
  control::LinkStatus begin() noexcept;
  /// Forward kinematics at the measured and at the commanded configuration. @note Real-time safe.
  void update_kinematics() noexcept;
  /// Kinematics at the commanded configuration only (after a hand-over). @note Real-time safe.
  void update_commanded_kinematics() noexcept;
  /// The last step of the law: non-finite increments become zeros and latch kControl (NaN never
  /// reaches the robot); then the write (a zero vector is the hold), q_cmd += dq on success, a
  /// failed write latches kLinkWrite. `dq` is left as sent. @note Real-time safe.
  control::LinkStatus command(control::Vector15d& dq) noexcept;
  /// Ends the cycle's compute time (into timing().compute). @return it [ns]. @note Real-time safe.
  std::int64_t end_compute() noexcept;

  /// Latches `f` unless a fault is latched already (the first cause stays). @note Real-time safe.
  void latch(CycleFault f) noexcept {
    if (fault_ == CycleFault::kNone) fault_ = f;
  }
  bool ok() const noexcept { return fault_ == CycleFault::kNone; }
  CycleFault fault() const noexcept { return fault_; }
  /// This cycle's flags (kFlagLinkNoData from the read; phases add theirs).
  std::uint32_t& flags() noexcept { return flags_; }
  void set_stale_cycles_max(int cycles) noexcept { stale_cycles_max_ = cycles; }
  int stale_cycles_max() const noexcept { return stale_cycles_max_; }

  const control::DualArmModel& model() const noexcept { return model_; }
  const control::JointMeasurement& measurement() const noexcept { return meas_; }
  const control::KinematicsData& kinematics() const noexcept { return kin_; }
  const control::KinematicsData& commanded_kinematics() const noexcept { return kin_cmd_; }
  const control::Vector15d& q_cmd() const noexcept { return q_cmd_; }

  /// The telemetry row of this cycle (filled by the phase) and its push (a full ring drops the
  /// row and counts it). @note Real-time safe.
  bool logging() const noexcept { return ring_ != nullptr; }
  TelemetryRow& row() noexcept { return row_; }
  void push_row() noexcept {
    if (ring_ != nullptr && !ring_->try_push(row_)) ++telemetry_dropped_;
  }
  std::uint64_t telemetry_dropped() const noexcept { return telemetry_dropped_; }
  std::uint64_t nonfinite_guarded() const noexcept { return nonfinite_guarded_; }
  /// Periods whose read brought no new measurement (kNoData), in all.
  std::uint64_t no_data_reads() const noexcept { return no_data_reads_; }
  const TimingStats& timing() const noexcept { return *timing_; }
  TimingStats& timing() noexcept { return *timing_; }

 private:
  const control::DualArmModel& model_;
  control::RobotLink& link_;
  int stale_cycles_max_;
  TelemetryRing* ring_;
  control::JointMeasurement meas_{};
  control::KinematicsData kin_{};
  control::KinematicsData kin_cmd_{};
  control::Vector15d q_cmd_ = control::Vector15d::Zero();
  TelemetryRow row_{};
  std::unique_ptr<TimingStats> timing_;
  CycleFault fault_ = CycleFault::kNone;
  std::uint32_t flags_ = 0;
  int stale_cycles_ = 0;
  std::int64_t t0_ns_ = 0;
  std::uint64_t telemetry_dropped_ = 0;
  std::uint64_t nonfinite_guarded_ = 0;
  std::uint64_t no_data_reads_ = 0;
};

}  // namespace dualarm::firmware

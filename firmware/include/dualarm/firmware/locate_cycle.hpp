#pragma once
/// @file The visual-servoing cycle (paper Sec. V.A, Figs. 17-18): the 500 Hz LocateCycle reads the
/// wrist cameras' results through ResultReader (age rule), places the object in B with the flange
/// pose of each frame's capture time, filters the estimate and servos both tools to the desired
/// poses of control/visual_servo.hpp with its three potentials. docs/vision.md, "Visual servoing".
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/control/visual_servo.hpp>
#include <dualarm/firmware/cycle_core.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/vision/pipeline.hpp>

#include <array>
#include <cstdint>

namespace dualarm::firmware {

/// Largest number of tag planes the cycle places the object from.
inline constexpr std::size_t kLocateMaxPlanes = vision::kMaxPlanes;

/// What the cycle takes from a vision result.
struct LocateGate {
  int min_votes = 3;            ///< tags that agreed with the plane's normal
  double min_confidence = 0.3;  ///< PlaneResult::confidence
};

/// The search when no tag plane has been accepted yet (the planes out of the cameras' view from
/// the observation pose). After delay_s without a measurement both tools move together, their
/// orientations held, round a ring of `offsets_B_m` (in B, from where they started: up, then
/// forward, down, back; each reached within arrive_m and held dwell_s, a few frames through the
/// pipeline), round and round, until the first plane is accepted; the servo then takes over from
/// wherever they are (frames taken on the way count too). The offsets keep the pads beside the
/// object's contact planes (they move along x and z only, never towards the object along y), at
/// most 5 cm lower than the start (the table).
struct LocateSearch {
  bool enabled = true;
  double delay_s = 0.8;     ///< [s] after the first cycle
  double dwell_s = 0.25;    ///< [s] at each offset after arriving
  double arrive_m = 0.015;  ///< [m] both tools within this of the offset's pose
  std::array<control::Vector3d, 8> offsets_B_m{control::Vector3d(0.0, 0.0, 0.07),  control::Vector3d(0.08, 0.0, 0.07),
                                               control::Vector3d(0.08, 0.0, 0.0),  control::Vector3d(0.08, 0.0, -0.05),
                                               control::Vector3d(0.0, 0.0, -0.05), control::Vector3d(-0.08, 0.0, -0.05),
                                               control::Vector3d(-0.08, 0.0, 0.0), control::Vector3d(-0.08, 0.0, 0.07)};
};

/// Per-cycle outcome.
struct LocateCycleResult {
  control::Status control_status = control::Status::kOk;
  control::LinkStatus read_status = control::LinkStatus::kOk;
  control::LinkStatus write_status = control::LinkStatus::kOk;
  bool have_estimate = false;            ///< the object has been placed at least once
  int fresh_results = 0;                 ///< fresh results read this cycle (both cameras)
  int measurements = 0;                  ///< plane measurements that passed the gate this cycle
  bool searching = false;                ///< no plane yet: the tools are moving through LocateSearch
  CycleFault fault = CycleFault::kNone;  ///< the core's latched fault, with its cause
};

/// The visual-servoing cycle: one RobotLink, two result queues. Construct at start-up (copies
/// what it needs from the layout into fixed-size storage; may throw); step() is real-time safe.
class LocateCycle {
 public:
  /// The core (and through it the model and the robot link) must outlive the cycle.
  /// @throws std::invalid_argument for invalid servo parameters.
  LocateCycle(CycleCore& core, const control::TagLayout& layout, const control::ServoObject& object,
              const control::VisualServoParams& servo, const control::TaskControlParams& control_params,
              const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics, LocateGate gate = {},
              std::int64_t max_result_age_ns = 200'000'000);

  /// Holds where the core has the robot (after its initialize()); a search starts from here.
  /// @note Real-time safe.
  void start() noexcept;

  /// One cycle at robot time clock.t_ns: measure, record the flange poses, read both queues,
  /// update the object estimate, servo (hold until the object has been seen), command, one
  /// telemetry row. @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] LocateCycleResult step(const CycleClock& clock, vision::ResultQueue& left, vision::ResultQueue& right,
                                       bool log_compute_time) noexcept;

  /// What the next telemetry rows carry besides the cycle's own data: the run's cycle index and
  /// the supervisor state (MissionCycle). @note Real-time safe.
  void annotate(std::uint64_t cycle, std::uint8_t sup_state) noexcept {
    annotated_ = true;
    ann_cycle_ = cycle;
    ann_state_ = sup_state;
  }

  const control::KinematicsData& kinematics() const noexcept { return core_.kinematics(); }
  const control::JointMeasurement& measurement() const noexcept { return core_.measurement(); }
  /// The search before the first plane (start-up; default LocateSearch{}).
  void set_search(const LocateSearch& search) noexcept { search_ = search; }
  /// Search offsets reached so far (0: the planes were in view from the start).
  std::uint32_t search_legs() const noexcept { return search_legs_; }
  const control::Vector15d& q_command() const noexcept { return core_.q_cmd(); }
  CycleFault fault() const noexcept { return core_.fault(); }
  const control::ServoTerms& terms() const noexcept { return terms_; }
  const control::ObjectPoseFilter& filter() const noexcept { return filter_; }
  const control::TaskControlOutput& last_output() const noexcept { return out_; }
  std::uint64_t cycles() const noexcept { return cycles_; }
  std::uint64_t measurements() const noexcept { return measurements_; }
  std::uint64_t fresh_results() const noexcept { return fresh_; }
  std::uint64_t fov_active_cycles() const noexcept { return fov_cycles_; }
  std::uint64_t object_active_cycles() const noexcept { return object_cycles_; }
  std::uint64_t body_active_cycles() const noexcept { return body_cycles_; }

 private:
  void use(const vision::VisionResult& r) noexcept;

  CycleCore& core_;
  control::ServoObject object_;
  control::VisualServoParams servo_;
  LocateGate gate_;
  control::TaskSpaceController controller_;
  std::array<Eigen::Vector2d, control::kNumArms> half_fov_{};
  std::array<control::Transform, kLocateMaxPlanes> X_OP_{};
  std::size_t num_planes_ = 0;
  /// The latest accepted centre of each plane in B (two_plane_object_pose() needs planes 0 and 1).
  std::array<control::Vector3d, kLocateMaxPlanes> p_BP_latest_{};
  std::array<bool, kLocateMaxPlanes> plane_seen_{};
  std::array<vision::ResultReader, control::kNumArms> readers_;
  vision::FlangePoseHistory<256> history_;
  control::ObjectPoseFilter filter_;
  control::TaskControlOutput out_{};
  control::ServoTerms terms_{};
  control::Matrix12x15d Ja_ = control::Matrix12x15d::Zero();
  control::Vector12d rhs_ = control::Vector12d::Zero();
  bool annotated_ = false;
  std::uint64_t ann_cycle_ = 0;
  std::uint8_t ann_state_ = 0;
  std::uint64_t cycles_ = 0;
  std::uint64_t measurements_ = 0, fresh_ = 0, fov_cycles_ = 0, object_cycles_ = 0, body_cycles_ = 0;
  LocateSearch search_{};
  std::int64_t t_first_ns_ = -1;
  std::array<control::Transform, control::kNumArms> X_BT_start_{};
  std::size_t search_leg_ = 0;
  std::int64_t arrived_ns_ = -1;
  std::uint32_t search_legs_ = 0;
  control::TaskTarget search_target_{};
};

/// The servo's view of an object: its contacts, the target tag of the plane of each contact, and
/// the roll hints from the home tool poses (object at identity orientation). @throws
/// std::invalid_argument if a contact has no tag plane.
[[nodiscard]] control::ServoObject servo_object(const control::DualArmModel& model, const config::ObjectParams& object,
                                                const control::TagLayout& layout);

/// The default placement: the object's contact midpoint at the home pads' midpoint, upright.
[[nodiscard]] control::Transform default_placement(const control::DualArmModel& model,
                                                   const config::ObjectParams& object);

}  // namespace dualarm::firmware

#pragma once
/// @file `dualarm sim --scenario locate`: both arms servo to the pre-grasp alignment by vision
/// (paper Sec. V.A, Figs. 17-18). Per wrist a SimulatedCamera renders the object's tags at the true
/// poses, a CameraPipeline thread detects them and estimates the planes; the 500 Hz LocateCycle
/// reads the results through ResultReader (age rule), places the object in B with the flange pose
/// of each frame's capture time, filters the estimate and servos both tools to the desired poses of
/// control/visual_servo.hpp with its three potentials. docs/vision.md, "Visual servoing".
///
/// Lockstep and determinism: the pipeline threads run for real, but the lockstep runner makes
/// simulated time wait for them: a frame is published every `frame_cycles` cycles, the runner
/// waits (on the wall clock, outside the cycle) until both pipelines have delivered that frame's
/// result, and hands the result to the cycle `latency_s` of simulated time after its capture. Each
/// frame is rendered from one published scene, with the noise seeded by its sequence, so a run
/// is bit-identical whatever the threads' timing.
#include <dualarm/config/object.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/control/visual_servo.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/vision/pipeline.hpp>

#include <array>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::firmware {

/// Largest number of tag planes the cycle places the object from.
inline constexpr std::size_t kLocateMaxPlanes = vision::kMaxPlanes;

/// What the cycle takes from a vision result.
struct LocateGate {
  int min_votes = 3;             ///< tags that agreed with the plane's normal
  double min_confidence = 0.3;   ///< PlaneResult::confidence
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
  std::array<control::Vector3d, 8> offsets_B_m{
      control::Vector3d(0.0, 0.0, 0.07),   control::Vector3d(0.08, 0.0, 0.07),  control::Vector3d(0.08, 0.0, 0.0),
      control::Vector3d(0.08, 0.0, -0.05), control::Vector3d(0.0, 0.0, -0.05),  control::Vector3d(-0.08, 0.0, -0.05),
      control::Vector3d(-0.08, 0.0, 0.0),  control::Vector3d(-0.08, 0.0, 0.07)};
};

/// Per-cycle outcome.
struct LocateCycleResult {
  control::Status control_status = control::Status::kOk;
  control::LinkStatus read_status = control::LinkStatus::kOk;
  control::LinkStatus write_status = control::LinkStatus::kOk;
  bool have_estimate = false;   ///< the object has been placed at least once
  int fresh_results = 0;        ///< fresh results read this cycle (both cameras)
  int measurements = 0;         ///< plane measurements that passed the gate this cycle
  bool searching = false;       ///< no plane yet: the tools are moving through LocateSearch
  bool faulted = false;
};

/// The visual-servoing cycle: one RobotLink, two result queues. Construct at start-up (copies
/// what it needs from the layout into fixed-size storage; may throw); step() is real-time safe.
class LocateCycle {
 public:
  LocateCycle(const control::DualArmModel& model, control::RobotLink& link, const control::TagLayout& layout,
              const control::ServoObject& object, const control::VisualServoParams& servo,
              const control::TaskControlParams& control_params,
              const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics, LocateGate gate = {},
              std::int64_t max_result_age_ns = 200'000'000);

  /// Reads the link once and holds there. @return false if the link gave no valid measurement.
  [[nodiscard]] bool initialize();

  /// One cycle at robot time t_ns: measure, record the flange poses, read both queues, update the
  /// object estimate, servo (hold until the object has been seen), command.
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] LocateCycleResult step(std::int64_t t_ns, vision::ResultQueue& left,
                                       vision::ResultQueue& right) noexcept;

  const control::KinematicsData& kinematics() const noexcept { return kin_; }
  const control::JointMeasurement& measurement() const noexcept { return meas_; }
  /// The link rule of the executive (read_joint_angles): kNoData for more than this many cycles
  /// in a row is a fault; a missed period before that repeats the last measurement.
  void set_stale_cycles_max(int cycles) noexcept { stale_cycles_max_ = cycles; }
  /// The search before the first plane (start-up; default LocateSearch{}).
  void set_search(const LocateSearch& search) noexcept { search_ = search; }
  /// Search offsets reached so far (0: the planes were in view from the start).
  std::uint32_t search_legs() const noexcept { return search_legs_; }
  const control::Vector15d& q_command() const noexcept { return q_cmd_; }
  const control::ServoTerms& terms() const noexcept { return terms_; }
  const control::ObjectPoseFilter& filter() const noexcept { return filter_; }
  const control::TaskControlOutput& last_output() const noexcept { return out_; }
  std::uint64_t measurements() const noexcept { return measurements_; }
  std::uint64_t fresh_results() const noexcept { return fresh_; }
  std::uint64_t fov_active_cycles() const noexcept { return fov_cycles_; }
  std::uint64_t object_active_cycles() const noexcept { return object_cycles_; }
  std::uint64_t body_active_cycles() const noexcept { return body_cycles_; }

 private:
  void use(const vision::VisionResult& r) noexcept;

  const control::DualArmModel& model_;
  control::RobotLink& link_;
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
  control::JointMeasurement meas_{};
  control::KinematicsData kin_{};
  control::KinematicsData kin_cmd_{};
  control::TaskControlOutput out_{};
  control::ServoTerms terms_{};
  control::Matrix12x15d Ja_ = control::Matrix12x15d::Zero();
  control::Vector12d rhs_ = control::Vector12d::Zero();
  control::Vector15d q_cmd_ = control::Vector15d::Zero();
  bool faulted_ = false;
  int stale_cycles_max_ = 20;
  int stale_cycles_ = 0;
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

/// The arms' start: home with each pad moved `back_m` further out along its contact normal (the
/// observation pose, from which the wrist cameras see the tag planes), by kinematic iteration.
[[nodiscard]] control::Vector15d observation_pose(const control::DualArmModel& model, double back_m);

/// The default placement: the object's contact midpoint at the home pads' midpoint, upright.
[[nodiscard]] control::Transform default_placement(const control::DualArmModel& model, const config::ObjectParams& object);

/// A random placement in the documented reachable range around the default: +-6 cm along x_B,
/// +-2 cm along y_B, +-5 cm along z_B, yaw +-15 deg about z_B (upright on a table).
[[nodiscard]] control::Transform random_placement(const control::DualArmModel& model, const config::ObjectParams& object,
                                                  std::uint64_t seed);

/// One sample of both tools' pose errors against the desired poses from the TRUE object (plots).
struct LocateTraceSample {
  double t_s = 0.0;
  std::array<control::Vector3d, control::kNumArms> e_p_m{};    ///< p_BT - p_BT_desired [m]
  std::array<control::Vector3d, control::kNumArms> e_R_rad{};  ///< rotation vector of R_BT R_desired^T [rad]
};

struct LocateSimOptions {
  config::ObjectParams object{};
  control::TagLayout layout{};
  std::optional<control::Transform> X_BO;  ///< placement; default_placement() if unset
  double back_m = 0.12;                    ///< observation pose: pads this far out of home [m]
  control::VisualServoParams servo{};
  LocateGate gate{};
  hostsim::CameraEffects effects{};        ///< rendering (supersample 2 by default, see below)
  double noise_std_rad = 1e-5;             ///< joint measurement noise of the simulated robot
  std::uint64_t seed = 1;                  ///< robot noise and camera noise seeds
  int frame_cycles = 17;                   ///< a frame every 17 cycles = 34 ms (29.4 Hz)
  double latency_s = 0.060;                ///< capture to delivery to the cycle (simulated) [s]
  double max_time_s = 12.0;                ///< give up after this much simulated time [s]
  double settle_s = 0.2;                   ///< aligned = within tolerance for this long [s]
  double tol_pos_m = 0.002;
  double tol_rot_rad = 0.02;
  std::FILE* progress = nullptr;
  std::vector<LocateTraceSample>* trace = nullptr;  ///< if set: a sample every trace_every cycles
  int trace_every = 5;
  LocateSimOptions() { effects.supersample = 2; }
};

struct LocateArmSummary {
  double pos_err_m = 0.0, rot_err_rad = 0.0;  ///< final tool pose against the desired pose from the TRUE object pose
  control::Vector3d p_BT = control::Vector3d::Zero();  ///< final tool position [m]
};

struct LocateSimSummary {
  std::string status = "not_aligned";  ///< aligned | not_aligned | fault
  std::string object;
  control::Transform X_BO_true;
  double aligned_after_s = -1.0;   ///< start of the settled streak, simulated [s]
  std::array<LocateArmSummary, control::kNumArms> arms{};
  double estimate_err_m = 0.0, estimate_err_rad = 0.0;  ///< final object estimate vs truth
  std::array<control::CameraIntrinsics, control::kNumArms> camera_intrinsics{};  ///< what the cameras rendered with
  double vision_rate_hz = 0.0;     ///< results used by the cycle per second of simulated time, per camera
  double vision_latency_ms = 0.0;  ///< capture to delivery (simulated)
  double processing_ms_mean = 0.0; ///< wall time per published frame until both pipelines delivered
  std::uint64_t frames = 0, measurements = 0;
  std::uint32_t search_legs = 0;  ///< LocateSearch offsets reached before the first plane
  std::uint64_t fov_active_cycles = 0, object_active_cycles = 0, body_active_cycles = 0;
  double simulated_time_s = 0.0, wall_time_s = 0.0;
  std::uint64_t cycles = 0;
  std::string fault;
};

/// Runs the locate scenario in lockstep. @throws std::invalid_argument / std::runtime_error at
/// start-up or if a pipeline stops delivering (10 s on the wall clock per frame).
[[nodiscard]] LocateSimSummary run_locate_sim(const control::DualArmModel& model, const LocateSimOptions& options);

}  // namespace dualarm::firmware

#pragma once
/// @file The one mission factory. Every mission is built here: on the robot (`dualarm run`) and
/// in the simulator (the whole scenario, pick, the grasp scenarios). The inputs are the robot
/// model, the object's data sheet and tag layout (config/), the options and a device set. Only
/// the devices differ between the robot and the simulator. The rules that turn the data sheet into
/// the grasp's settings live here once: the crush limit above what the grasp asks, a loose load's
/// tolerances, the squeeze gain capped by the contact stiffness, the home and the table.
///
/// Start-up only: everything here allocates and may throw. The cycle it returns is real-time safe.

#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/control/camera.hpp>
#include <dualarm/control/ft_source.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>
#include <dualarm/firmware/mission.hpp>
#include <dualarm/firmware/telemetry.hpp>

#include <array>
#include <memory>
#include <optional>

namespace dualarm::firmware {

/// One wrist's F/T sensor as mounted: the sensor frame S in the flange F and the tool below it.
struct FtMount {
  control::Transform X_FS{};
  control::ToolLoad tool{};
};

/// What the mission reads and commands. The robot's drivers (HSC, RDT or CAN, V4L2 intrinsics) or
/// the simulator's devices; both links must outlive the mission.
struct MissionDevices {
  control::RobotLink* robot = nullptr;                                 ///< the joint link
  control::FtSource* ft = nullptr;                                     ///< both wrists' F/T sensors
  std::array<FtMount, control::kNumArms> ft_mounts{};                  ///< how each sensor is mounted
  std::array<control::CameraIntrinsics, control::kNumArms> cameras{};  ///< each wrist camera
};

/// Everything a mission is built from besides the model, the object and the devices.
struct MissionOptions {
  /// The grasp's tuning (squeeze, load estimator, monitors, gains, approach). The factory completes
  /// it for the object (grasp_cycle_options()).
  GraspCycleOptions grasp{};
  /// Supervisor, teleoperation, tolerances. The factory sets X_BO_home and table_z_m.
  MissionParams mission{};
  config::GraspSettings settings{};  ///< gravity, the squeeze-gain rule
  bool compensation = true;          ///< load compensation (eq. 16)
  control::VisualServoParams servo{};
  LocateGate gate{};
  double period_s = 0.002;    ///< the HSC period [s]
  int stale_cycles_max = 20;  ///< periods without a fresh robot state before kLinkStale
  /// The mission's approach is at least this fast [m/s] (the pads start 25 mm out, after locate).
  double approach_speed_min_m_s = 0.006;
  /// The table's height under the object [m]: where it is set down. Default: the default
  /// placement's (default_placement()).
  std::optional<double> table_z_m;
};

/// The grasp cycle's options for `object` from `base`: the sensor mounts, gravity and periods,
/// load compensation on or off, the crush limit above what the grasp itself asks (2 eta_s + 1.5
/// times the data-sheet weight, at least the monitor's), the support and balance tolerances of a
/// loose load, and K_f capped by the object's stiffness at the set-point (settings). Every grasp,
/// on the robot and in every scenario, gets its options here.
[[nodiscard]] GraspCycleOptions grasp_cycle_options(const GraspCycleOptions& base, const config::ObjectParams& object,
                                                    const std::array<FtMount, control::kNumArms>& mounts,
                                                    const config::GraspSettings& settings, double period_s,
                                                    bool compensation);

/// A built mission: the cycle and what it was built with (for summaries and tests).
struct Mission {
  control::TagLayout layout{};  ///< the default layout, when an object of known pose had none
  GraspCycleOptions grasp{};
  MissionParams params{};
  control::ServoObject servo_object{};
  std::unique_ptr<MissionCycle> cycle;
};

/// Builds the mission for `object` (its data sheet) and `layout` (its tags; may be empty when
/// options.mission.X_BO_known is set) on `devices`.
/// `ring`: telemetry, or nullptr. The cycle is not yet initialized (MissionCycle::initialize()
/// reads the first measurement: call it right before cycling).
/// @throws std::invalid_argument for missing devices, an object whose contacts have no tag plane,
/// or invalid parameters.
[[nodiscard]] Mission make_mission(const control::DualArmModel& model, const config::ObjectParams& object,
                                   const control::TagLayout& layout, const MissionOptions& options,
                                   const MissionDevices& devices, TelemetryRing* ring);

}  // namespace dualarm::firmware

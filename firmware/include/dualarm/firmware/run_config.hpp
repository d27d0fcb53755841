#pragma once
/// @file The configuration of `dualarm run` (docs/run.md; config/run/example.yaml is the
/// commented reference). One YAML file names every device of the real cell: the robot's HSC
/// bridge, the two wrist F/T sensors (RDT over UDP or NETCANOEM over SocketCAN), the two wrist
/// cameras with their calibrations, the skeleton stream, the object and its tag layout, and the
/// real-time, log, supervisor and teleoperation settings.
///
/// Every rejection is a config::ConfigLoadError naming the file and the YAML path of the field
/// ("dualarm.yaml: ft.right.address: not a host:port ..."); unknown keys are rejected. Paths in
/// the file (robot model, calibrations, object, tags, log) are taken relative to the file's own
/// directory unless absolute. Start-up only.

#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/control/supervisor.hpp>
#include <dualarm/vision/teleop.hpp>

#include <array>
#include <cstdint>
#include <string>

namespace dualarm::firmware {

struct RunHscConfig {
  std::string address;           ///< the robot bridge, "host:port" (required)
  std::uint16_t local_port = 0;  ///< where the controller binds (0: ephemeral)
  int link_timeout_ms = 2000;    ///< connect: no valid state within this -> refuse
  /// Periods without a state before the link declares loss (20 = 40 ms, the robot's watchdog
  /// budget; set the robot's side to the same).
  std::uint32_t loss_cycles = 20;
  /// The network interface that faces the robot (optional; `dualarm doctor --config` checks it).
  std::string interface_name;
};

struct RunFtSensorConfig {
  std::string address;          ///< rdt: "host[:port]" (port default 49152)
  std::string interface_name;   ///< can: the SocketCAN interface (e.g. can0)
  std::uint8_t base_id = 0x20;  ///< can: the NETCANOEM base id
  // The mount and the tool below the sensor (load compensation subtracts the tool's weight; the
  // squeeze and the object's weight are read in the sensor frame). Defaults: the paper's set-up
  // as the simulator models it (Mini45 on the flange, 0.12 kg pad); measure your own.
  double mount_z_m = 0.0157;                  ///< sensor origin along the flange's z [m], in [0, 0.3]
  double mount_yaw_deg = 0.0;                 ///< sensor x from the flange's x, about z [deg]
  double tool_mass_kg = 0.12;                 ///< pad and adapter below the sensor [kg], in [0, 10]
  control::Vector3d p_SCm_S{0.0, 0.0, 0.03};  ///< the tool's centre of mass in the sensor frame [m]
};

struct RunFtConfig {
  std::string transport = "rdt";                                           ///< rdt | can
  std::array<RunFtSensorConfig, 2> sensors{};                              ///< [left, right]
  double counts_per_force = 1'000'000.0, counts_per_torque = 1'000'000.0;  ///< rdt scale
  int timeout_ms = 1000;                                                   ///< first sample within this, each sensor
};

struct RunCameraConfig {
  std::string device;       ///< "/dev/videoN" (required)
  std::string calibration;  ///< calibration file (vision/calibration.hpp; required)
  int width = 640, height = 480;
  double fps = 30.0;
};

struct RunSkeletonConfig {
  std::uint16_t port = 50300;    ///< local UDP port the tracker sends to
  std::string bind = "0.0.0.0";  ///< local address
  std::string source;            ///< the tracker's address "host[:port]" (required)
  int stale_ms = 150;            ///< frames older than this are dropped
  int timeout_ms = 500;          ///< no frame for this long: the operator is not tracked
};

struct RunObjectConfig {
  std::string name;  ///< a built-in object (cardboard_box, ...), or
  std::string file;  ///< an object file (then `tags` is required)
  std::string tags;  ///< tag layout file (default: the built-in object's)
};

struct RunRealtimeConfig {
  int priority = 80;        ///< SCHED_FIFO priority of the cycle thread [1, 99]
  int cpu = -1;             ///< CPU to pin the cycle thread to (-1: none)
  bool enforce = true;      ///< refuse to cycle when a step fails
  bool lock_memory = true;  ///< mlockall
  /// Wake-latency budget of the cycle (docs/realtime.md, "The budget"): the p99 [us] and the
  /// max [us] of wake - deadline. `dualarm doctor --config` judges its jitter run by them and
  /// `dualarm run` reports its own wake latency against them at the end (a warning, not a stop).
  double wake_budget_p99_us = 100.0;
  double wake_budget_max_us = 500.0;
};

struct RunLogConfig {
  std::string csv;             ///< telemetry CSV path (empty: no log)
  bool flush_on_fault = true;  ///< flush the log at once on a loop break
};

struct RunConfig {
  std::string path;         ///< the file it came from
  std::string robot_model;  ///< empty: the built-in SDA10
  RunHscConfig hsc{};
  RunFtConfig ft{};
  std::array<RunCameraConfig, 2> cameras{};  ///< [left, right]
  RunSkeletonConfig skeleton{};
  RunObjectConfig object{};
  config::GraspSettings grasp{};  ///< gravity in B and the squeeze-gain rule (`grasp:`)
  /// The squeeze set-point eta_s [N] and the integral force gain K_f [m/(s N)] before the stiffness
  /// cap (`grasp:`): the defaults of every `dualarm sim` mission (20 N, 8e-4).
  double squeeze_setpoint_n = 20.0;
  double squeeze_gain_m_s_n = 8e-4;
  RunRealtimeConfig realtime{};
  RunLogConfig log{};
  control::SupervisorParams supervisor{};
  vision::TeleopParams teleop{};
};

/// @throws config::ConfigLoadError naming `path` and the field (also when unreadable).
[[nodiscard]] RunConfig load_run_config(const std::string& path);
/// As load_run_config, from text; `file_name` names it in errors, `base_dir` resolves paths.
[[nodiscard]] RunConfig parse_run_config(const std::string& text, const std::string& file_name,
                                         const std::string& base_dir = "");

}  // namespace dualarm::firmware

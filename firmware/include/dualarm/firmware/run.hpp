#pragma once
/// @file `dualarm run`: the whole scenario (mission.hpp) against the real cell, every device named
/// by a run configuration (run_config.hpp). docs/run.md describes the start-up sequence, its
/// refusals, the exit codes and the signals.
///
/// Start-up, in order, one line per step on `progress` ("<step>: ok" / "<step>: FAILED: reason"):
/// config -> robot model (and object) -> F/T sensors (streaming, a sample within ft.timeout_ms
/// each) -> cameras (open, one frame within 2 s each) -> skeleton stream (bind; no operator yet is
/// a warning) -> the robot (HSC connect within link_timeout_ms) -> real-time set-up on the cycle
/// thread -> cycle. The first refusal stops start-up; nothing after it is opened. With
/// check_only nothing is commanded: the robot sees keep-alives only, then a STOP.

#include <dualarm/control/camera.hpp>
#include <dualarm/firmware/run_config.hpp>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace dualarm::firmware {

/// Exit codes of `dualarm run` (docs/run.md).
inline constexpr int kRunExitOk = 0;       ///< check passed; or the run ended cleanly (signal, mission exit)
inline constexpr int kRunExitFault = 1;    ///< the run ended in a loop break, a stop or a lost link
inline constexpr int kRunExitRefused = 2;  ///< a device or the real-time set-up refused (or a bad config)

struct RunOptions {
  bool check_only = false;                  ///< --check: start-up checks only, then exit
  bool no_rt_enforce = false;               ///< --no-rt-enforce: real-time failures are warnings
  std::string log_override;                 ///< --log FILE (overrides log.csv)
  std::FILE* progress = stderr;             ///< the start-up lines and the summary (nullptr: silent)
  const std::atomic<bool>* stop = nullptr;  ///< set by the signal handler: stop cleanly
  double camera_timeout_s = 2.0;            ///< first frame of each camera
  double max_time_s = 0.0;                  ///< stop after this long cycling (0: until stopped)
  double linger_s = 0.5;                    ///< keep cycling after the mission finished [s]
  /// Opens camera `arm` (0 left, 1 right). Empty: vision::V4l2Camera (the real cameras). A seam
  /// for tests, which have no /dev/video device; may throw (the step is then FAILED).
  std::function<std::unique_ptr<control::CameraSource>(std::size_t arm, const RunCameraConfig& config,
                                                       const control::CameraIntrinsics& intrinsics)>
      open_camera;
};

struct RunStepReport {
  std::string name;    ///< "ft.left (RDT 192.168.1.10:49152)"
  std::string status;  ///< ok | warning | FAILED
  std::string detail;  ///< the reason (FAILED, warning)
};

struct RunReport {
  int exit_code = kRunExitOk;
  std::vector<RunStepReport> steps;
  std::string refused;  ///< the step that refused (empty: none)
  // The cycle (not with check_only).
  bool cycled = false;
  std::string final_state, cause = "none", reaction = "none";
  std::vector<std::string> transitions;  ///< "t = 1.23 s locate -> approach"
  /// missed_deadlines: skipped deadlines plus late cycles; late_cycles: cycles that finished
  /// after the next deadline (counted in missed_deadlines too).
  std::uint64_t cycles = 0, missed_deadlines = 0, late_cycles = 0, telemetry_written = 0, telemetry_dropped = 0;
  double compute_p50_us = 0.0, compute_p99_us = 0.0, wall_time_s = 0.0;
  /// The cycle's wake latency (wake - deadline) [us] and the configured budget (realtime.wake_budget_*);
  /// within budget: no missed deadline, p99 and max at or below theirs.
  double wake_p50_us = 0.0, wake_p99_us = 0.0, wake_max_us = 0.0, wake_budget_p99_us = 0.0, wake_budget_max_us = 0.0;
  bool wake_within_budget = false;
  std::string stopped_by;                ///< signal | mission | max_time | fault
  std::uint64_t link_stale_periods = 0;  ///< periods without a new robot state (the last one repeated)
  std::uint64_t link_lost_states = 0;    ///< gaps in the robot's state sequence
};

/// Runs start-up (and the cycle unless check_only). Never throws for a device that refuses (that
/// is a FAILED step and kRunExitRefused); throws std::runtime_error on internal errors only.
[[nodiscard]] RunReport run_executive(const RunConfig& config, const RunOptions& options);

[[nodiscard]] std::string run_report_json(const RunReport& r);
[[nodiscard]] std::string run_report_text(const RunReport& r);

}  // namespace dualarm::firmware

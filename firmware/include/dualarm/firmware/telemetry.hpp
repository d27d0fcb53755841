#pragma once
/// @file Telemetry: one fixed-size row per cycle leaves the cycle through a preallocated SPSC ring
/// to a logger thread that writes CSV (readable by pandas and PlotJuggler). A full ring drops the
/// row and counts it; the cycle never waits.

#include <dualarm/control/types.hpp>
#include <dualarm/control/spsc_ring.hpp>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

namespace dualarm::firmware {

/// One cycle, as logged. Plain data (trivially copyable).
struct TelemetryRow {
  std::uint64_t cycle = 0;
  double t_s = 0.0;                                     ///< cycle time on the executive's clock [s]
  std::array<double, control::kNumJoints> q_meas{};     ///< measured joint angles [rad]
  std::array<double, control::kNumJoints> q_cmd{};      ///< commanded joint positions [rad]
  std::array<double, control::kNumJoints> dq{};         ///< increments sent this cycle [rad]
  std::array<double, control::kTaskDim> error{};        ///< [sigma_L, e_pL, sigma_R, e_pR]
  std::array<double, control::kNumArms> pos_err_m{};    ///< |p - p_d| per arm [m]
  std::array<double, control::kNumArms> rot_err_rad{};  ///< rotation angle error per arm [rad]
  double sigma_min = 0.0;                               ///< smallest singular value of J_a
  double damping = 0.0;                                 ///< DLS damping used
  double velocity_scale = 1.0;                          ///< joint-velocity-limit scaling (1 = none)
  std::uint32_t flags = 0;                              ///< CycleFlags bits
  std::uint8_t control_status = 0;                      ///< control::Status
  std::uint8_t link_status = 0;                         ///< control::LinkStatus of the read
  double wake_latency_us = 0.0;                         ///< wake - deadline [us] (0 in lockstep)
  double period_us = 0.0;                               ///< wake - previous wake [us] (nominal in lockstep)
  double compute_us = 0.0;                              ///< cycle compute time [us]; NaN in lockstep
  std::uint32_t missed = 0;                             ///< deadlines missed before this cycle
  // Grasp (zero outside grasp runs).
  std::uint8_t grasp_phase = 0;                ///< GraspPhase
  std::uint32_t grasp_faults = 0;              ///< bit i = control::GraspFault i latched
  std::array<double, 3> F_L_B{};               ///< measured force of the left pad on the object [N]
  std::array<double, 3> F_R_B{};               ///< measured force of the right pad on the object [N]
  std::array<double, 2> squeeze_n{};           ///< f_L, f_R [N]
  std::array<double, 2> squeeze_setpoint_n{};  ///< f_L^d, f_R^d [N]
  double weight_estimate_n = 0.0;              ///< load estimate |F_g| [N]
  std::array<double, 7> X_BO_hat{};            ///< estimated object pose: x y z [m], qw qx qy qz
  std::array<double, 7> X_BO_true{};           ///< true object pose (simulation only)
  // Supervisor (zero outside mission runs).
  std::uint8_t sup_state = 0;        ///< control::MissionState
  std::array<double, 7> X_BO_cmd{};  ///< the object's commanded pose (its target): x y z [m], qw qx qy qz
};

inline constexpr std::size_t kTelemetryCapacity = 8192;  ///< 16 s of rows at 500 Hz
using TelemetryRing = control::SpscRing<TelemetryRow, kTelemetryCapacity>;

/// The CSV header line (no newline) matching write_csv_row().
std::string csv_header();
/// Writes one row (with newline). Doubles are written with 17 significant digits (round-trip exact).
void write_csv_row(std::FILE* out, const TelemetryRow& row);

/// Drains a TelemetryRing on its own (normal-priority) thread into a CSV file.
/// Start-up and shutdown may allocate and throw; the cycle only touches the ring.
class TelemetryLogger {
 public:
  /// Opens `path` for writing (throws std::runtime_error naming the file on failure).
  TelemetryLogger(TelemetryRing& ring, const std::string& path);
  ~TelemetryLogger();
  TelemetryLogger(const TelemetryLogger&) = delete;
  TelemetryLogger& operator=(const TelemetryLogger&) = delete;

  /// Drains what is left, flushes and closes the file, joins the thread. Idempotent.
  void stop();
  /// Asks the logger to flush to disk soon (e.g. on a fault). Real-time safe (an atomic store).
  void request_flush() noexcept { flush_requested_.store(true, std::memory_order_release); }
  std::uint64_t rows_written() const noexcept { return rows_written_.load(std::memory_order_acquire); }

 private:
  void run();
  TelemetryRing& ring_;
  std::string path_;
  std::FILE* file_ = nullptr;
  std::atomic<bool> stop_{false};
  std::atomic<bool> flush_requested_{false};
  std::atomic<std::uint64_t> rows_written_{0};
  std::thread thread_;
};

}  // namespace dualarm::firmware

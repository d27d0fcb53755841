#pragma once
/// @file The ATI F/T CAN driver: one NETCANOEM sensor (ati_can.hpp) on a CanBus (can_bus.hpp),
/// behind the per-sensor FtSensorPort seam (ft_port.hpp).
///
/// Start-up (start(): may block up to the configured timeouts, throws): drain stale frames, then
/// read serial number (0x5), firmware version (0xF), counts per unit (0x7) and the six matrix rows
/// (0x2 → 0x2/0x3/0x4), each with `startup_retries` tries of `startup_timeout`; validate the
/// calibration (finite, counts > 0, M well conditioned). The error names the request that went
/// unanswered, the sensor base and the bus.
///
/// The cycle (read(), once per cycle, real-time safe):
///   1. drain at most `max_frames_per_cycle` received frames: SG answers go to AtiCanAssembler;
///      error frames are counted (bus-off latches `bus_off()` until a CAN_ERR_RESTARTED error frame
///      or the next complete sample); anything else of this sensor is counted as malformed;
///   2. polls still unanswered after the drain are counted lost (the answer to a poll is due
///      within one cycle: one poll, 305 bit-times, is 1.22 ms at 250 kbit/s);
///   3. the newest complete sample becomes the measurement:
///        [F; T] = M · (sg − bias_gauges) ./ [CPF ×3, CPT ×3],  wrench_S = [T; F]  [N m; N],
///      t_ns = receive time of its second frame (CLOCK_MONOTONIC), sequence = the port's own count
///      of delivered samples (NETCANOEM has no sequence number), saturated if a gauge is at
///      +32767 or −32768. A sample whose status word has bit 15 (any error) set is not delivered
///      (counted in status_errors; latest_status() shows it): the manual says not to use its data;
///   4. send the next SG read request (so one poll per cycle).
/// Stale rule: no delivered sample for `stale_cycles` consecutive cycles → kLost (each such cycle
/// counted in stale_cycles) until a sample arrives again.
/// Return: kError if the bus failed this cycle (a failed system call) or bus-off is latched;
/// else kOk with a new sample; else kLost when stale; else kNoData.

#include <dualarm/drivers/ati_can.hpp>
#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/ft_port.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

namespace dualarm::drivers {

struct AtiCanPortOptions {
  std::uint8_t base = kAtiCanDefaultBase;          ///< NETCANOEM base id, 0..0x7F
  std::uint32_t stale_cycles = 5;                  ///< cycles without a sample before kLost, >= 1
  std::uint32_t max_frames_per_cycle = 32;         ///< frames drained per read(), >= 2
  std::chrono::milliseconds startup_timeout{100};  ///< per start-up request try, > 0
  std::uint32_t startup_retries = 3;               ///< tries per start-up request, >= 1
  double max_condition_number = 1e6;               ///< largest accepted cond(M), > 1
};

/// Identity read at start-up.
struct AtiCanIdentity {
  std::array<char, 8> serial{};  ///< ASCII as sent (not terminated if 8 characters)
  AtiFirmwareVersion firmware;
  /// The serial as a string (up to the first NUL). Not real-time safe.
  [[nodiscard]] std::string serial_string() const;
};

/// CAN-specific counters, beside FtPortCounters.
struct AtiCanPortCounters {
  std::uint64_t polls_sent = 0;           ///< SG read requests sent
  std::uint64_t answered = 0;             ///< polls answered within their cycle (answered + lost =
                                          ///< polls sent, up to the poll still outstanding)
  std::uint64_t poll_send_failed = 0;     ///< polls not sent (queue full or error)
  std::uint64_t error_frames = 0;         ///< error frames seen by this port
  std::uint64_t bus_off_events = 0;       ///< of them, bus-off
  std::uint64_t controller_warnings = 0;  ///< of them, warning or error-passive
  std::uint64_t status_errors = 0;        ///< complete samples with status bit 15, not delivered
  std::uint64_t incomplete = 0;           ///< first halves replaced before their second half came
  std::uint64_t unsolicited = 0;          ///< complete samples with no poll outstanding (late answers)
  std::uint64_t superseded = 0;           ///< complete samples replaced by a newer one in the same cycle
  std::uint64_t saturated_samples = 0;    ///< delivered samples with a saturated gauge
};

class AtiCanFtPort final : public FtSensorPort {
 public:
  /// Keeps a reference to `bus` (which must outlive the port). Does not touch the bus.
  /// @throws std::invalid_argument naming the option when an option is out of range.
  AtiCanFtPort(CanBus& bus, const AtiCanPortOptions& options);

  /// The start-up sequence of the file comment. Blocking, start-up only.
  /// @throws std::runtime_error naming what was not answered, or what is wrong with the
  /// calibration; on the sensor base and the bus.
  void start();
  [[nodiscard]] bool started() const noexcept { return started_; }

  /// One cycle (file comment). Before start(): kError, nothing sent.
  /// @note Real-time safe: no allocation, no locks, no throw; at most max_frames_per_cycle
  /// non-blocking receives and one non-blocking send.
  [[nodiscard]] control::LinkStatus read(control::FtMeasurement& out) noexcept override;
  [[nodiscard]] const FtPortCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] const AtiCanPortCounters& can_counters() const noexcept { return can_counters_; }

  /// Host-side bias: the next `n_samples` complete samples (every one drained, delivered or not
  /// delivered to the caller, excluding status errors) are averaged into bias_gauges(); delivery
  /// goes on meanwhile with the old bias. n_samples = 0 cancels a pending request.
  /// @note Real-time safe.
  void request_bias(std::uint32_t n_samples) noexcept;
  [[nodiscard]] bool bias_pending() const noexcept { return bias_remaining_ > 0; }
  /// Sets the gauge bias directly [gauge counts], gauge order sg0..sg5. @note Real-time safe.
  void set_bias_gauges(const std::array<double, 6>& bias) noexcept { bias_gauges_ = bias; }
  [[nodiscard]] const std::array<double, 6>& bias_gauges() const noexcept { return bias_gauges_; }

  /// Status bits of the newest complete sample (delivered or not).
  [[nodiscard]] const AtiCanStatusBits& latest_status() const noexcept { return latest_status_; }
  /// The newest complete sample, raw gauges in order sg0..sg5.
  [[nodiscard]] const AtiCanSample& latest_sample() const noexcept { return assembler_.sample(); }
  /// True from a bus-off error frame until CAN_ERR_RESTARTED or the next complete sample.
  [[nodiscard]] bool bus_off() const noexcept { return bus_off_; }
  /// The last error frame seen.
  [[nodiscard]] const CanErrorInfo& last_error() const noexcept { return last_error_; }

  [[nodiscard]] const AtiCanCalibration& calibration() const noexcept { return calibration_; }
  [[nodiscard]] const AtiCanIdentity& identity() const noexcept { return identity_; }
  [[nodiscard]] const AtiCanPortOptions& options() const noexcept { return options_; }

 private:
  // Start-up helpers (may throw).
  void startup_drain();
  CanFrame startup_query(const CanFrame& request, AtiCanOpcode answer, const std::string& what);
  void startup_matrix_row(std::uint8_t row, AtiCanCalibrationReader& reader);
  void note_startup_error_frame(const CanRxFrame& rx, const std::string& what);
  [[noreturn]] void startup_fail(const std::string& what) const;

  void on_complete_sample(std::int64_t t_ns) noexcept;

  CanBus& bus_;
  AtiCanPortOptions options_;
  AtiCanAssembler assembler_;
  AtiCanCalibration calibration_;
  AtiCanIdentity identity_;
  CanFrame poll_;
  bool started_ = false;

  std::array<double, 6> bias_gauges_{};
  std::array<double, 6> bias_sum_{};
  std::uint32_t bias_remaining_ = 0;
  std::uint32_t bias_n_ = 0;

  // Newest complete, deliverable sample of this cycle.
  bool have_new_ = false;
  AtiCanSample new_sample_;
  std::int64_t new_t_ns_ = 0;

  std::uint32_t outstanding_polls_ = 0;
  std::uint32_t cycles_since_sample_ = 0;
  std::uint32_t sequence_ = 0;
  bool bus_off_ = false;
  AtiCanStatusBits latest_status_;
  CanErrorInfo last_error_;
  FtPortCounters counters_;
  AtiCanPortCounters can_counters_;
};

}  // namespace dualarm::drivers

#pragma once
/// @file The controller's end of the HSC-over-UDP link (docs/protocols.md, "HSC link"): a
/// control::RobotLink that sends one command per cycle and takes the newest valid robot state.
///
/// Every datagram is checked in this order, and each failure is counted and the datagram dropped:
/// source (only the configured robot address and port), size, header, checksum and values
/// (decode_state), then the robot sequence (HscSequenceTracker: duplicates and old packets ignored,
/// a jump beyond max_jump drops the session, loss_cycles cycles without a state declare loss).
/// Nothing is ever sent that is not finite: write() refuses NaN/Inf and sends nothing.

#include <dualarm/control/robot_link.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/udp.hpp>

#include <array>
#include <cstdint>

namespace dualarm::drivers {

struct HscLinkConfig {
  UdpEndpoint local{0x7F000001U, 0};  ///< where the controller binds (port 0: ephemeral)
  UdpEndpoint robot{0x7F000001U, 0};  ///< the robot-side bridge; the only accepted source
  HscSessionConfig session{};
  int max_datagrams_per_cycle = 64;  ///< bound on the work of one read() (the rest waits a cycle)
};

/// Counters, monotonic since construction.
struct HscLinkCounters {
  std::uint64_t datagrams = 0;              ///< everything received
  std::uint64_t accepted = 0;               ///< states used
  std::uint64_t foreign = 0;                ///< from a source other than the robot: dropped
  std::uint64_t malformed = 0;              ///< failed decode (sum of by_code): dropped
  std::array<std::uint64_t, 10> by_code{};  ///< malformed, per HscStatus value
  std::uint64_t duplicates = 0;             ///< same robot sequence again: dropped
  std::uint64_t old = 0;                    ///< behind the newest (reordered, late): dropped
  std::uint64_t lost = 0;                   ///< gaps in the robot sequence
  std::uint64_t missed_cycles = 0;          ///< cycles without a fresh state
  std::uint64_t sent = 0;                   ///< commands sent
  std::uint64_t send_errors = 0;            ///< sendto failures (would-block included)
  std::uint64_t rejected = 0;               ///< write() calls refused (non-finite increments): nothing sent
  std::uint64_t receive_errors = 0;
  std::int64_t max_send_gap_ns = 0;   ///< longest time between two commands sent (cycle stalls)
  std::int64_t max_state_gap_ns = 0;  ///< longest time between two states accepted (link stalls)
};

/// Round-trip statistics from echoed sequences [us].
struct HscRoundTrip {
  std::uint64_t count = 0;
  double last_us = 0.0, min_us = 0.0, max_us = 0.0, sum_us = 0.0;
  [[nodiscard]] double mean_us() const noexcept { return count == 0 ? 0.0 : sum_us / static_cast<double>(count); }
};

class HscRobotLink final : public control::RobotLink {
 public:
  /// Binds the local socket. @throws std::system_error. Start-up only.
  explicit HscRobotLink(const HscLinkConfig& config);

  /// Start-up: sends SESSION_START keep-alives every 2 ms until the first valid state arrives from
  /// the robot. Blocking. @throws std::runtime_error naming the robot endpoint after `timeout_s`.
  void connect(double timeout_s);

  /// Newest valid state received since the last call. kOk: `out` holds it (t_ns = receive time on
  /// CLOCK_MONOTONIC); kNoData: nothing new; kLost: loss declared or the session dropped (latched),
  /// or the robot reports COMMAND_TIMEOUT (its watchdog dropped the session; `out` is still filled);
  /// kError: the robot reports an alarm or an emergency stop (`out` is still filled), or a socket
  /// error. @note Real-time safe: bounded non-blocking receives, no allocation, no throw.
  [[nodiscard]] control::LinkStatus read(control::JointMeasurement& out) noexcept override;

  /// Sends the increments as a MOTION command. kRejected (nothing sent) if any is not finite.
  /// @note Real-time safe: one non-blocking send, no allocation, no throw.
  [[nodiscard]] control::LinkStatus write(const control::Vector15d& dq_rad) noexcept override;

  /// A keep-alive (flags 0, zero increments): the robot applies nothing. For probes and start-up.
  [[nodiscard]] control::LinkStatus send_keepalive(bool session_start = false) noexcept;
  /// A STOP command (zero increments).
  [[nodiscard]] control::LinkStatus send_stop() noexcept;

  [[nodiscard]] const HscState& last_state() const noexcept { return state_; }
  [[nodiscard]] bool have_state() const noexcept { return have_state_; }
  [[nodiscard]] HscLinkState link_state() const noexcept { return tracker_.state(); }
  [[nodiscard]] const HscLinkCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const HscRoundTrip& round_trip() const noexcept { return rtt_; }
  [[nodiscard]] const UdpEndpoint& local() const noexcept { return socket_.local(); }
  [[nodiscard]] const HscLinkConfig& config() const noexcept { return config_; }

 private:
  control::LinkStatus send(std::uint32_t flags, const control::Vector15d& dq) noexcept;
  HscLinkConfig config_;
  UdpSocket socket_;
  HscSequenceTracker tracker_;
  HscLinkCounters counters_{};
  HscRoundTrip rtt_{};
  HscState state_{};
  std::int64_t state_t_ns_ = 0;
  std::int64_t last_send_ns_ = 0;
  bool have_state_ = false;
  bool fresh_ = false;  // a state from connect() not yet returned by read()
  std::uint32_t sequence_ = 0;
  static constexpr std::size_t kRttSlots = 128;
  std::array<std::uint32_t, kRttSlots> sent_sequence_{};
  std::array<std::int64_t, kRttSlots> sent_t_ns_{};
  std::array<std::uint8_t, kHscMaxPacketSize + 16> rx_{};
  std::array<std::uint8_t, kHscCommandSize> tx_{};
};

}  // namespace dualarm::drivers

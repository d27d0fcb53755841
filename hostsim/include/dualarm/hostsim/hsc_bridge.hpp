#pragma once
/// @file The robot side of the HSC link, simulated: what a bridge on the Motoman controller must do
/// (docs/protocols.md, "What the bridge must implement"), in front of any control::RobotLink plant
/// (SimulatedRobot, GraspWorld). One tick() is one robot period: take the received commands, apply
/// one period's increments to the plant, answer with the state.
///
/// Rules: a command is taken only from the session's controller (the sender of the accepted
/// SESSION_START; or a configured address); a SESSION_START restarts the session; sequences follow
/// HscSequenceTracker (duplicates and old ones ignored, a jump drops the session until the next
/// SESSION_START); MOTION increments queue in a FIFO of `fifo_depth` and one is applied per tick
/// (none: nothing applied); keep-alives only refresh the watchdog; loss_cycles ticks without a
/// command set COMMAND_TIMEOUT, clear the FIFO and hold until a new session; STOP holds.

#include <dualarm/control/robot_link.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/hostsim/wire_faults.hpp>

#include <array>
#include <cstdint>
#include <optional>

namespace dualarm::hostsim {

struct HscBridgeConfig {
  drivers::UdpEndpoint local{0x7F000001U, 0};      ///< where the bridge listens (0: ephemeral)
  std::optional<drivers::UdpEndpoint> controller;  ///< accept only this source (default: the session's)
  drivers::HscSessionConfig session{};
  int fifo_depth = 4;      ///< queued increments (absorbs clock jitter)
  std::uint64_t seed = 1;  ///< for the wire-fault pipes
};

struct HscBridgeCounters {
  std::uint64_t datagrams = 0, accepted = 0, foreign = 0, malformed = 0, duplicates = 0, old = 0, jumps = 0,
                sessions = 0, keepalives = 0, motions = 0, applied = 0, underruns = 0, overflows = 0, timeouts = 0,
                states_sent = 0;
};

class HscBridge {
 public:
  /// Binds the socket. @throws std::system_error. The plant must outlive the bridge.
  HscBridge(control::RobotLink& plant, const HscBridgeConfig& config);

  /// One robot period. @note Allocation-free; runs on the simulator's thread.
  void tick() noexcept;

  [[nodiscard]] const drivers::UdpEndpoint& endpoint() const noexcept { return socket_.local(); }
  [[nodiscard]] const HscBridgeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint32_t status() const noexcept { return status_; }
  /// Faults on the states the bridge sends, and on the commands it receives.
  WirePipe& outbound() noexcept { return out_pipe_; }
  WirePipe& inbound() noexcept { return in_pipe_; }
  /// Sets the status word's alarm / e-stop bits (fault injection).
  void set_alarm(std::uint32_t alarm_code, bool estop) noexcept {
    alarm_code_ = alarm_code;
    estop_ = estop;
  }
  [[nodiscard]] std::uint64_t ticks() const noexcept { return tick_; }
  /// Blocks until a datagram is readable or `timeout_ms` passes (tests and tools only).
  [[nodiscard]] bool wait_readable(int timeout_ms) noexcept { return socket_.wait_readable(timeout_ms); }

 private:
  void on_command(const drivers::HscCommand& cmd, const drivers::UdpEndpoint& from) noexcept;
  control::RobotLink& plant_;
  HscBridgeConfig config_;
  drivers::UdpSocket socket_;
  drivers::UdpSocket spoof_socket_;
  drivers::HscSequenceTracker tracker_;
  WirePipe out_pipe_;
  WirePipe in_pipe_;
  HscBridgeCounters counters_{};
  std::optional<drivers::UdpEndpoint> peer_;
  std::array<control::Vector15d, 16> fifo_{};
  int fifo_head_ = 0, fifo_size_ = 0;
  bool hold_ = false, timed_out_ = false, estop_ = false;
  std::uint32_t alarm_code_ = 0;
  std::uint32_t status_ = 0;
  std::uint32_t robot_sequence_ = 0;
  std::uint64_t tick_ = 0;
  control::JointMeasurement meas_{};
  std::array<std::uint8_t, 512> rx_{};
  std::array<std::uint8_t, drivers::kHscStateSize> tx_{};
};

}  // namespace dualarm::hostsim

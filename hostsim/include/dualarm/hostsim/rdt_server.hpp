#pragma once
/// @file A simulated ATI Net F/T sensor serving RDT over UDP (docs/protocols.md, "ATI RDT"): it
/// answers start (0x0002), stop (0x0000) and software-bias (0x0042) requests and, while streaming,
/// sends one 36-byte record per tick to the address and port the start request came from.

#include <dualarm/control/ft_source.hpp>
#include <dualarm/drivers/ati_rdt.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/hostsim/wire_faults.hpp>

#include <array>
#include <cstdint>
#include <optional>

namespace dualarm::hostsim {

struct RdtServerConfig {
  drivers::UdpEndpoint local{0x7F000001U, 0};  ///< where the sensor listens (0: ephemeral)
  drivers::RdtScale scale{};
  int records_per_tick = 1;  ///< 1 at a 2 ms tick = 500 Hz
  std::uint64_t seed = 7;
};

struct RdtServerCounters {
  std::uint64_t requests = 0, bad_requests = 0, starts = 0, stops = 0, biases = 0, records_sent = 0;
};

class RdtServer {
 public:
  /// Binds the socket. @throws std::system_error.
  explicit RdtServer(const RdtServerConfig& config);

  /// One tick: handles requests, then (streaming) sends `records_per_tick` records of `m` (its
  /// wrench in control's [torque; force] order, minus the software bias). `m` nullptr: the sensor
  /// has no new sample this tick (it froze), so nothing is sent. @note Allocation-free.
  void tick(const control::FtMeasurement* m) noexcept;
  void tick(const control::FtMeasurement& m) noexcept { tick(&m); }

  [[nodiscard]] const drivers::UdpEndpoint& endpoint() const noexcept { return socket_.local(); }
  [[nodiscard]] bool streaming() const noexcept { return client_.has_value(); }
  [[nodiscard]] const RdtServerCounters& counters() const noexcept { return counters_; }
  WirePipe& outbound() noexcept { return pipe_; }
  /// Blocks until a request is readable or `timeout_ms` passes (tests and tools only).
  [[nodiscard]] bool wait_readable(int timeout_ms) noexcept { return socket_.wait_readable(timeout_ms); }
  /// Status word bits to set in every record (fault injection, e.g. bit 31 error).
  void set_status_bits(std::uint32_t bits) noexcept { status_bits_ = bits; }

 private:
  RdtServerConfig config_;
  drivers::UdpSocket socket_;
  drivers::UdpSocket spoof_socket_;
  WirePipe pipe_;
  RdtServerCounters counters_{};
  std::optional<drivers::UdpEndpoint> client_;
  std::uint32_t remaining_ = 0;  // 0 = infinite
  bool bias_pending_ = false;
  control::Vector6d bias_ = control::Vector6d::Zero();
  std::uint32_t rdt_sequence_ = 0, ft_sequence_ = 0, status_bits_ = 0;
  std::uint64_t tick_ = 0;
  std::array<std::uint8_t, 64> rx_{};
  std::array<std::uint8_t, drivers::kRdtRecordSize> tx_{};
};

}  // namespace dualarm::hostsim

#pragma once
/// @file One ATI Net F/T (or Axia80-Ethernet) sensor over RDT/UDP as an FtSensorPort
/// (docs/protocols.md, "ATI RDT"). The sensor streams 36-byte records to the address and port the
/// start request came from; this port binds a local socket, sends the request at start-up, and
/// each cycle drains every record, keeping the newest valid one.
///
/// Per datagram, in order (each failure counted, the datagram dropped): source (only the sensor's
/// address and port), size (36 bytes), then the RDT sequence (RdtSequenceTracker: late and
/// duplicate records dropped, gaps counted as lost, a large step is a stream restart). RDT has no
/// checksum of its own: on a real network the UDP checksum drops corrupted datagrams in the kernel.

#include <dualarm/drivers/ati_rdt.hpp>
#include <dualarm/drivers/ft_port.hpp>
#include <dualarm/drivers/udp.hpp>

#include <array>
#include <cstdint>

namespace dualarm::drivers {

struct RdtPortConfig {
  UdpEndpoint local{0x7F000001U, 0};          ///< where this host binds (port 0: ephemeral)
  UdpEndpoint sensor{0x7F000001U, kRdtPort};  ///< the sensor; the only accepted source
  RdtScale scale{};
  RdtTrackerConfig tracker{};
  int max_datagrams_per_cycle = 64;  ///< bound on one read() (a 7 kHz stream gives 14 per cycle)
};

class RdtFtPort final : public FtSensorPort {
 public:
  /// Binds the local socket. @throws std::system_error. Start-up only.
  explicit RdtFtPort(const RdtPortConfig& config);
  /// Sends "stop streaming" (best effort).
  ~RdtFtPort() override;
  RdtFtPort(const RdtFtPort&) = delete;
  RdtFtPort& operator=(const RdtFtPort&) = delete;

  /// Start-up: optionally sets the sensor's software bias (0x0042), then starts real-time
  /// streaming (0x0002, `sample_count` 0 = until stopped) and waits for the first valid record,
  /// repeating the request every 100 ms. Blocking.
  /// @throws std::runtime_error naming the sensor after `timeout_s`.
  void start(double timeout_s, bool bias = false, std::uint32_t sample_count = 0);
  /// Sends "stop streaming". @note Real-time safe (one non-blocking send).
  [[nodiscard]] bool stop() noexcept;
  /// Sends the software-bias command (the sensor zeroes its output at the current load).
  /// @note Real-time safe (one non-blocking send).
  [[nodiscard]] bool bias() noexcept;

  /// See FtSensorPort::read(). t_ns = receive time (CLOCK_MONOTONIC); sequence = rdt_sequence.
  /// kError also when the sensor's status word reports an error (bit 31; `out` is still filled).
  /// @note Real-time safe: bounded non-blocking receives, no allocation, no throw.
  [[nodiscard]] control::LinkStatus read(control::FtMeasurement& out) noexcept override;
  [[nodiscard]] const FtPortCounters& counters() const noexcept override { return counters_; }

  [[nodiscard]] const RdtRecord& last_record() const noexcept { return record_; }
  [[nodiscard]] const RdtSequenceTracker& tracker() const noexcept { return tracker_; }
  [[nodiscard]] const UdpEndpoint& local() const noexcept { return socket_.local(); }
  [[nodiscard]] const RdtPortConfig& config() const noexcept { return config_; }

 private:
  bool send_request(RdtCommand command, std::uint32_t sample_count) noexcept;
  RdtPortConfig config_;
  UdpSocket socket_;
  RdtSequenceTracker tracker_;
  FtPortCounters counters_{};
  RdtRecord record_{};
  control::FtMeasurement meas_{};
  bool fresh_ = false;  // a record from start() not yet returned
  std::array<std::uint8_t, 64> rx_{};
};

}  // namespace dualarm::drivers

#pragma once
/// @file One wrist F/T sensor as a driver sees it, and the pair of them as the cycle sees it
/// (control::FtSource). The RDT (UDP) and CAN drivers each implement FtSensorPort for one sensor;
/// DualFtSource puts a left and a right port behind the FtSource seam, so the two wrists may use
/// different transports.

#include <dualarm/control/ft_source.hpp>

#include <array>
#include <cstdint>

namespace dualarm::drivers {

/// Counters every F/T port keeps (monotonic since construction).
struct FtPortCounters {
  std::uint64_t received = 0;          ///< valid samples used
  std::uint64_t malformed = 0;         ///< datagrams/frames that failed to decode (dropped)
  std::uint64_t foreign = 0;           ///< packets from an unexpected source (dropped)
  std::uint64_t lost = 0;              ///< samples missing by sequence
  std::uint64_t out_of_order = 0;      ///< late or duplicate samples (dropped)
  std::uint64_t restarts = 0;          ///< stream restarts seen
  std::uint64_t stale_cycles = 0;      ///< cycles in which the stream was stale
  std::uint64_t transport_errors = 0;  ///< failed socket calls other than "would block"
};

/// One sensor. read() is called once per control cycle: it drains whatever arrived, does what the
/// protocol needs each cycle (e.g. send the CAN poll request), and returns the newest sample.
class FtSensorPort {
 public:
  virtual ~FtSensorPort() = default;
  /// kOk with a new sample in `out`; kNoData if none arrived this cycle (`out` untouched); kLost
  /// while the stream is stale (no sample for the configured number of cycles); kError on a
  /// transport failure. @note Real-time safe: no allocation, no locks, no throw, bounded time.
  [[nodiscard]] virtual control::LinkStatus read(control::FtMeasurement& out) noexcept = 0;
  [[nodiscard]] virtual const FtPortCounters& counters() const noexcept = 0;
};

/// A left and a right FtSensorPort behind control::FtSource. Does not own the ports.
class DualFtSource final : public control::FtSource {
 public:
  DualFtSource(FtSensorPort& left, FtSensorPort& right) noexcept : ports_{&left, &right} {}
  [[nodiscard]] control::LinkStatus read(control::Arm arm, control::FtMeasurement& out) noexcept override {
    return ports_[static_cast<std::size_t>(control::arm_index(arm))]->read(out);
  }
  [[nodiscard]] FtSensorPort& port(control::Arm arm) noexcept {
    return *ports_[static_cast<std::size_t>(control::arm_index(arm))];
  }

 private:
  std::array<FtSensorPort*, control::kNumArms> ports_;
};

}  // namespace dualarm::drivers

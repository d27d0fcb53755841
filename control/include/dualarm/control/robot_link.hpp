#pragma once
/// @file The robot-link seam: what the executive sees of the robot. The HSC driver (drivers/) and
/// the simulated robot (hostsim/) both implement it, so the executive cannot tell them apart.
/// An abstract port, not I/O: control/ defines it, others implement it.

#include <dualarm/control/types.hpp>

#include <cstdint>

namespace dualarm::control {

/// Result of a link call on the cycle. Never thrown; always returned.
enum class LinkStatus : std::uint8_t {
  kOk = 0,    ///< fresh data read, or the command accepted
  kNoData,    ///< nothing new this cycle (the last measurement is still in `out`)
  kLost,      ///< the link declared loss (too many missed cycles); the executive must stop
  kRejected,  ///< the command was refused (e.g. non-finite values); nothing was sent
  kError,     ///< a transport error
};

constexpr const char* to_string(LinkStatus s) noexcept {
  switch (s) {
    case LinkStatus::kOk: return "ok";
    case LinkStatus::kNoData: return "no_data";
    case LinkStatus::kLost: return "lost";
    case LinkStatus::kRejected: return "rejected";
    case LinkStatus::kError: return "error";
  }
  return "unknown";
}

/// One measurement of the robot's joint angles.
struct JointMeasurement {
  Vector15d q_rad = Vector15d::Zero();  ///< measured joint angles [rad], order of types.hpp
  std::int64_t t_ns = 0;                ///< time of the measurement on the link's clock [ns]
  std::uint32_t sequence = 0;           ///< robot-side sequence number
};

/// The robot as the 500 Hz cycle sees it: read the latest joint angles, write one period's joint
/// increments. One write() is one HSC period (2 ms): the robot adds the increments to its
/// commanded joint positions and its own trajectory generator executes them (with >100 ms delay).
class RobotLink {
 public:
  virtual ~RobotLink() = default;

  /// Latest measured joint angles into `out`. Non-blocking.
  /// @note Real-time safe: no allocation, no locks, no throw, bounded time.
  [[nodiscard]] virtual LinkStatus read(JointMeasurement& out) noexcept = 0;

  /// Sends the joint increments for the next period [rad]. Non-blocking. @pre all finite.
  /// @note Real-time safe: no allocation, no locks, no throw, bounded time.
  [[nodiscard]] virtual LinkStatus write(const Vector15d& dq_rad) noexcept = 0;
};

}  // namespace dualarm::control

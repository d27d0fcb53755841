#pragma once
/// @file Streams a SimulatedOperator's frames as skeleton datagrams (docs/skeleton-stream.md) to a
/// UDP endpoint, each when it becomes available, in a chosen joint set (the canonical frame is
/// encoded with the inverse layout mapping, so a driver's mapping is exercised end to end).
/// Caller-driven: poll(now_ns) from any loop (a simulator thread, a test), never blocking.

#include <dualarm/drivers/skeleton_protocol.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>

#include <array>
#include <cstdint>

namespace dualarm::hostsim {

struct SkeletonServerConfig {
  drivers::UdpEndpoint local{0x7F000001U, 0};  ///< the sender's socket (0: ephemeral)
  drivers::UdpEndpoint destination{0x7F000001U, 0};
  drivers::SkeletonJointSet joint_set = drivers::SkeletonJointSet::kCanonical;
  /// Added to capture/send times on the wire: simulates a sender clock that differs from the
  /// simulation clock [ns].
  std::int64_t sender_clock_offset_ns = 0;
  int max_frames_per_poll = 8;  ///< bound on one poll(); later frames wait for the next poll
};

class SkeletonStreamServer {
 public:
  /// Binds. The operator must outlive the server; its t0 is on the clock poll() is given.
  /// @throws std::system_error, std::invalid_argument. Start-up only.
  SkeletonStreamServer(const SimulatedOperator& op, const SkeletonServerConfig& config);

  /// Sends every not-yet-sent delivered frame with capture + latency <= now_ns (at most
  /// max_frames_per_poll; when more are due the older ones are skipped, as a tracker sends no
  /// backlog), send_ns = now_ns (+ offset). @return datagrams sent.
  /// @note Real-time safe: no allocation, no locks, no throw.
  int poll(std::int64_t now_ns) noexcept;

  [[nodiscard]] const drivers::UdpEndpoint& local() const noexcept { return socket_.local(); }
  [[nodiscard]] std::uint64_t sent() const noexcept { return sent_; }
  [[nodiscard]] std::uint64_t send_errors() const noexcept { return send_errors_; }
  /// Frames not sent because poll() fell more than max_frames_per_poll frames behind.
  [[nodiscard]] std::uint64_t skipped() const noexcept { return skipped_; }
  /// The next frame index to be sent.
  [[nodiscard]] std::uint32_t next_frame() const noexcept { return next_; }
  /// True when every frame of the script has been handled (frames past the end keep coming).
  [[nodiscard]] bool script_done() const noexcept { return next_ >= op_.num_frames(); }

 private:
  const SimulatedOperator& op_;
  SkeletonServerConfig config_;
  drivers::UdpSocket socket_;
  std::uint32_t next_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t send_errors_ = 0;
  std::uint64_t skipped_ = 0;
  std::array<std::uint8_t, drivers::kSkeletonMaxDatagramSize> tx_{};
};

}  // namespace dualarm::hostsim

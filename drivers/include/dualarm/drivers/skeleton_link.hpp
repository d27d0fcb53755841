#pragma once
/// @file The operator's body tracker over UDP (docs/skeleton-stream.md) as a control::SkeletonSource.
/// A tracker bridge streams one datagram per frame (skeleton_protocol.hpp) to a local port; each
/// read() drains the pending datagrams (at most max_datagrams_per_read), keeps the newest valid
/// one and maps it onto the canonical joint set (skeleton_layouts.hpp).
///
/// Per datagram, in order (each rejection counted, the datagram dropped): source (the configured
/// address, and port unless it is 0: else `foreign`), decode (`malformed[code]`), clock sample
/// (every decoded datagram feeds the offset estimate), body (`body_switch`: a body_id other than
/// the followed one; the first body is followed until the stream is lost, then the next body
/// seen is followed), sequence (`out_of_order`: not newer than the last accepted one, on the
/// uint32 circle), age (`stale`: older than max_age_ns).
///
/// Clock: capture_ns and send_ns are on the sender's clock. The offset sender -> local is the
/// lower envelope of (t_receive_local - send_ns) over the last offset_window decoded datagrams
/// (as NTP's minimum-delay filter: the smallest sample has the least queueing delay). It is the
/// true offset plus the minimum one-way delay, so the frame age
///   age = t_receive_local - (capture_ns + offset)
/// is the sender's capture -> send latency plus the delay above the minimum. On loopback with a
/// shared clock the offset is ~0. SkeletonFrame::t_capture_ns = capture_ns + offset.

#include <dualarm/control/skeleton.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>
#include <dualarm/drivers/udp.hpp>

#include <array>
#include <cstdint>

namespace dualarm::drivers {

inline constexpr std::uint16_t kSkeletonDefaultPort = 50300;
inline constexpr int kSkeletonMaxOffsetWindow = 256;

struct SkeletonLinkConfig {
  UdpEndpoint local{0x7F000001U, kSkeletonDefaultPort};  ///< where this host binds (0: ephemeral)
  UdpEndpoint source{0x7F000001U, 0};                    ///< the only accepted sender: address, and port unless 0
  std::int64_t timeout_ns = 500'000'000;                 ///< no accepted frame for this long -> kLost
  std::int64_t max_age_ns = 150'000'000;                 ///< older frames are dropped as stale
  int max_datagrams_per_read = 16;                       ///< bound on one read() (a 30 Hz tracker gives 1)
  int offset_window = 64;                                ///< datagrams in the clock-offset window (~2 s at 30 Hz)
  int rcvbuf_bytes = 0;                                  ///< SO_RCVBUF (0: the system's default)
};

/// What the link did with the datagrams it saw. Monotonic counts since construction.
struct SkeletonLinkCounters {
  std::uint64_t received = 0;                                 ///< datagrams read from the socket (any source)
  std::uint64_t accepted = 0;                                 ///< valid, in order, fresh, from the followed body
  std::uint64_t foreign = 0;                                  ///< from another address / port
  std::uint64_t truncated = 0;                                ///< larger than kSkeletonMaxDatagramSize
  std::uint64_t transport_errors = 0;                         ///< socket errors
  std::array<std::uint64_t, kNumSkeletonStatus> malformed{};  ///< per decode code (kOk unused)
  std::uint64_t malformed_total = 0;                          ///< sum of malformed[]
  std::uint64_t non_finite = 0;                               ///< = malformed[kNonFinite]: NaN / Inf values
  std::uint64_t stale = 0;                                    ///< age > max_age_ns
  std::uint64_t out_of_order = 0;                             ///< sequence not newer than the last accepted one
  std::uint64_t body_switch = 0;                              ///< a body other than the followed one (dropped)
  std::uint64_t superseded = 0;                               ///< valid but replaced by a newer one in the same read()
  std::uint64_t lost_events = 0;                              ///< transitions into kLost
};

class UdpSkeletonSource final : public control::SkeletonSource {
 public:
  /// Binds the socket. @throws std::system_error (endpoint in the message), std::invalid_argument
  /// for a bad config (non-positive timeout / age / bounds). Start-up only.
  explicit UdpSkeletonSource(const SkeletonLinkConfig& config);
  UdpSkeletonSource(const UdpSkeletonSource&) = delete;
  UdpSkeletonSource& operator=(const UdpSkeletonSource&) = delete;

  /// Drains pending datagrams; the newest accepted frame, mapped to the canonical set and shifted
  /// to the local clock. kOk (out written); kNoData (nothing new, out unchanged); kLost when no
  /// frame was accepted for timeout_ns (counted from construction before the first frame), every
  /// read while it lasts; kError on a socket error with nothing accepted.
  /// @note Real-time safe: bounded non-blocking receives, no allocation, no locks, no throw.
  [[nodiscard]] control::LinkStatus read(control::SkeletonFrame& out) noexcept override;

  [[nodiscard]] const SkeletonLinkCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const UdpEndpoint& local() const noexcept { return socket_.local(); }
  [[nodiscard]] const SkeletonLinkConfig& config() const noexcept { return config_; }
  /// Current sender -> local clock offset estimate [ns] (0 before the first datagram).
  [[nodiscard]] std::int64_t clock_offset_ns() const noexcept { return offset_ns_; }
  /// Age of the last accepted frame when it was received [ns].
  [[nodiscard]] std::int64_t last_age_ns() const noexcept { return last_age_ns_; }
  /// The body being followed (valid when has_body()).
  [[nodiscard]] std::uint32_t body_id() const noexcept { return body_id_; }
  [[nodiscard]] bool has_body() const noexcept { return have_body_; }
  /// The joint set of the last accepted datagram.
  [[nodiscard]] SkeletonJointSet last_joint_set() const noexcept { return last_set_; }

 private:
  void add_offset_sample(std::int64_t sample_ns) noexcept;
  SkeletonLinkConfig config_;
  UdpSocket socket_;
  SkeletonLinkCounters counters_{};
  std::array<std::int64_t, kSkeletonMaxOffsetWindow> window_{};
  int window_size_ = 0;
  int window_next_ = 0;
  std::int64_t offset_ns_ = 0;
  std::int64_t last_accept_local_ns_ = 0;  // receive time of the last accepted frame (or start)
  std::int64_t last_age_ns_ = 0;
  bool have_body_ = false;
  bool have_sequence_ = false;
  bool lost_ = false;
  std::uint32_t body_id_ = 0;
  std::uint32_t last_sequence_ = 0;
  SkeletonJointSet last_set_ = SkeletonJointSet::kCanonical;
  SkeletonDatagram datagram_{};
  control::SkeletonFrame frame_{};
  std::array<std::uint8_t, kSkeletonMaxDatagramSize + 1> rx_{};
};

}  // namespace dualarm::drivers

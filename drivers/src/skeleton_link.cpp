#include <dualarm/drivers/detail/bytes.hpp>
#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/drivers/skeleton_link.hpp>

#include <algorithm>
#include <stdexcept>

namespace dualarm::drivers {

using control::LinkStatus;

namespace {

SkeletonLinkConfig validated(const SkeletonLinkConfig& c) {
  const std::string where = "skeleton link on " + to_string(c.local) + ": ";
  if (c.timeout_ns <= 0) throw std::invalid_argument(where + "timeout_ns must be > 0");
  if (c.max_age_ns <= 0) throw std::invalid_argument(where + "max_age_ns must be > 0");
  if (c.max_datagrams_per_read < 1) throw std::invalid_argument(where + "max_datagrams_per_read must be >= 1");
  if (c.offset_window < 1 || c.offset_window > kSkeletonMaxOffsetWindow)
    throw std::invalid_argument(where + "offset_window must be in [1, " + std::to_string(kSkeletonMaxOffsetWindow) +
                                "]");
  return c;
}

}  // namespace

UdpSkeletonSource::UdpSkeletonSource(const SkeletonLinkConfig& config)
    : config_(validated(config)), socket_(config.local, config.rcvbuf_bytes), last_accept_local_ns_(monotonic_ns()) {}

void UdpSkeletonSource::add_offset_sample(std::int64_t sample_ns) noexcept {
  window_[static_cast<std::size_t>(window_next_)] = sample_ns;
  window_next_ = (window_next_ + 1) % config_.offset_window;
  window_size_ = std::min(window_size_ + 1, config_.offset_window);
  std::int64_t m = window_[0];
  for (int i = 1; i < window_size_; ++i) m = std::min(m, window_[static_cast<std::size_t>(i)]);
  offset_ns_ = m;
}

LinkStatus UdpSkeletonSource::read(control::SkeletonFrame& out) noexcept {
  bool got = false;
  bool socket_error = false;
  for (int i = 0; i < config_.max_datagrams_per_read; ++i) {
    std::size_t n = 0;
    UdpEndpoint from{};
    std::int64_t t_rx = 0;
    const UdpIo io = socket_.receive(rx_, n, from, t_rx);
    if (io == UdpIo::kWouldBlock) break;
    if (io == UdpIo::kError) {
      ++counters_.transport_errors;
      socket_error = true;
      break;
    }
    ++counters_.received;
    if (from.address != config_.source.address || (config_.source.port != 0 && from.port != config_.source.port)) {
      ++counters_.foreign;
      continue;
    }
    if (io == UdpIo::kTruncated || n > kSkeletonMaxDatagramSize) {
      ++counters_.truncated;
      continue;
    }
    const SkeletonStatus st = decode_skeleton(std::span<const std::uint8_t>(rx_.data(), n), datagram_);
    if (st != SkeletonStatus::kOk) {
      ++counters_.malformed[static_cast<std::size_t>(st)];
      ++counters_.malformed_total;
      if (st == SkeletonStatus::kNonFinite) ++counters_.non_finite;
      continue;
    }
    add_offset_sample(t_rx - datagram_.send_ns);
    if (have_body_ && datagram_.body_id != body_id_) {
      ++counters_.body_switch;
      continue;
    }
    if (have_sequence_ && detail::sequence_distance(last_sequence_, datagram_.sequence) <= 0) {
      ++counters_.out_of_order;
      continue;
    }
    const std::int64_t t_capture_local = datagram_.capture_ns + offset_ns_;
    const std::int64_t age = t_rx - t_capture_local;
    if (age > config_.max_age_ns) {
      ++counters_.stale;
      continue;
    }
    if (!skeleton_to_canonical(datagram_, frame_)) {  // cannot happen after a good decode
      ++counters_.malformed_total;
      continue;
    }
    frame_.t_capture_ns = t_capture_local;
    if (got) ++counters_.superseded;
    got = true;
    ++counters_.accepted;
    have_body_ = true;
    body_id_ = datagram_.body_id;
    have_sequence_ = true;
    last_sequence_ = datagram_.sequence;
    last_accept_local_ns_ = t_rx;
    last_age_ns_ = age;
    last_set_ = datagram_.joint_set;
  }
  if (got) {
    lost_ = false;
    out = frame_;
    return LinkStatus::kOk;
  }
  if (monotonic_ns() - last_accept_local_ns_ > config_.timeout_ns) {
    if (!lost_) {
      lost_ = true;
      ++counters_.lost_events;
      // A new session: the next body seen is followed, its sequence starts afresh.
      have_body_ = false;
      have_sequence_ = false;
    }
    return LinkStatus::kLost;
  }
  return socket_error ? LinkStatus::kError : LinkStatus::kNoData;
}

}  // namespace dualarm::drivers

#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/hostsim/skeleton_server.hpp>

#include <stdexcept>

namespace dualarm::hostsim {

namespace {

const SkeletonServerConfig& validated(const SkeletonServerConfig& c) {
  if (drivers::skeleton_joint_count(c.joint_set) == 0)
    throw std::invalid_argument("skeleton stream server: unknown joint set");
  if (c.max_frames_per_poll < 1)
    throw std::invalid_argument("skeleton stream server: max_frames_per_poll must be >= 1");
  if (c.destination.port == 0) throw std::invalid_argument("skeleton stream server: the destination needs a port");
  return c;
}

}  // namespace

SkeletonStreamServer::SkeletonStreamServer(const SimulatedOperator& op, const SkeletonServerConfig& config)
    : op_(op), config_(validated(config)), socket_(config.local) {}

int SkeletonStreamServer::poll(std::int64_t now_ns) noexcept {
  const std::int64_t latency = op_.latency_ns();
  // A tracker does not send a backlog: when far behind, skip to the newest frames.
  const std::int64_t since = now_ns - op_.t0_ns() - latency;
  if (since < 0) return 0;
  int sent = 0;
  for (int i = 0; i < config_.max_frames_per_poll; ++i) {
    if (next_ == 0xFFFFFFFFU || op_.capture_time_ns(next_) + latency > now_ns) break;
    // Skip ahead if more than max_frames_per_poll frames are due.
    const std::uint32_t ahead = next_ + static_cast<std::uint32_t>(config_.max_frames_per_poll);
    if (i == 0 && op_.capture_time_ns(ahead) + latency <= now_ns) {
      std::uint32_t lo = ahead;
      std::uint32_t step = 1;
      while (op_.capture_time_ns(lo + step) + latency <= now_ns && step < (1U << 30U)) {
        lo += step;
        step *= 2;
      }
      while (step > 1) {  // binary search the newest due frame in [lo, lo + step)
        step /= 2;
        if (op_.capture_time_ns(lo + step) + latency <= now_ns) lo += step;
      }
      skipped_ += lo + 1 - static_cast<std::uint32_t>(config_.max_frames_per_poll) - next_;
      next_ = lo + 1 - static_cast<std::uint32_t>(config_.max_frames_per_poll);
    }
    control::SkeletonFrame f;
    bool dropped = false;
    (void)op_.frame_at_index(next_, f, dropped);
    ++next_;
    if (dropped) continue;
    drivers::SkeletonDatagram d;
    (void)drivers::canonical_to_skeleton(f, config_.joint_set, d);
    d.capture_ns = f.t_capture_ns + config_.sender_clock_offset_ns;
    d.send_ns = now_ns + config_.sender_clock_offset_ns;
    std::size_t n = 0;
    if (drivers::encode_skeleton(d, tx_, n) != drivers::SkeletonStatus::kOk) {
      ++send_errors_;
      continue;
    }
    if (socket_.send_to(std::span<const std::uint8_t>(tx_.data(), n), config_.destination) != drivers::UdpIo::kOk) {
      ++send_errors_;
      continue;
    }
    ++sent_;
    ++sent;
  }
  return sent;
}

}  // namespace dualarm::hostsim

#include <dualarm/drivers/hsc_link.hpp>

#include <algorithm>
#include <stdexcept>

namespace dualarm::drivers {

using control::LinkStatus;

HscRobotLink::HscRobotLink(const HscLinkConfig& config)
    : config_(config), socket_(config.local), tracker_(config.session) {
  sent_sequence_.fill(0xFFFFFFFFU);
}

void HscRobotLink::connect(double timeout_s) {
  const std::int64_t t_end = monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  bool first = true;
  while (monotonic_ns() < t_end) {
    (void)send_keepalive(first);
    first = false;
    if (socket_.wait_readable(2)) {
      control::JointMeasurement m;
      const LinkStatus st = read(m);
      if (st == LinkStatus::kOk || st == LinkStatus::kError) {
        fresh_ = true;  // the next read() returns this state even if nothing newer came
        return;
      }
    }
  }
  throw std::runtime_error("HSC link: no valid state from the robot at " + to_string(config_.robot) + " within " +
                           std::to_string(timeout_s) + " s (" + std::to_string(counters_.foreign) + " foreign, " +
                           std::to_string(counters_.malformed) + " malformed datagrams)");
}

LinkStatus HscRobotLink::read(control::JointMeasurement& out) noexcept {
  bool got = false;
  bool socket_error = false;
  for (int i = 0; i < config_.max_datagrams_per_cycle; ++i) {
    std::size_t n = 0;
    UdpEndpoint from{};
    std::int64_t t_ns = 0;
    const UdpIo io = socket_.receive(rx_, n, from, t_ns);
    if (io == UdpIo::kWouldBlock) break;
    if (io == UdpIo::kError) {
      ++counters_.receive_errors;
      socket_error = true;
      break;
    }
    ++counters_.datagrams;
    if (!(from == config_.robot)) {
      ++counters_.foreign;
      continue;
    }
    HscState st;
    const HscStatus ds = io == UdpIo::kTruncated ? HscStatus::kBadLength
                                                 : decode_state(std::span<const std::uint8_t>(rx_.data(), n), st);
    if (ds != HscStatus::kOk) {
      ++counters_.malformed;
      ++counters_.by_code[static_cast<std::size_t>(ds)];
      continue;
    }
    switch (tracker_.on_packet(st.robot_sequence)) {
      case HscSeqResult::kAccepted:
      case HscSeqResult::kFirst: {
        if (have_state_) counters_.max_state_gap_ns = std::max(counters_.max_state_gap_ns, t_ns - state_t_ns_);
        state_ = st;
        state_t_ns_ = t_ns;
        have_state_ = true;
        got = true;
        ++counters_.accepted;
        // Round trip: the echoed command's send time.
        const std::size_t slot = st.echoed_sequence % kRttSlots;
        if (sent_sequence_[slot] == st.echoed_sequence) {
          const double rtt_us = static_cast<double>(t_ns - sent_t_ns_[slot]) * 1e-3;
          sent_sequence_[slot] = st.echoed_sequence + 1U;  // use each echo once
          rtt_.last_us = rtt_us;
          rtt_.min_us = rtt_.count == 0 ? rtt_us : std::min(rtt_.min_us, rtt_us);
          rtt_.max_us = std::max(rtt_.max_us, rtt_us);
          rtt_.sum_us += rtt_us;
          ++rtt_.count;
        }
        break;
      }
      case HscSeqResult::kDuplicate: ++counters_.duplicates; break;
      case HscSeqResult::kOld: ++counters_.old; break;
      case HscSeqResult::kJump:
      case HscSeqResult::kDropped: break;
    }
  }
  counters_.lost = tracker_.lost_packets();
  const HscLinkState ls = tracker_.end_cycle();
  if (ls == HscLinkState::kLost || ls == HscLinkState::kDropped) return LinkStatus::kLost;
  if (!got && !fresh_) {
    ++counters_.missed_cycles;
    return socket_error ? LinkStatus::kError : LinkStatus::kNoData;
  }
  fresh_ = false;
  for (int j = 0; j < kHscJoints; ++j) out.q_rad[j] = state_.q_rad[static_cast<std::size_t>(j)];
  out.t_ns = state_t_ns_;
  out.sequence = state_.robot_sequence;
  if ((state_.status & (kHscStatusError | kHscStatusEstop)) != 0) return LinkStatus::kError;
  // The robot's watchdog dropped our session: it holds and ignores commands until a new one.
  if ((state_.status & kHscStatusCommandTimeout) != 0) return LinkStatus::kLost;
  return LinkStatus::kOk;
}

LinkStatus HscRobotLink::send(std::uint32_t flags, const control::Vector15d& dq) noexcept {
  HscCommand cmd;
  cmd.sequence = sequence_;
  cmd.flags = flags;
  for (int j = 0; j < kHscJoints; ++j) cmd.dq_rad[static_cast<std::size_t>(j)] = dq[j];
  const HscStatus es = encode_command(cmd, tx_);
  if (es != HscStatus::kOk) {
    ++counters_.rejected;
    return LinkStatus::kRejected;
  }
  const std::int64_t t_ns = monotonic_ns();
  if (socket_.send_to(tx_, config_.robot) != UdpIo::kOk) {
    ++counters_.send_errors;
    return LinkStatus::kError;
  }
  if (last_send_ns_ != 0) counters_.max_send_gap_ns = std::max(counters_.max_send_gap_ns, t_ns - last_send_ns_);
  last_send_ns_ = t_ns;
  const std::size_t slot = sequence_ % kRttSlots;
  sent_sequence_[slot] = sequence_;
  sent_t_ns_[slot] = t_ns;
  ++sequence_;
  ++counters_.sent;
  return LinkStatus::kOk;
}

LinkStatus HscRobotLink::write(const control::Vector15d& dq_rad) noexcept {
  if (!dq_rad.allFinite()) {
    ++counters_.rejected;
    return LinkStatus::kRejected;
  }
  return send(kHscFlagMotion, dq_rad);
}

LinkStatus HscRobotLink::send_keepalive(bool session_start) noexcept {
  return send(session_start ? kHscFlagSessionStart : 0U, control::Vector15d::Zero());
}

LinkStatus HscRobotLink::send_stop() noexcept { return send(kHscFlagStop, control::Vector15d::Zero()); }

}  // namespace dualarm::drivers

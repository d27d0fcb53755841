#include <dualarm/hostsim/hsc_bridge.hpp>

#include <algorithm>

namespace dualarm::hostsim {

using drivers::HscSeqResult;

HscBridge::HscBridge(control::RobotLink& plant, const HscBridgeConfig& config)
    : plant_(plant),
      config_(config),
      socket_(config.local),
      spoof_socket_(drivers::UdpEndpoint{config.local.address, 0}),
      tracker_(config.session),
      out_pipe_(config.seed * 2 + 1),
      in_pipe_(config.seed * 2 + 2) {
  config_.fifo_depth = std::clamp(config_.fifo_depth, 1, static_cast<int>(fifo_.size()));
  out_pipe_.set_spoof_socket(&spoof_socket_);
  (void)plant_.read(meas_);
}

void HscBridge::on_command(const drivers::HscCommand& cmd, const drivers::UdpEndpoint& from) noexcept {
  if (config_.controller && !(from == *config_.controller)) {
    ++counters_.foreign;
    return;
  }
  if ((cmd.flags & drivers::kHscFlagSessionStart) != 0) {
    tracker_.reset();
    peer_ = from;
    hold_ = false;
    timed_out_ = false;
    fifo_size_ = 0;
    ++counters_.sessions;
  } else if (!peer_ || !(from == *peer_)) {
    ++counters_.foreign;
    return;
  }
  switch (tracker_.on_packet(cmd.sequence)) {
    case HscSeqResult::kAccepted:
    case HscSeqResult::kFirst: break;
    case HscSeqResult::kDuplicate: ++counters_.duplicates; return;
    case HscSeqResult::kOld: ++counters_.old; return;
    case HscSeqResult::kJump: ++counters_.jumps; return;
    case HscSeqResult::kDropped: return;
  }
  ++counters_.accepted;
  if ((cmd.flags & drivers::kHscFlagStop) != 0) {
    hold_ = true;
    fifo_size_ = 0;
    return;
  }
  if ((cmd.flags & drivers::kHscFlagMotion) == 0) {
    ++counters_.keepalives;
    return;
  }
  ++counters_.motions;
  if (hold_ || timed_out_) return;
  if (fifo_size_ == config_.fifo_depth) {  // the oldest is dropped: the controller is ahead
    fifo_head_ = (fifo_head_ + 1) % static_cast<int>(fifo_.size());
    --fifo_size_;
    ++counters_.overflows;
  }
  const int tail = (fifo_head_ + fifo_size_) % static_cast<int>(fifo_.size());
  for (int j = 0; j < drivers::kHscJoints; ++j)
    fifo_[static_cast<std::size_t>(tail)][j] = cmd.dq_rad[static_cast<std::size_t>(j)];
  ++fifo_size_;
}

void HscBridge::tick() noexcept {
  // 1. Receive: socket -> inbound pipe (faults) -> session rules.
  for (int i = 0; i < 64; ++i) {
    std::size_t n = 0;
    drivers::UdpEndpoint from{};
    std::int64_t t_ns = 0;
    const drivers::UdpIo io = socket_.receive(rx_, n, from, t_ns);
    if (io == drivers::UdpIo::kWouldBlock || io == drivers::UdpIo::kError) break;
    ++counters_.datagrams;
    in_pipe_.push(nullptr, std::span<const std::uint8_t>(rx_.data(), n), from, tick_);
  }
  for (;;) {
    drivers::UdpEndpoint from{};
    const std::size_t n = in_pipe_.pop(tick_, rx_, from);
    if (n == 0) break;
    drivers::HscCommand cmd;
    if (drivers::decode_command(std::span<const std::uint8_t>(rx_.data(), n), cmd) != drivers::HscStatus::kOk) {
      ++counters_.malformed;
      continue;
    }
    on_command(cmd, from);
  }
  const drivers::HscLinkState ls = tracker_.end_cycle();
  if ((ls == drivers::HscLinkState::kLost || ls == drivers::HscLinkState::kDropped) && !timed_out_) {
    timed_out_ = true;  // hold until a new session
    fifo_size_ = 0;
    ++counters_.timeouts;
  }

  // 2. Apply one period's increments (none queued: nothing moves, time still passes).
  control::Vector15d dq = control::Vector15d::Zero();
  if (fifo_size_ > 0 && !hold_ && !timed_out_ && !estop_) {
    dq = fifo_[static_cast<std::size_t>(fifo_head_)];
    fifo_head_ = (fifo_head_ + 1) % static_cast<int>(fifo_.size());
    --fifo_size_;
    ++counters_.applied;
  } else if (peer_ && !hold_ && !timed_out_) {
    ++counters_.underruns;
  }
  (void)plant_.write(dq);
  (void)plant_.read(meas_);

  // 3. Answer the session's controller.
  status_ = drivers::kHscStatusServoOn | (estop_ ? drivers::kHscStatusEstop : 0U) |
            (alarm_code_ != 0 ? drivers::kHscStatusError : 0U) |
            ((hold_ || timed_out_ || estop_) ? drivers::kHscStatusHold : drivers::kHscStatusHscActive) |
            (timed_out_ ? drivers::kHscStatusCommandTimeout : 0U);
  if (peer_) {
    drivers::HscState st;
    st.echoed_sequence = tracker_.last_sequence();
    st.robot_sequence = robot_sequence_++;
    st.status = status_;
    st.alarm_code = alarm_code_;
    for (int j = 0; j < drivers::kHscJoints; ++j) {
      st.q_rad[static_cast<std::size_t>(j)] = meas_.q_rad[j];
      st.applied_dq_rad[static_cast<std::size_t>(j)] = dq[j];
    }
    if (drivers::encode_state(st, tx_) == drivers::HscStatus::kOk) {
      out_pipe_.push(&socket_, tx_, *peer_, tick_);
      ++counters_.states_sent;
    }
  }
  out_pipe_.flush(tick_);
  ++tick_;
}

}  // namespace dualarm::hostsim

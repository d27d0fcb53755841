#include <dualarm/drivers/rdt_port.hpp>

#include <algorithm>
#include <stdexcept>

namespace dualarm::drivers {

using control::LinkStatus;

RdtFtPort::RdtFtPort(const RdtPortConfig& config) : config_(config), socket_(config.local), tracker_(config.tracker) {
  if (!(config.scale.counts_per_force > 0.0 && config.scale.counts_per_torque > 0.0))
    throw std::invalid_argument("RDT sensor " + to_string(config.sensor) + ": counts per unit must be > 0");
}

RdtFtPort::~RdtFtPort() { (void)stop(); }

bool RdtFtPort::send_request(RdtCommand command, std::uint32_t sample_count) noexcept {
  std::array<std::uint8_t, kRdtRequestSize> req{};
  if (encode_rdt_request(command, sample_count, req) != RdtStatus::kOk) return false;
  if (socket_.send_to(req, config_.sensor) != UdpIo::kOk) {
    ++counters_.transport_errors;
    return false;
  }
  return true;
}

bool RdtFtPort::stop() noexcept { return send_request(RdtCommand::kStopStreaming, 0); }
bool RdtFtPort::bias() noexcept { return send_request(RdtCommand::kSetSoftwareBias, 0); }

void RdtFtPort::start(double timeout_s, bool bias_first, std::uint32_t sample_count) {
  const std::int64_t t_end = monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  if (bias_first) (void)bias();
  while (monotonic_ns() < t_end) {
    (void)send_request(RdtCommand::kStartRealTimeStreaming, sample_count);
    const std::int64_t t_retry = monotonic_ns() + 100'000'000;
    while (monotonic_ns() < std::min(t_retry, t_end)) {
      if (!socket_.wait_readable(10)) continue;
      control::FtMeasurement m;
      const LinkStatus st = read(m);
      if (st == LinkStatus::kOk || st == LinkStatus::kError) {
        fresh_ = true;
        return;
      }
    }
  }
  throw std::runtime_error("RDT sensor " + to_string(config_.sensor) + ": no valid record within " +
                           std::to_string(timeout_s) + " s (" + std::to_string(counters_.foreign) + " foreign, " +
                           std::to_string(counters_.malformed) + " malformed datagrams)");
}

LinkStatus RdtFtPort::read(control::FtMeasurement& out) noexcept {
  bool got = false;
  bool socket_error = false;
  for (int i = 0; i < config_.max_datagrams_per_cycle; ++i) {
    std::size_t n = 0;
    UdpEndpoint from{};
    std::int64_t t_ns = 0;
    const UdpIo io = socket_.receive(rx_, n, from, t_ns);
    if (io == UdpIo::kWouldBlock) break;
    if (io == UdpIo::kError) {
      ++counters_.transport_errors;
      socket_error = true;
      break;
    }
    if (!(from == config_.sensor)) {
      ++counters_.foreign;
      continue;
    }
    RdtRecord rec;
    if (io == UdpIo::kTruncated ||
        decode_rdt_record(std::span<const std::uint8_t>(rx_.data(), n), rec) != RdtStatus::kOk) {
      ++counters_.malformed;
      continue;
    }
    const RdtSeqResult r = tracker_.on_record(rec.rdt_sequence);
    if (r == RdtSeqResult::kOutOfOrder) continue;
    control::FtMeasurement m;
    if (rdt_to_measurement(rec, config_.scale, m) != RdtStatus::kOk) {
      ++counters_.malformed;
      continue;
    }
    m.t_ns = t_ns;
    record_ = rec;
    meas_ = m;
    got = true;
  }
  counters_.received = tracker_.received();
  counters_.lost = tracker_.lost();
  counters_.out_of_order = tracker_.out_of_order();
  counters_.restarts = tracker_.restarts();
  const bool stale = tracker_.end_cycle();
  if (!got && !fresh_) {
    if (stale) {
      ++counters_.stale_cycles;
      return LinkStatus::kLost;
    }
    return socket_error ? LinkStatus::kError : LinkStatus::kNoData;
  }
  fresh_ = false;
  out = meas_;
  if (decode_rdt_status(record_.status).error) return LinkStatus::kError;
  return LinkStatus::kOk;
}

}  // namespace dualarm::drivers

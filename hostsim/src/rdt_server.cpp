#include <dualarm/hostsim/rdt_server.hpp>

namespace dualarm::hostsim {

RdtServer::RdtServer(const RdtServerConfig& config)
    : config_(config),
      socket_(config.local),
      spoof_socket_(drivers::UdpEndpoint{config.local.address, 0}),
      pipe_(config.seed) {
  pipe_.set_spoof_socket(&spoof_socket_);
}

void RdtServer::tick(const control::FtMeasurement* m) noexcept {
  for (int i = 0; i < 16; ++i) {
    std::size_t n = 0;
    drivers::UdpEndpoint from{};
    std::int64_t t_ns = 0;
    const drivers::UdpIo io = socket_.receive(rx_, n, from, t_ns);
    if (io == drivers::UdpIo::kWouldBlock || io == drivers::UdpIo::kError) break;
    ++counters_.requests;
    drivers::RdtCommand cmd{};
    std::uint32_t count = 0;
    if (io != drivers::UdpIo::kOk || drivers::decode_rdt_request(std::span<const std::uint8_t>(rx_.data(), n), cmd,
                                                                 count) != drivers::RdtStatus::kOk) {
      ++counters_.bad_requests;
      continue;
    }
    switch (cmd) {
      case drivers::RdtCommand::kStartRealTimeStreaming:
        client_ = from;
        remaining_ = count;
        ++counters_.starts;
        break;
      case drivers::RdtCommand::kStopStreaming:
        client_.reset();
        ++counters_.stops;
        break;
      case drivers::RdtCommand::kSetSoftwareBias:
        bias_pending_ = true;
        ++counters_.biases;
        break;
    }
  }
  if (bias_pending_ && m != nullptr) {
    bias_ = m->wrench_S;
    bias_pending_ = false;
  }
  if (client_ && m != nullptr) {
    for (int r = 0; r < config_.records_per_tick && client_; ++r) {
      control::FtMeasurement out = *m;
      out.wrench_S -= bias_;
      drivers::RdtRecord rec;
      rec.status = status_bits_;
      if (drivers::measurement_to_rdt(out, config_.scale, rec) != drivers::RdtStatus::kOk) break;
      rec.rdt_sequence = rdt_sequence_++;
      rec.ft_sequence = ft_sequence_++;
      drivers::encode_rdt_record(rec, tx_);
      pipe_.push(&socket_, tx_, *client_, tick_);
      ++counters_.records_sent;
      if (remaining_ > 0 && --remaining_ == 0) client_.reset();
    }
  }
  pipe_.flush(tick_);
  ++tick_;
}

}  // namespace dualarm::hostsim

#include <dualarm/hostsim/wire_faults.hpp>

#include <algorithm>
#include <cstring>

namespace dualarm::hostsim {

void WirePipe::enqueue(drivers::UdpSocket* socket, std::span<const std::uint8_t> bytes, const drivers::UdpEndpoint& to,
                       std::uint64_t due, std::uint64_t order_boost) noexcept {
  for (Slot& s : slots_) {
    if (s.used) continue;
    s.used = true;
    s.due = due;
    s.order = next_order_++ + order_boost;
    s.socket = socket;
    s.to = to;
    s.size = std::min(bytes.size(), kMaxDatagram);
    std::memcpy(s.bytes.data(), bytes.data(), s.size);
    return;
  }
  ++counters_.overflow;
}

void WirePipe::push(drivers::UdpSocket* socket, std::span<const std::uint8_t> bytes, const drivers::UdpEndpoint& to,
                    std::uint64_t tick) noexcept {
  if (config_.stop) {
    ++counters_.stopped;
    return;
  }
  if (roll(config_.loss)) {
    ++counters_.dropped;
    return;
  }
  std::array<std::uint8_t, kMaxDatagram> buf{};
  std::size_t n = std::min(bytes.size(), kMaxDatagram);
  std::memcpy(buf.data(), bytes.data(), n);
  if (n > 0 && roll(config_.corrupt)) {
    ++counters_.corrupted;
    if (config_.truncate_on_corrupt) {
      n = n > 4 ? n - 4 : 0;
    } else {
      const auto bit = static_cast<std::size_t>(rng_() % (8 * n));
      buf[bit / 8] = static_cast<std::uint8_t>(buf[bit / 8] ^ (1U << (bit % 8)));
    }
  }
  std::uint64_t due = tick + static_cast<std::uint64_t>(std::max(0, config_.delay_ticks));
  if (config_.delay_ticks > 0) ++counters_.delayed;
  // A reordered datagram is held back one tick and queued behind what is sent in that tick (its
  // order key is pushed past anything enqueued meanwhile).
  const bool reorder = roll(config_.reorder);
  if (reorder) {
    ++counters_.reordered;
    due += 1;
  }
  const std::uint64_t boost = reorder ? kSlots : 0;
  const std::span<const std::uint8_t> out(buf.data(), n);
  enqueue(socket, out, to, due, boost);
  if (roll(config_.duplicate)) {
    ++counters_.duplicated;
    enqueue(socket, out, to, due, boost);
  }
  if (config_.spoof && spoof_ != nullptr && socket != nullptr) {
    ++counters_.spoofed;
    enqueue(spoof_, out, to, due, boost);
  }
  ++counters_.passed;
}

void WirePipe::flush(std::uint64_t tick) noexcept {
  for (;;) {
    Slot* next = nullptr;
    for (Slot& s : slots_)
      if (s.used && s.socket != nullptr && s.due <= tick && (next == nullptr || s.order < next->order)) next = &s;
    if (next == nullptr) return;
    (void)next->socket->send_to(std::span<const std::uint8_t>(next->bytes.data(), next->size), next->to);
    next->used = false;
  }
}

std::size_t WirePipe::pop(std::uint64_t tick, std::span<std::uint8_t> out, drivers::UdpEndpoint& from) noexcept {
  Slot* next = nullptr;
  for (Slot& s : slots_)
    if (s.used && s.socket == nullptr && s.due <= tick && (next == nullptr || s.order < next->order)) next = &s;
  if (next == nullptr) return 0;
  const std::size_t n = std::min(next->size, out.size());
  std::memcpy(out.data(), next->bytes.data(), n);
  from = next->to;
  next->used = false;
  return n;
}

}  // namespace dualarm::hostsim

#pragma once
/// @file Faults on the wire, for the wire-level simulation: every datagram a hostsim server sends
/// (and every command the simulated robot receives) passes through a WirePipe, which can drop,
/// delay, reorder, duplicate or corrupt it, and can spoof it (the same bytes again from another
/// port, which the receiver must count and drop). Deterministic for a seed; preallocated.

#include <dualarm/drivers/udp.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>

namespace dualarm::hostsim {

/// What a pipe does to each datagram; probabilities per datagram in [0, 1].
struct WireFaultConfig {
  double loss = 0.0;                 ///< dropped
  double duplicate = 0.0;            ///< sent twice
  double reorder = 0.0;              ///< held back one extra tick, so the next one overtakes it
  double corrupt = 0.0;              ///< one bit flipped (or, with truncate_on_corrupt, 4 bytes cut off)
  bool truncate_on_corrupt = false;  ///< for protocols without a checksum (RDT): corruption = bad length
  int delay_ticks = 0;               ///< every datagram sent this many ticks late
  bool spoof = false;                ///< every datagram also sent from a second socket (a wrong port)
  bool stop = false;                 ///< nothing is sent at all (a stream that stops, a dead robot)
  [[nodiscard]] bool any() const noexcept {
    return loss > 0.0 || duplicate > 0.0 || reorder > 0.0 || corrupt > 0.0 || delay_ticks > 0 || spoof || stop;
  }
};

struct WirePipeCounters {
  std::uint64_t passed = 0, dropped = 0, duplicated = 0, reordered = 0, corrupted = 0, delayed = 0, spoofed = 0,
                stopped = 0, overflow = 0;
};

/// A delay line of datagrams. push() takes one datagram at tick `tick`; flush(tick) sends those due.
class WirePipe {
 public:
  static constexpr std::size_t kSlots = 256;
  static constexpr std::size_t kMaxDatagram = 512;

  explicit WirePipe(std::uint64_t seed) : rng_(seed) {}
  void set_config(const WireFaultConfig& c) noexcept { config_ = c; }
  [[nodiscard]] const WireFaultConfig& config() const noexcept { return config_; }
  /// The socket spoofed copies come from (must not be the receiver's expected peer).
  void set_spoof_socket(drivers::UdpSocket* s) noexcept { spoof_ = s; }

  /// Takes one outgoing datagram from `socket` to `to`, or (socket == nullptr) one incoming
  /// datagram, delivered by pop() instead of being sent.
  void push(drivers::UdpSocket* socket, std::span<const std::uint8_t> bytes, const drivers::UdpEndpoint& to,
            std::uint64_t tick) noexcept;
  /// Sends every outgoing datagram due at or before `tick`, in order.
  void flush(std::uint64_t tick) noexcept;
  /// The next incoming datagram due at or before `tick`: copies it into `out` and returns its size,
  /// or 0 if none.
  [[nodiscard]] std::size_t pop(std::uint64_t tick, std::span<std::uint8_t> out, drivers::UdpEndpoint& from) noexcept;

  [[nodiscard]] const WirePipeCounters& counters() const noexcept { return counters_; }

 private:
  struct Slot {
    bool used = false;
    std::uint64_t due = 0;
    std::uint64_t order = 0;
    drivers::UdpSocket* socket = nullptr;
    drivers::UdpEndpoint to{};
    std::size_t size = 0;
    std::array<std::uint8_t, kMaxDatagram> bytes{};
  };
  void enqueue(drivers::UdpSocket* socket, std::span<const std::uint8_t> bytes, const drivers::UdpEndpoint& to,
               std::uint64_t due, std::uint64_t order_boost) noexcept;
  bool roll(double p) noexcept { return p > 0.0 && uniform_(rng_) < p; }
  WireFaultConfig config_{};
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  drivers::UdpSocket* spoof_ = nullptr;
  std::array<Slot, kSlots> slots_{};
  std::uint64_t next_order_ = 0;
  WirePipeCounters counters_{};
};

}  // namespace dualarm::hostsim

#pragma once
/// @file The in-process CAN transport: two CanBus endpoints over
/// socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC). Each datagram is one linux
/// `struct can_frame` (16 bytes), so a frame crosses exactly as it would cross a raw CAN socket and
/// goes through the same classification (can_bus.hpp). What a frame sent on one endpoint does:
/// it arrives on the other one only (like a bus with two nodes and no local loopback).
///
/// Timestamp: CLOCK_MONOTONIC read right after the receiving recv() (there is no kernel
/// timestamp on AF_UNIX); no header is added to the datagram.
/// Filter: set_receive_filter() emulates CAN_RAW_FILTER with exact-id filters (mask CAN_SFF_MASK |
/// CAN_EFF_FLAG | CAN_RTR_FLAG); a rejected frame is consumed, counted in `filtered` and gives
/// kDropped (the kernel would drop it silently before the socket). Error frames always pass.
/// inject() sends any linux can_frame (error frames, extended or remote frames) for tests.

#include <dualarm/drivers/can_bus.hpp>

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string_view>

namespace dualarm::drivers {

/// One end of the pair. Not movable (the driver keeps a CanBus&). Closes its socket on destruction
/// (the peer then reads kError: peer closed).
class SeqpacketCanBus final : public CanBus {
 public:
  /// Takes ownership of `fd` (one end of a SOCK_SEQPACKET socketpair, non-blocking).
  explicit SeqpacketCanBus(int fd) noexcept : fd_(fd) {}
  ~SeqpacketCanBus() override;

  [[nodiscard]] bool wait_readable(std::chrono::nanoseconds timeout) noexcept override;
  void set_receive_filter(std::span<const std::uint32_t> ids) override;
  [[nodiscard]] std::string_view name() const noexcept override { return "seqpacket"; }

  /// Sends `f` as is (any can_id flags, any len): for injecting error frames and foreign frames in
  /// tests. Counted in tx_frames on kOk. @note Real-time safe.
  [[nodiscard]] CanIoStatus inject(const ::can_frame& f) noexcept;

  [[nodiscard]] int fd() const noexcept { return fd_; }

 protected:
  [[nodiscard]] RawIo write_frame(const ::can_frame& f) noexcept override;
  [[nodiscard]] RawIo read_frame(::can_frame& f, std::int64_t& t_ns) noexcept override;

 private:
  int fd_ = -1;
  std::array<std::uint32_t, kCanMaxFilterIds> filter_ids_{};
  std::size_t n_filter_ids_ = 0;  // 0: no filter
};

/// The two endpoints (which is "host" and which is "device" is only a naming convention).
struct SeqpacketCanPair {
  std::unique_ptr<SeqpacketCanBus> host;
  std::unique_ptr<SeqpacketCanBus> device;
};

/// Start-up only. @throws std::system_error if socketpair() fails.
[[nodiscard]] SeqpacketCanPair make_seqpacket_can_pair();

}  // namespace dualarm::drivers

#pragma once
/// @file SocketCAN transport: a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to one
/// interface, non-blocking, behind the CanBus seam (can_bus.hpp).
///
/// Set up at construction (start-up, throws): exact-id receive filters (CAN_RAW_FILTER, mask
/// CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG), error frames (CAN_RAW_ERR_FILTER, default: bus-off,
/// controller, protocol, transceiver, no-ACK, TX timeout, restarted; not the flooding bus-error
/// class), kernel receive timestamps (SO_TIMESTAMPNS, CLOCK_REALTIME, converted to CLOCK_MONOTONIC
/// by the offset between the two clocks read at receive), kernel drop counts (SO_RXQ_OVFL, added
/// to counters().dropped), O_NONBLOCK. Receive is one recvmsg() into a preallocated control buffer;
/// send is one write() (ENOBUFS, the full TX queue of a CAN netdevice, gives kWouldBlock).
/// Use one SocketCanBus per sensor: every raw socket on an interface gets its own copy of the
/// frames that pass its filter.

#include <dualarm/drivers/can_bus.hpp>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace dualarm::drivers {

struct SocketCanOptions {
  std::string interface_name = "can0";  ///< e.g. "can0", "vcan0"
  /// Error classes to receive (CAN_ERR_* bits); 0 picks the default of the file comment.
  std::uint32_t error_mask = 0;
  int rcvbuf_bytes = 0;  ///< SO_RCVBUF (0: the kernel default)
};

class SocketCanBus final : public CanBus {
 public:
  /// Opens, configures and binds the socket; `filter_ids` as set_receive_filter().
  /// @throws std::runtime_error with the interface and the reason; when the kernel has no AF_CAN
  /// (EAFNOSUPPORT) the message says so and how to load it (modprobe can can-raw; vcan for tests).
  SocketCanBus(const SocketCanOptions& options, std::span<const std::uint32_t> filter_ids);
  ~SocketCanBus() override;

  [[nodiscard]] bool wait_readable(std::chrono::nanoseconds timeout) noexcept override;
  void set_receive_filter(std::span<const std::uint32_t> ids) override;
  [[nodiscard]] std::string_view name() const noexcept override { return options_.interface_name; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 protected:
  [[nodiscard]] RawIo write_frame(const ::can_frame& f) noexcept override;
  [[nodiscard]] RawIo read_frame(::can_frame& f, std::int64_t& t_ns) noexcept override;

 private:
  SocketCanOptions options_;
  int fd_ = -1;
  std::uint32_t kernel_drops_ = 0;                       // last SO_RXQ_OVFL value (cumulative in the kernel)
  alignas(8) std::array<unsigned char, 128> control_{};  // cmsg buffer, preallocated
};

/// Default CAN_RAW_ERR_FILTER mask (see the file comment).
[[nodiscard]] std::uint32_t socketcan_default_error_mask() noexcept;

}  // namespace dualarm::drivers

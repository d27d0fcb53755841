#pragma once
/// @file The CAN-bus seam: one non-blocking endpoint on a classic CAN bus, as the F/T driver sees
/// it. Two transports implement it: SocketCanBus (a raw PF_CAN socket, socketcan_bus.hpp) and
/// SeqpacketCanBus (an in-process pair for tests and hostsim, seqpacket_can_bus.hpp). Both carry
/// linux `struct can_frame` and share one conversion and classification path (this file), so an
/// error frame injected into the test transport is decoded exactly as one from the kernel.
///
/// Zones: construction, filters and wait_readable() are start-up (may throw, may block);
/// send() and receive() are the cycle's calls: non-blocking, bounded, allocation-free, noexcept.
/// Timestamps: CanRxFrame::t_ns is CLOCK_MONOTONIC [ns] (the clock of the other drivers), taken
/// from the kernel's receive timestamp where the transport has one. docs/protocols.md, "ATI CAN".

#include <dualarm/drivers/ati_can.hpp>

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

struct can_frame;  // <linux/can.h>; only the .cpp files and tests include it

namespace dualarm::drivers {

/// Result of one send() or receive().
enum class CanIoStatus : std::uint8_t {
  kOk = 0,      ///< a data frame was sent / received
  kNoData,      ///< receive: nothing queued
  kWouldBlock,  ///< send: the transmit queue is full (EAGAIN/ENOBUFS); the frame was not sent
  kErrorFrame,  ///< receive: an error frame (CAN_ERR_FLAG); CanRxFrame::error says what
  kDropped,     ///< receive: a frame was consumed but is unusable (extended/remote frame, bad
                ///< length, or rejected by the emulated filter); counted, call receive() again
  kRejected,    ///< send: not a valid classic standard frame (id > 0x7FF or dlc > 8); not sent
  kError,       ///< a failed system call other than "would block", or the peer closed
};

constexpr const char* to_string(CanIoStatus s) noexcept {
  switch (s) {
    case CanIoStatus::kOk: return "ok";
    case CanIoStatus::kNoData: return "no_data";
    case CanIoStatus::kWouldBlock: return "would_block";
    case CanIoStatus::kErrorFrame: return "error_frame";
    case CanIoStatus::kDropped: return "dropped";
    case CanIoStatus::kRejected: return "rejected";
    case CanIoStatus::kError: return "error";
  }
  return "unknown";
}

/// An error frame decoded (linux/can/error.h: the class in can_id, details in data[]).
struct CanErrorInfo {
  std::uint32_t error_class = 0;     ///< can_id & CAN_ERR_MASK (CAN_ERR_* class bits)
  bool bus_off = false;              ///< CAN_ERR_BUSOFF: the controller left the bus
  bool restarted = false;            ///< CAN_ERR_RESTARTED: the controller is back after bus-off
  bool error_passive = false;        ///< CAN_ERR_CRTL with RX_PASSIVE or TX_PASSIVE
  bool error_warning = false;        ///< CAN_ERR_CRTL with RX_WARNING or TX_WARNING
  bool back_to_active = false;       ///< CAN_ERR_CRTL with CAN_ERR_CRTL_ACTIVE
  bool rx_overflow = false;          ///< CAN_ERR_CRTL with RX_OVERFLOW (controller lost frames)
  bool tx_overflow = false;          ///< CAN_ERR_CRTL with TX_OVERFLOW
  bool tx_timeout = false;           ///< CAN_ERR_TX_TIMEOUT
  bool no_ack = false;               ///< CAN_ERR_ACK: nobody acknowledged our frame
  bool protocol_violation = false;   ///< CAN_ERR_PROT
  bool transceiver = false;          ///< CAN_ERR_TRX (wiring)
  bool bus_error = false;            ///< CAN_ERR_BUSERROR
  bool lost_arbitration = false;     ///< CAN_ERR_LOSTARB
  std::uint8_t controller_bits = 0;  ///< data[1] (CAN_ERR_CRTL_*)
  std::uint8_t tx_error_count = 0;   ///< data[6] when CAN_ERR_CNT is set, else 0
  std::uint8_t rx_error_count = 0;   ///< data[7] when CAN_ERR_CNT is set, else 0
};

/// One received frame: a data frame (`frame`) or, on kErrorFrame, an error (`error`).
struct CanRxFrame {
  CanFrame frame;
  CanErrorInfo error;     ///< valid on kErrorFrame only
  std::int64_t t_ns = 0;  ///< receive time, CLOCK_MONOTONIC [ns]
};

/// Counters of one endpoint (monotonic since construction).
struct CanBusCounters {
  std::uint64_t rx_frames = 0;            ///< data frames received (kOk)
  std::uint64_t tx_frames = 0;            ///< data frames sent (kOk)
  std::uint64_t error_frames = 0;         ///< error frames received
  std::uint64_t bus_off_events = 0;       ///< error frames with CAN_ERR_BUSOFF
  std::uint64_t controller_warnings = 0;  ///< error frames reporting warning or passive level
  std::uint64_t rx_overflows = 0;         ///< error frames reporting a controller RX/TX overflow
  std::uint64_t tx_would_block = 0;       ///< sends refused because the queue was full
  std::uint64_t dropped = 0;              ///< kDropped frames, plus frames the kernel dropped on
                                          ///< this socket's full receive queue (SO_RXQ_OVFL)
  std::uint64_t filtered = 0;             ///< frames rejected by the emulated filter (test transport)
  std::uint64_t io_errors = 0;            ///< kError results
};

/// linux can_frame -> CanFrame (data frames) or CanErrorInfo (CAN_ERR_FLAG). Standard data frames
/// with len <= 8 give kOk; error frames kErrorFrame; extended, remote or over-long frames kDropped.
/// `out.t_ns` is left alone. The one conversion both transports use.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] CanIoStatus classify_linux_frame(const ::can_frame& in, CanRxFrame& out) noexcept;

/// CanFrame -> linux can_frame (standard id, no flags, len = dlc, unused bytes zero).
/// @return false (and `out` untouched) if id > 0x7FF or dlc > 8. @note Real-time safe.
[[nodiscard]] bool to_linux_frame(const CanFrame& in, ::can_frame& out) noexcept;

/// An exact-id filter for a standard data frame id: mask CAN_SFF_MASK | CAN_EFF_FLAG |
/// CAN_RTR_FLAG, so extended and remote frames with the same 11 bits do not pass.
/// @return true if `can_id` (a raw linux can_id, flags included) passes the filter for `id`.
[[nodiscard]] bool can_exact_filter_matches(std::uint32_t id, std::uint32_t can_id) noexcept;

/// Most ids a receive filter takes (SocketCAN takes more; the emulated filter is fixed-size).
inline constexpr std::size_t kCanMaxFilterIds = 16;

/// One endpoint on a CAN bus. send() and receive() are non-virtual: they validate, convert,
/// classify and count, and call the transport's write_frame() / read_frame() once each.
/// One thread per endpoint (counters are plain integers).
class CanBus {
 public:
  virtual ~CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;

  /// Queues one standard data frame. Never blocks: a full queue gives kWouldBlock.
  /// @note Real-time safe: one non-blocking system call, no allocation, no locks, no throw.
  [[nodiscard]] CanIoStatus send(const CanFrame& f) noexcept;
  /// Takes the oldest received frame, if any. Never blocks: kNoData when the queue is empty.
  /// Call it in a bounded loop until kNoData (kDropped and kErrorFrame: call again).
  /// @note Real-time safe: one non-blocking system call, no allocation, no locks, no throw.
  [[nodiscard]] CanIoStatus receive(CanRxFrame& out) noexcept;

  /// Blocks until a frame (or an error frame) is readable or `timeout` passes. Start-up, tools and
  /// simulator threads only, never on the cycle. @return true if readable.
  [[nodiscard]] virtual bool wait_readable(std::chrono::nanoseconds timeout) noexcept = 0;
  /// Receive only data frames with these exact standard ids (error frames always pass; empty:
  /// every data frame). Start-up only. @throws std::invalid_argument (more than kCanMaxFilterIds
  /// ids, or an id > 0x7FF), std::runtime_error (setsockopt failed).
  virtual void set_receive_filter(std::span<const std::uint32_t> ids) = 0;
  /// For messages: the interface name ("can0") or the transport ("seqpacket").
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  [[nodiscard]] const CanBusCounters& counters() const noexcept { return counters_; }
  /// errno of the last kError (0 if none).
  [[nodiscard]] int last_errno() const noexcept { return last_errno_; }

 protected:
  CanBus() = default;

  enum class RawIo : std::uint8_t {
    kOk = 0,
    kWouldBlock,  ///< nothing to read / the queue is full
    kFiltered,    ///< read: a frame was consumed and rejected by an emulated filter
    kTruncated,   ///< read: a datagram of the wrong size was consumed
    kError,       ///< last_errno_ set
  };
  /// One non-blocking write of one frame. @note Must be real-time safe.
  [[nodiscard]] virtual RawIo write_frame(const ::can_frame& f) noexcept = 0;
  /// One non-blocking read of one frame; `t_ns` its receive time, CLOCK_MONOTONIC.
  /// @note Must be real-time safe.
  [[nodiscard]] virtual RawIo read_frame(::can_frame& f, std::int64_t& t_ns) noexcept = 0;

  CanBusCounters counters_;
  int last_errno_ = 0;
};

/// The ids an ATI NETCANOEM driver for sensor `base` receives: the answers 0x0..0x5, 0x7, 0xF.
[[nodiscard]] std::array<std::uint32_t, 8> ati_can_answer_ids(std::uint8_t base) noexcept;

/// CLOCK_MONOTONIC [ns]. @note Real-time safe (vDSO).
[[nodiscard]] std::int64_t can_monotonic_ns() noexcept;

}  // namespace dualarm::drivers

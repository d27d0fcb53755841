#include <dualarm/drivers/can_bus.hpp>

#include <linux/can.h>
#include <linux/can/error.h>
#include <time.h>

#include <cstring>

namespace dualarm::drivers {

namespace {
constexpr std::uint32_t kExactMask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
}  // namespace

CanIoStatus classify_linux_frame(const ::can_frame& in, CanRxFrame& out) noexcept {
  if ((in.can_id & CAN_ERR_FLAG) != 0U) {
    CanErrorInfo e;
    e.error_class = in.can_id & CAN_ERR_MASK;
    auto has = [&e](std::uint32_t bit) { return (e.error_class & bit) != 0U; };
    e.tx_timeout = has(CAN_ERR_TX_TIMEOUT);
    e.lost_arbitration = has(CAN_ERR_LOSTARB);
    e.protocol_violation = has(CAN_ERR_PROT);
    e.transceiver = has(CAN_ERR_TRX);
    e.no_ack = has(CAN_ERR_ACK);
    e.bus_off = has(CAN_ERR_BUSOFF);
    e.bus_error = has(CAN_ERR_BUSERROR);
    e.restarted = has(CAN_ERR_RESTARTED);
    if (has(CAN_ERR_CRTL)) {
      const std::uint8_t c = in.data[1];
      e.controller_bits = c;
      e.rx_overflow = (c & CAN_ERR_CRTL_RX_OVERFLOW) != 0;
      e.tx_overflow = (c & CAN_ERR_CRTL_TX_OVERFLOW) != 0;
      e.error_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
      e.error_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
      e.back_to_active = (c & CAN_ERR_CRTL_ACTIVE) != 0;
    }
    if (has(CAN_ERR_CNT)) {
      e.tx_error_count = in.data[6];
      e.rx_error_count = in.data[7];
    }
    out.error = e;
    return CanIoStatus::kErrorFrame;
  }
  if ((in.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0U) return CanIoStatus::kDropped;
  if (in.len > CAN_MAX_DLEN) return CanIoStatus::kDropped;
  out.frame.id = in.can_id & CAN_SFF_MASK;
  out.frame.dlc = in.len;
  out.frame.data = {};
  std::memcpy(out.frame.data.data(), in.data, in.len);
  return CanIoStatus::kOk;
}

bool to_linux_frame(const CanFrame& in, ::can_frame& out) noexcept {
  if (in.id > CAN_SFF_MASK || in.dlc > CAN_MAX_DLEN) return false;
  out = ::can_frame{};
  out.can_id = in.id;
  out.len = in.dlc;
  std::memcpy(out.data, in.data.data(), in.dlc);
  return true;
}

bool can_exact_filter_matches(std::uint32_t id, std::uint32_t can_id) noexcept {
  return (can_id & kExactMask) == (id & kExactMask);
}

CanIoStatus CanBus::send(const CanFrame& f) noexcept {
  ::can_frame raw;
  if (!to_linux_frame(f, raw)) return CanIoStatus::kRejected;
  switch (write_frame(raw)) {
    case RawIo::kOk: ++counters_.tx_frames; return CanIoStatus::kOk;
    case RawIo::kWouldBlock: ++counters_.tx_would_block; return CanIoStatus::kWouldBlock;
    case RawIo::kFiltered:
    case RawIo::kTruncated:
    case RawIo::kError: break;
  }
  ++counters_.io_errors;
  return CanIoStatus::kError;
}

CanIoStatus CanBus::receive(CanRxFrame& out) noexcept {
  ::can_frame raw;
  std::int64_t t_ns = 0;
  switch (read_frame(raw, t_ns)) {
    case RawIo::kOk: break;
    case RawIo::kWouldBlock: return CanIoStatus::kNoData;
    case RawIo::kFiltered: ++counters_.filtered; return CanIoStatus::kDropped;
    case RawIo::kTruncated: ++counters_.dropped; return CanIoStatus::kDropped;
    case RawIo::kError: ++counters_.io_errors; return CanIoStatus::kError;
  }
  const CanIoStatus s = classify_linux_frame(raw, out);
  out.t_ns = t_ns;
  switch (s) {
    case CanIoStatus::kOk: ++counters_.rx_frames; break;
    case CanIoStatus::kErrorFrame:
      ++counters_.error_frames;
      if (out.error.bus_off) ++counters_.bus_off_events;
      if (out.error.error_warning || out.error.error_passive) ++counters_.controller_warnings;
      if (out.error.rx_overflow || out.error.tx_overflow) ++counters_.rx_overflows;
      break;
    default: ++counters_.dropped; break;
  }
  return s;
}

std::array<std::uint32_t, 8> ati_can_answer_ids(std::uint8_t base) noexcept {
  using Op = AtiCanOpcode;
  return {ati_can_id(base, Op::kReadSg),
          ati_can_id(base, Op::kReadSgSecond),
          ati_can_id(base, Op::kReadMatrix),
          ati_can_id(base, Op::kMatrixColumns23),
          ati_can_id(base, Op::kMatrixColumns45),
          ati_can_id(base, Op::kReadSerial),
          ati_can_id(base, Op::kReadCountsPerUnit),
          ati_can_id(base, Op::kReadFirmware)};
}

std::int64_t can_monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace dualarm::drivers

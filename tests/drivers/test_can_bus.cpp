// The CAN-bus seam: linux can_frame conversion, error-frame classification, the exact-id filter
// and the in-process seqpacket transport (the classification path the SocketCAN transport shares).
#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/seqpacket_can_bus.hpp>

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <stdexcept>

namespace dualarm::drivers {
namespace {

can_frame linux_frame(std::uint32_t can_id, std::uint8_t len, std::array<std::uint8_t, 8> data = {}) {
  can_frame f{};
  f.can_id = can_id;
  f.len = len;
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = data[i];
  return f;
}

TEST(CanFrameConversion, RoundTripsStandardDataFrames) {
  const CanFrame in{0x201, 6, {1, 2, 3, 4, 5, 6, 0xAA, 0xBB}};
  can_frame raw{};
  ASSERT_TRUE(to_linux_frame(in, raw));
  EXPECT_EQ(raw.can_id, 0x201U) << "no flags on a standard data frame";
  EXPECT_EQ(raw.len, 6);
  EXPECT_EQ(raw.data[5], 6);
  EXPECT_EQ(raw.data[6], 0) << "bytes beyond dlc are zero";
  CanRxFrame out;
  ASSERT_EQ(classify_linux_frame(raw, out), CanIoStatus::kOk);
  EXPECT_EQ(out.frame.id, 0x201U);
  EXPECT_EQ(out.frame.dlc, 6);
  EXPECT_EQ(out.frame.data, (std::array<std::uint8_t, 8>{1, 2, 3, 4, 5, 6, 0, 0}));
  // Limits.
  ASSERT_TRUE(to_linux_frame(CanFrame{0x7FF, 8, {}}, raw));
  can_frame untouched = linux_frame(0x123, 1);
  EXPECT_FALSE(to_linux_frame(CanFrame{0x800, 0, {}}, untouched));
  EXPECT_FALSE(to_linux_frame(CanFrame{0x100, 9, {}}, untouched));
  EXPECT_EQ(untouched.can_id, 0x123U);
}

TEST(CanFrameConversion, ExtendedRemoteAndOverlongFramesAreDropped) {
  CanRxFrame out;
  EXPECT_EQ(classify_linux_frame(linux_frame(CAN_EFF_FLAG | 0x201, 8), out), CanIoStatus::kDropped);
  EXPECT_EQ(classify_linux_frame(linux_frame(CAN_RTR_FLAG | 0x201, 0), out), CanIoStatus::kDropped);
  EXPECT_EQ(classify_linux_frame(linux_frame(0x201, 9), out), CanIoStatus::kDropped);
}

TEST(CanErrorClassification, DecodesTheLinuxErrorClasses) {
  CanRxFrame out;
  ASSERT_EQ(classify_linux_frame(linux_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC), out),
            CanIoStatus::kErrorFrame);
  EXPECT_TRUE(out.error.bus_off);
  EXPECT_FALSE(out.error.error_passive);
  EXPECT_EQ(out.error.error_class, CAN_ERR_BUSOFF);

  ASSERT_EQ(
      classify_linux_frame(linux_frame(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_DLC,
                                       {0, CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_WARNING, 0, 0, 0, 0, 130, 97}),
                           out),
      CanIoStatus::kErrorFrame);
  EXPECT_FALSE(out.error.bus_off);
  EXPECT_TRUE(out.error.error_passive);
  EXPECT_TRUE(out.error.error_warning);
  EXPECT_FALSE(out.error.rx_overflow);
  EXPECT_EQ(out.error.tx_error_count, 130);
  EXPECT_EQ(out.error.rx_error_count, 97);

  ASSERT_EQ(
      classify_linux_frame(linux_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_DLC, {0, CAN_ERR_CRTL_RX_OVERFLOW}), out),
      CanIoStatus::kErrorFrame);
  EXPECT_TRUE(out.error.rx_overflow);
  EXPECT_FALSE(out.error.error_warning);
  EXPECT_EQ(out.error.tx_error_count, 0) << "no CAN_ERR_CNT: counters not read";

  ASSERT_EQ(
      classify_linux_frame(linux_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED | CAN_ERR_ACK | CAN_ERR_TX_TIMEOUT, 8), out),
      CanIoStatus::kErrorFrame);
  EXPECT_TRUE(out.error.restarted);
  EXPECT_TRUE(out.error.no_ack);
  EXPECT_TRUE(out.error.tx_timeout);
  EXPECT_FALSE(out.error.bus_off);
  // Controller bits without the CRTL class are not read.
  ASSERT_EQ(classify_linux_frame(linux_frame(CAN_ERR_FLAG | CAN_ERR_PROT, 8, {0, CAN_ERR_CRTL_TX_PASSIVE}), out),
            CanIoStatus::kErrorFrame);
  EXPECT_TRUE(out.error.protocol_violation);
  EXPECT_FALSE(out.error.error_passive);
}

TEST(CanExactFilter, MatchesOnlyTheStandardDataFrameWithThatId) {
  EXPECT_TRUE(can_exact_filter_matches(0x200, 0x200));
  EXPECT_FALSE(can_exact_filter_matches(0x200, 0x201));
  EXPECT_FALSE(can_exact_filter_matches(0x200, CAN_EFF_FLAG | 0x200));
  EXPECT_FALSE(can_exact_filter_matches(0x200, CAN_RTR_FLAG | 0x200));
  const auto ids = ati_can_answer_ids(0x20);
  EXPECT_EQ(ids, (std::array<std::uint32_t, 8>{0x200, 0x201, 0x202, 0x203, 0x204, 0x205, 0x207, 0x20F}));
}

TEST(SeqpacketCanBus, CarriesFramesBothWaysWithoutBlocking) {
  auto pair = make_seqpacket_can_pair();
  CanRxFrame rx;
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kNoData);
  EXPECT_FALSE(pair.host->wait_readable(std::chrono::milliseconds(1)));
  const std::int64_t t0 = can_monotonic_ns();
  ASSERT_EQ(pair.device->send(CanFrame{0x200, 8, {9, 8, 7, 6, 5, 4, 3, 2}}), CanIoStatus::kOk);
  ASSERT_EQ(pair.host->send(CanFrame{0x205, 0, {}}), CanIoStatus::kOk);
  EXPECT_TRUE(pair.host->wait_readable(std::chrono::milliseconds(100)));
  ASSERT_EQ(pair.host->receive(rx), CanIoStatus::kOk);
  const std::int64_t t1 = can_monotonic_ns();
  EXPECT_EQ(rx.frame.id, 0x200U);
  EXPECT_EQ(rx.frame.dlc, 8);
  EXPECT_EQ(rx.frame.data[7], 2);
  EXPECT_GE(rx.t_ns, t0);
  EXPECT_LE(rx.t_ns, t1);
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kNoData) << "no local loopback of our own frame";
  ASSERT_EQ(pair.device->receive(rx), CanIoStatus::kOk);
  EXPECT_EQ(rx.frame.id, 0x205U);
  EXPECT_EQ(rx.frame.dlc, 0);
  EXPECT_EQ(pair.host->counters().tx_frames, 1u);
  EXPECT_EQ(pair.host->counters().rx_frames, 1u);
  EXPECT_EQ(pair.host->send(CanFrame{0x800, 0, {}}), CanIoStatus::kRejected);
  EXPECT_EQ(pair.host->counters().tx_frames, 1u);
}

TEST(SeqpacketCanBus, EmulatesTheExactIdFilter) {
  auto pair = make_seqpacket_can_pair();
  const std::array<std::uint32_t, 2> ids{0x200, 0x201};
  pair.host->set_receive_filter(ids);
  ASSERT_EQ(pair.device->send(CanFrame{0x202, 0, {}}), CanIoStatus::kOk);
  ASSERT_EQ(pair.device->inject(linux_frame(CAN_EFF_FLAG | 0x200, 8)), CanIoStatus::kOk);
  ASSERT_EQ(pair.device->inject(linux_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8)), CanIoStatus::kOk);
  ASSERT_EQ(pair.device->send(CanFrame{0x201, 6, {}}), CanIoStatus::kOk);
  CanRxFrame rx;
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kDropped);
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kDropped);
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kErrorFrame) << "error frames pass the filter";
  EXPECT_TRUE(rx.error.bus_off);
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kOk);
  EXPECT_EQ(rx.frame.id, 0x201U);
  EXPECT_EQ(pair.host->counters().filtered, 2u);
  EXPECT_EQ(pair.host->counters().error_frames, 1u);
  EXPECT_EQ(pair.host->counters().bus_off_events, 1u);
  EXPECT_EQ(pair.host->counters().rx_frames, 1u);
  std::array<std::uint32_t, kCanMaxFilterIds + 1> too_many{};
  EXPECT_THROW(pair.host->set_receive_filter(too_many), std::invalid_argument);
  const std::array<std::uint32_t, 1> bad{0x800};
  EXPECT_THROW(pair.host->set_receive_filter(bad), std::invalid_argument);
  // Empty: everything passes again.
  pair.host->set_receive_filter({});
  ASSERT_EQ(pair.device->send(CanFrame{0x7FF, 0, {}}), CanIoStatus::kOk);
  EXPECT_EQ(pair.host->receive(rx), CanIoStatus::kOk);
}

TEST(SeqpacketCanBus, FullQueueWouldBlockAndPeerCloseIsAnError) {
  auto pair = make_seqpacket_can_pair();
  int sent = 0;
  CanIoStatus s = CanIoStatus::kOk;
  for (; sent < 100000; ++sent) {
    s = pair.host->send(CanFrame{0x200, 0, {}});
    if (s != CanIoStatus::kOk) break;
  }
  EXPECT_EQ(s, CanIoStatus::kWouldBlock);
  EXPECT_GT(sent, 10);
  EXPECT_EQ(pair.host->counters().tx_would_block, 1u);
  // A datagram of the wrong size is consumed and dropped.
  auto other = make_seqpacket_can_pair();
  const std::uint8_t junk[3] = {1, 2, 3};
  ASSERT_EQ(::send(other.device->fd(), junk, sizeof junk, 0), 3);
  CanRxFrame rx;
  EXPECT_EQ(other.host->receive(rx), CanIoStatus::kDropped);
  EXPECT_EQ(other.host->counters().dropped, 1u);
  EXPECT_EQ(other.host->receive(rx), CanIoStatus::kNoData);
  other.device.reset();
  EXPECT_EQ(other.host->receive(rx), CanIoStatus::kError);
  EXPECT_EQ(other.host->counters().io_errors, 1u);
  EXPECT_EQ(other.host->send(CanFrame{0x200, 0, {}}), CanIoStatus::kError);
}

}  // namespace
}  // namespace dualarm::drivers

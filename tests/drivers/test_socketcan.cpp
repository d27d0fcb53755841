// The SocketCAN transport. Where the kernel has no AF_CAN, the constructor's message is checked
// and the bus test is skipped with the reason; where AF_CAN exists but there is no vcan0, it is
// skipped with how to create one; else it runs over vcan0 (two sockets: filters, loopback between
// sockets, timestamps).
#include <dualarm/drivers/socketcan_bus.hpp>

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>

namespace dualarm::drivers {
namespace {

// errno of socket(PF_CAN, SOCK_RAW, CAN_RAW), 0 if it works.
int af_can_errno() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return errno;
  ::close(fd);
  return 0;
}

TEST(SocketCanBus, ExplainsAMissingAfCan) {
  const int e = af_can_errno();
  if (e != EAFNOSUPPORT) GTEST_SKIP() << "AF_CAN is available here (socket errno " << e << "): nothing to explain";
  try {
    const SocketCanBus bus(SocketCanOptions{"vcan0", 0, 0}, {});
    FAIL() << "construction must throw without AF_CAN";
  } catch (const std::runtime_error& ex) {
    const std::string msg = ex.what();
    EXPECT_NE(msg.find("this kernel has no AF_CAN"), std::string::npos) << msg;
    EXPECT_NE(msg.find("modprobe can can-raw"), std::string::npos) << msg;
    EXPECT_NE(msg.find("vcan0"), std::string::npos) << msg;
  }
}

TEST(SocketCanBus, NamesAMissingInterface) {
  if (const int e = af_can_errno(); e != 0)
    GTEST_SKIP() << "AF_CAN not supported by this kernel (socket(PF_CAN, SOCK_RAW, CAN_RAW): " << std::strerror(e)
                 << "); load it with `modprobe can can-raw`";
  try {
    const SocketCanBus bus(SocketCanOptions{"nocan7", 0, 0}, {});
    FAIL() << "construction must throw";
  } catch (const std::runtime_error& ex) {
    EXPECT_NE(std::string(ex.what()).find("nocan7"), std::string::npos) << ex.what();
    EXPECT_NE(std::string(ex.what()).find("no such network interface"), std::string::npos) << ex.what();
  }
}

TEST(SocketCanBus, FiltersTimestampsAndCarriesFramesOverVcan0) {
  if (const int e = af_can_errno(); e != 0)
    GTEST_SKIP() << "AF_CAN not supported by this kernel (socket(PF_CAN, SOCK_RAW, CAN_RAW): " << std::strerror(e)
                 << "); load it with `modprobe can can-raw`";
  if (::if_nametoindex("vcan0") == 0)
    GTEST_SKIP() << "no vcan0 interface (modprobe vcan; ip link add dev vcan0 type vcan; ip link set up vcan0)";
  const std::array<std::uint32_t, 2> ids{0x200, 0x201};
  SocketCanBus rx_bus(SocketCanOptions{"vcan0", 0, 0}, ids);
  SocketCanBus tx_bus(SocketCanOptions{"vcan0", 0, 0}, {});
  CanRxFrame rx;
  while (rx_bus.receive(rx) != CanIoStatus::kNoData) {
  }  // whatever else is on vcan0
  EXPECT_EQ(rx_bus.name(), "vcan0");
  const std::int64_t t0 = can_monotonic_ns();
  ASSERT_EQ(tx_bus.send(CanFrame{0x202, 8, {}}), CanIoStatus::kOk);  // filtered out
  ASSERT_EQ(tx_bus.send(CanFrame{0x201, 6, {1, 2, 3, 4, 5, 6}}), CanIoStatus::kOk);
  ASSERT_TRUE(rx_bus.wait_readable(std::chrono::milliseconds(500)));
  ASSERT_EQ(rx_bus.receive(rx), CanIoStatus::kOk);
  const std::int64_t t1 = can_monotonic_ns();
  EXPECT_EQ(rx.frame.id, 0x201U);
  EXPECT_EQ(rx.frame.dlc, 6);
  EXPECT_EQ(rx.frame.data[5], 6);
  // The kernel timestamp, moved to CLOCK_MONOTONIC, lies between send and receive (1 ms slack for
  // the clock-offset conversion).
  EXPECT_GE(rx.t_ns, t0 - 1'000'000);
  EXPECT_LE(rx.t_ns, t1 + 1'000'000);
  EXPECT_EQ(rx_bus.receive(rx), CanIoStatus::kNoData) << "0x202 does not pass the exact-id filter";
  EXPECT_EQ(tx_bus.receive(rx), CanIoStatus::kNoData) << "a socket does not receive its own frames";
  EXPECT_EQ(rx_bus.counters().rx_frames, 1u);
  EXPECT_EQ(tx_bus.counters().tx_frames, 2u);
}

}  // namespace
}  // namespace dualarm::drivers

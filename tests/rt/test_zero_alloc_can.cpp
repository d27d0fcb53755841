// The CAN F/T path is real-time safe: thousands of cycles of the ATI CAN driver (AtiCanFtPort::
// read: drain, assemble, convert, poll) against the simulated node (AtiCanSensorServer::service,
// fed by the FtSensorModel), over the seqpacket CAN pair, make no heap allocation, no free and
// take no mutex on the test thread; nor do the fault paths (lost second frames, orphans, wrong
// dlc, status errors, bus-off and controller error frames, stale, saturation, a host bias).
// STYLE.md sec. 4; the interposer is tests/rt/alloc_interposer.cpp.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/drivers/ati_can_port.hpp>
#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/seqpacket_can_bus.hpp>
#include <dualarm/hostsim/ati_can_server.hpp>
#include <dualarm/hostsim/ft_sensor.hpp>

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

namespace dualarm::rt_test {
namespace {

TEST(ZeroAllocCan, DriverAndSimulatedNodeCyclesAllocateNothing) {
  auto pair = drivers::make_seqpacket_can_pair();
  pair.host->set_receive_filter(drivers::ati_can_answer_ids(drivers::kAtiCanDefaultBase));
  hostsim::AtiCanSensorServer server(*pair.device, hostsim::make_ati_can_server_params(5));
  drivers::AtiCanPortOptions po;
  po.startup_timeout = std::chrono::milliseconds(50);
  drivers::AtiCanFtPort port(*pair.host, po);
  {
    std::atomic<bool> stop{false};
    std::thread node([&] {
      while (!stop.load()) {
        (void)pair.device->wait_readable(std::chrono::milliseconds(1));
        (void)server.service(control::Vector6d::Zero());
      }
    });
    port.start();
    stop = true;
    node.join();
  }
  hostsim::FtSensorModel sensor(hostsim::FtSensorParams{});
  const control::Transform X_BS{control::Matrix3d::Identity(), control::Vector3d(0.5, 0.2, 0.8)};

  can_frame bus_off{};
  bus_off.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  bus_off.len = CAN_ERR_DLC;
  can_frame restarted = bus_off;
  restarted.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  can_frame warning = bus_off;
  warning.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  warning.data[1] = CAN_ERR_CRTL_TX_WARNING;

  constexpr int kCycles = 12000;
  control::FtMeasurement m;
  std::uint64_t ok = 0, lost = 0, errors = 0;
  auto& faults = server.faults();
  reset_first_event();
  ScopedAllocationTracking tracking;
  for (int k = 0; k < kCycles; ++k) {
    const int phase = (k / 500) % 12;
    faults = hostsim::AtiCanServerFaults{};
    switch (phase) {
      case 1: faults.drop_second_frame = true; break;
      case 2: faults.drop_first_frame = true; break;
      case 3: faults.wrong_dlc = true; break;
      case 4: faults.extra_status_bits = drivers::kAtiCanAnyError | drivers::kAtiCanTemperatureTooHigh; break;
      case 5: faults.silent = true; break;
      case 6: faults.saturate_gauge = k % 6; break;
      default: break;
    }
    if (k % 500 == 100) port.request_bias(50);
    if (k % 1000 == 250) (void)pair.device->inject(bus_off);
    if (k % 1000 == 260) (void)pair.device->inject(restarted);
    if (k % 700 == 3) (void)pair.device->inject(warning);
    // A slowly varying load on the pad through the sensor model (noise, quantisation, hold).
    const double s = 0.001 * k;
    control::Vector6d w_pad_B;
    w_pad_B << 0.01 * s, 0.0, 0.02, 10.0 * std::sin(s), 5.0, -20.0 - 10.0 * std::cos(s);
    sensor.update(w_pad_B, X_BS, static_cast<std::int64_t>(k) * 2'000'000);
    switch (port.read(m)) {
      case control::LinkStatus::kOk: ++ok; break;
      case control::LinkStatus::kLost: ++lost; break;
      case control::LinkStatus::kError: ++errors; break;
      default: break;
    }
    (void)server.service(sensor.latest().wrench_S);
  }
  const AllocationCounts c = tracking.stop();
  EXPECT_TRUE(c.clean()) << counts_text(c);
  if (!c.clean()) print_first_event(stderr);

  // The cycles really ran through every path.
  EXPECT_GT(ok, 5000u);
  EXPECT_GT(lost, 100u);
  EXPECT_GT(errors, 5u);
  EXPECT_GT(port.counters().out_of_order, 100u);
  EXPECT_GT(port.counters().malformed, 100u);
  EXPECT_GT(port.can_counters().incomplete, 100u);
  EXPECT_GT(port.can_counters().status_errors, 100u);
  EXPECT_GT(port.can_counters().saturated_samples, 100u);
  EXPECT_GE(port.can_counters().bus_off_events, 10u);
  EXPECT_GE(port.can_counters().controller_warnings, 10u);
  EXPECT_GT(server.counters().sg_answers, 10000u);
  EXPECT_EQ(port.counters().transport_errors, 0u);
}

}  // namespace
}  // namespace dualarm::rt_test

// The drivers end to end against hostsim's wire servers, single-threaded and in lockstep (the test
// is both the controller and the simulator's clock): every tick the link writes, the bridge takes
// the command and moves the plant, the link reads the state. Each wire fault is injected by the
// server's pipe and must be detected and handled by the driver.
#include <dualarm/control/robot_model.hpp>
#include <dualarm/drivers/hsc_link.hpp>
#include <dualarm/drivers/rdt_port.hpp>
#include <dualarm/hostsim/hsc_bridge.hpp>
#include <dualarm/hostsim/rdt_server.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <gtest/gtest.h>

#include <poll.h>

#include <atomic>
#include <thread>

namespace dualarm {
namespace {

using control::LinkStatus;
using control::Vector15d;
using drivers::UdpEndpoint;

constexpr UdpEndpoint kAnyServers{0x7F000001U, 0};

const control::DualArmModel& servers_model() {
  static const control::DualArmModel m(control::sda10_params());
  return m;
}

void pause_ms(int ms) { (void)::poll(nullptr, 0, ms); }

struct ServerRig {
  hostsim::SimulatedRobot robot{servers_model(), hostsim::PlantParams{}, servers_model().q_home()};
  hostsim::HscBridge bridge{robot, hostsim::HscBridgeConfig{}};
  drivers::HscRobotLink link{drivers::HscLinkConfig{kAnyServers, bridge.endpoint(), {}, 64}};

  // One period: the controller writes (or not), the robot ticks, the controller reads.
  LinkStatus cycle(const Vector15d* dq, control::JointMeasurement& m) {
    if (dq != nullptr) {
      EXPECT_NE(link.write(*dq), LinkStatus::kRejected);
      (void)bridge.wait_readable(20);
    }
    bridge.tick();
    pause_ms(1);
    return link.read(m);
  }
  void connect() {
    // connect() needs the robot to answer while it waits: tick the bridge from a helper thread.
    std::atomic<bool> done{false};
    std::thread t([&] {
      while (!done) {
        bridge.tick();
        pause_ms(2);
      }
    });
    link.connect(2.0);
    done = true;
    t.join();
  }
};

TEST(WireHsc, IncrementsReachThePlantExactlyOnceAndInOrder) {
  ServerRig r;
  r.connect();
  control::JointMeasurement m;
  ASSERT_EQ(r.link.read(m), LinkStatus::kOk);  // the state connect() got
  const Vector15d q0 = r.robot.q_commanded();
  Vector15d sum = Vector15d::Zero();
  int ok = 0;
  for (int k = 0; k < 200; ++k) {
    Vector15d dq = Vector15d::Zero();
    dq[1 + (k % 14)] = 1e-4 * (1 + k % 3);
    sum += dq;
    if (r.cycle(&dq, m) == LinkStatus::kOk) ++ok;
  }
  EXPECT_GE(ok, 190);
  // The bridge queues (FIFO) so nothing is lost or applied twice; drain it.
  for (int k = 0; k < 8; ++k) (void)r.cycle(nullptr, m);
  EXPECT_LT((r.robot.q_commanded() - q0 - sum).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(r.bridge.counters().applied, 200u);
  EXPECT_EQ(r.link.counters().foreign + r.link.counters().malformed, 0u);
  EXPECT_EQ(r.link.last_state().echoed_sequence + 1, r.link.counters().sent);
  EXPECT_GT(r.link.round_trip().count, 100u);
  EXPECT_GT(r.link.round_trip().min_us, 0.0);
}

TEST(WireHsc, KeepAlivesNeverMoveTheRobot) {
  ServerRig r;
  r.connect();
  control::JointMeasurement m;
  const Vector15d q0 = r.robot.q_commanded();
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(r.link.send_keepalive(), LinkStatus::kOk);
    (void)r.bridge.wait_readable(20);
    r.bridge.tick();
  }
  EXPECT_EQ(r.robot.q_commanded(), q0);
  EXPECT_GE(r.bridge.counters().keepalives, 50u);
  EXPECT_EQ(r.bridge.counters().applied, 0u);
  pause_ms(2);
  ASSERT_EQ(r.link.read(m), LinkStatus::kOk);
  EXPECT_EQ(r.link.last_state().applied_dq_rad, (std::array<double, 15>{}));
}

TEST(WireHsc, BridgeHoldsAfterKMissedCommandsUntilANewSession) {
  ServerRig r;
  r.connect();
  control::JointMeasurement m;
  const Vector15d dq = Vector15d::Constant(1e-5);
  for (int k = 0; k < 5; ++k) (void)r.cycle(&dq, m);
  for (int k = 0; k < 25; ++k) r.bridge.tick();  // the controller went silent for 50 ms
  EXPECT_NE(r.bridge.status() & drivers::kHscStatusCommandTimeout, 0u);
  EXPECT_EQ(r.bridge.counters().timeouts, 1u);
  const Vector15d q_held = r.robot.q_commanded();
  for (int k = 0; k < 5; ++k) (void)r.cycle(&dq, m);  // late commands of the old session: ignored
  EXPECT_EQ(r.robot.q_commanded(), q_held);
  ASSERT_EQ(r.link.send_keepalive(true), LinkStatus::kOk);  // a new session
  (void)r.bridge.wait_readable(20);
  r.bridge.tick();
  EXPECT_EQ(r.bridge.status() & drivers::kHscStatusCommandTimeout, 0u);
}

TEST(WireHsc, SpoofedCommandsAreIgnored) {
  ServerRig r;
  r.connect();
  drivers::UdpSocket attacker(kAnyServers);
  drivers::HscCommand c;
  c.sequence = static_cast<std::uint32_t>(r.link.counters().sent);  // even the right sequence
  c.flags = drivers::kHscFlagMotion;
  c.dq_rad.fill(0.01);
  std::array<std::uint8_t, drivers::kHscCommandSize> b{};
  ASSERT_EQ(drivers::encode_command(c, b), drivers::HscStatus::kOk);
  const Vector15d q0 = r.robot.q_commanded();
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(attacker.send_to(b, r.bridge.endpoint()), drivers::UdpIo::kOk);
    (void)r.bridge.wait_readable(20);
    r.bridge.tick();
  }
  EXPECT_EQ(r.robot.q_commanded(), q0);
  EXPECT_EQ(r.bridge.counters().foreign, 10u);
}

// Each fault on the robot -> controller path: run 300 cycles with it and check the link's account.
struct FaultCase {
  const char* name;
  hostsim::WireFaultConfig fault;
};

class WireHscFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(WireHscFault, IsDetectedAndHandled) {
  const FaultCase& fc = GetParam();
  ServerRig r;
  r.connect();
  control::JointMeasurement m;
  ASSERT_EQ(r.link.read(m), LinkStatus::kOk);
  r.bridge.outbound().set_config(fc.fault);
  const Vector15d dq = Vector15d::Constant(1e-6);
  int ok = 0, lost = 0;
  for (int k = 0; k < 300; ++k) {
    const LinkStatus st = r.cycle(&dq, m);
    ok += st == LinkStatus::kOk;
    lost += st == LinkStatus::kLost;
    if (st == LinkStatus::kOk) {
      // Whatever was used is a true state of the plant (a measurement at some tick), never garbage.
      EXPECT_TRUE(m.q_rad.allFinite());
      EXPECT_LT((m.q_rad - r.robot.q_true()).cwiseAbs().maxCoeff(), 1e-3);
    }
  }
  const auto& c = r.link.counters();
  const std::string name = fc.name;
  if (name == "loss") {
    EXPECT_GT(c.lost, 20u);
    EXPECT_GT(ok, 150);
    EXPECT_EQ(lost, 0);
  } else if (name == "duplicate") {
    EXPECT_GT(c.duplicates, 20u);
    EXPECT_EQ(c.accepted, static_cast<std::uint64_t>(ok) + 1);  // + the connect() state
  } else if (name == "reorder") {
    EXPECT_GT(c.old, 10u);
    EXPECT_EQ(lost, 0);
  } else if (name == "corrupt") {
    EXPECT_GT(c.malformed, 20u);
    EXPECT_GT(c.by_code[static_cast<std::size_t>(drivers::HscStatus::kBadChecksum)] +
                  c.by_code[static_cast<std::size_t>(drivers::HscStatus::kBadMagic)] +
                  c.by_code[static_cast<std::size_t>(drivers::HscStatus::kBadVersion)] +
                  c.by_code[static_cast<std::size_t>(drivers::HscStatus::kBadType)] +
                  c.by_code[static_cast<std::size_t>(drivers::HscStatus::kBadLength)],
              20u);
  } else if (name == "delay") {
    EXPECT_GT(ok, 250);                                   // everything arrives, 15 ticks late
    EXPECT_GT(r.link.round_trip().last_us, 14 * 1000.0);  // 15 ticks of >= 1 ms each in this loop
  } else if (name == "spoof") {
    EXPECT_GE(c.foreign, 290u);
    EXPECT_GT(ok, 290);
  } else if (name == "stop") {
    EXPECT_GT(lost, 250);  // declared after K = 20 cycles, then latched
    EXPECT_LE(ok, 1);
  }
}

hostsim::WireFaultConfig fault(double loss, double dup, double reorder, double corrupt, int delay, bool spoof,
                               bool stop) {
  hostsim::WireFaultConfig f;
  f.loss = loss;
  f.duplicate = dup;
  f.reorder = reorder;
  f.corrupt = corrupt;
  f.delay_ticks = delay;
  f.spoof = spoof;
  f.stop = stop;
  return f;
}

INSTANTIATE_TEST_SUITE_P(Faults, WireHscFault,
                         ::testing::Values(FaultCase{"loss", fault(0.2, 0, 0, 0, 0, false, false)},
                                           FaultCase{"duplicate", fault(0, 0.3, 0, 0, 0, false, false)},
                                           FaultCase{"reorder", fault(0, 0, 0.3, 0, 0, false, false)},
                                           FaultCase{"corrupt", fault(0, 0, 0, 0.3, 0, false, false)},
                                           FaultCase{"delay", fault(0, 0, 0, 0, 15, false, false)},
                                           FaultCase{"spoof", fault(0, 0, 0, 0, 0, true, false)},
                                           FaultCase{"stop", fault(0, 0, 0, 0, 0, false, true)}),
                         [](const ::testing::TestParamInfo<FaultCase>& p) { return std::string(p.param.name); });

TEST(WireHsc, CorruptCommandsNeverMoveTheRobot) {
  ServerRig r;
  r.connect();
  control::JointMeasurement m;
  // connect() sends a keep-alive every 2 ms until a state answers; on a loaded host a later one can
  // still be in the bridge's socket. One clean tick takes it before the corruption starts, so the
  // corrupted datagrams below are exactly the 50 commands (CI once counted 51 under ASan).
  (void)r.cycle(nullptr, m);
  hostsim::WireFaultConfig f;
  f.corrupt = 1.0;  // every command has a flipped bit
  r.bridge.inbound().set_config(f);
  const Vector15d q0 = r.robot.q_commanded();
  const Vector15d dq = Vector15d::Constant(1e-3);
  for (int k = 0; k < 50; ++k) (void)r.cycle(&dq, m);
  EXPECT_EQ(r.robot.q_commanded(), q0);
  EXPECT_EQ(r.bridge.counters().malformed, 50u);
}

struct RdtRig {
  hostsim::RdtServer server{hostsim::RdtServerConfig{}};
  drivers::RdtFtPort port{drivers::RdtPortConfig{kAnyServers, server.endpoint(), {}, {10000, 5}, 64}};
  control::FtMeasurement truth{};
  void start() {
    std::atomic<bool> done{false};
    std::thread t([&] {
      while (!done) {
        server.tick(truth);
        pause_ms(2);
      }
    });
    port.start(2.0);
    done = true;
    t.join();
  }
  LinkStatus cycle(control::FtMeasurement& m) {
    server.tick(truth);
    pause_ms(1);
    return port.read(m);
  }
};

TEST(WireRdt, WrenchesArriveWithinOneCountAndBiasZeroes) {
  RdtRig r;
  r.truth.wrench_S << 0.12, -0.034, 0.5, 3.25, -7.5, 12.0;
  r.start();
  control::FtMeasurement m;
  ASSERT_EQ(r.port.read(m), LinkStatus::kOk);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.cycle(m), LinkStatus::kOk) << k;
  EXPECT_LT((m.wrench_S - r.truth.wrench_S).cwiseAbs().maxCoeff(), 0.5e-6 + 1e-12);  // 1e6 counts per unit
  EXPECT_EQ(r.port.counters().lost, 0u);
  ASSERT_TRUE(r.port.bias());
  (void)r.server.wait_readable(20);
  (void)r.cycle(m);
  (void)r.cycle(m);
  EXPECT_LT(m.wrench_S.cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(r.server.counters().biases, 1u);
}

TEST(WireRdt, EachFaultIsCountedAndAStoppedStreamGoesStale) {
  RdtRig r;
  r.truth.wrench_S[5] = 5.0;
  r.start();
  control::FtMeasurement m;
  hostsim::WireFaultConfig f;
  f.loss = 0.2;
  f.reorder = 0.2;
  f.duplicate = 0.2;
  f.corrupt = 0.1;
  f.truncate_on_corrupt = true;
  f.spoof = true;
  r.server.outbound().set_config(f);
  for (int k = 0; k < 300; ++k) {
    const LinkStatus st = r.cycle(m);
    EXPECT_NE(st, LinkStatus::kError);
    if (st == LinkStatus::kOk) {
      EXPECT_DOUBLE_EQ(m.wrench_S[5], 5.0);
    }
  }
  const auto& c = r.port.counters();
  EXPECT_GT(c.lost, 10u);
  EXPECT_GT(c.out_of_order, 10u);
  EXPECT_GT(c.malformed, 5u);
  EXPECT_GT(c.foreign, 200u);  // a spoofed copy of every record not lost
  f = {};
  f.stop = true;
  r.server.outbound().set_config(f);
  int first_lost = -1;
  for (int k = 0; k < 20 && first_lost < 0; ++k)
    if (r.cycle(m) == LinkStatus::kLost) first_lost = k;
  EXPECT_GE(first_lost, 3);  // the stale rule: 5 cycles without a record (one may be in flight)
  EXPECT_LE(first_lost, 6);
}

}  // namespace
}  // namespace dualarm

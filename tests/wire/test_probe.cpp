// `dualarm probe`: the RDT and robot probes against hostsim's servers on loopback (ticking on
// their own thread, as a sensor or a robot would), and the command's error paths.
#include <dualarm/control/robot_model.hpp>
#include <dualarm/tools/cli.hpp>
#include <dualarm/tools/probe.hpp>
#include <dualarm/hostsim/hsc_bridge.hpp>
#include <dualarm/hostsim/periodic_thread.hpp>
#include <dualarm/hostsim/rdt_server.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::tools;
namespace {

int cli(std::vector<std::string> args, std::string* out = nullptr) {
  std::string program = "dualarm";
  std::vector<char*> argv{program.data()};
  for (auto& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int rc = run_cli(static_cast<int>(argv.size()), argv.data());
  std::fflush(stdout);
  std::fflush(stderr);
  const std::string o = ::testing::internal::GetCapturedStdout();
  const std::string e = ::testing::internal::GetCapturedStderr();
  if (out != nullptr) {
    *out = o;
    out->append(e);
  }
  return rc;
}

TEST(ProbeFtRdt, MeasuresRateLossAndTheWrenchOfASimulatedSensor) {
  hostsim::RdtServer server{hostsim::RdtServerConfig{}};
  control::FtMeasurement truth;
  truth.wrench_S << 0.05, -0.02, 0.01, 1.5, -2.25, 9.81;
  hostsim::WireFaultConfig f;
  f.loss = 0.1;
  server.outbound().set_config(f);
  hostsim::PeriodicThread sensor([&](std::uint64_t) { server.tick(truth); }, 0.002);
  sensor.start();
  ProbeFtRdtOptions o;
  o.sensor = server.endpoint();
  o.samples = 300;
  const ProbeFtRdtResult r = probe_ft_rdt(o);
  sensor.stop();
  (void)server.wait_readable(20);
  server.tick(truth);  // takes the probe's last request
  EXPECT_FALSE(r.timed_out);
  EXPECT_GE(r.samples, 300u);
  EXPECT_GT(r.rate_hz, 200.0);  // 450 Hz nominal (500 Hz less 10 %); the host is not real-time
  EXPECT_LT(r.rate_hz, 600.0);
  EXPECT_GT(r.counters.lost, 5u);
  EXPECT_NEAR(r.loss_ratio, 0.1, 0.07);
  EXPECT_LT((r.mean_wrench_S - truth.wrench_S).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GE(server.counters().stops, 1u);  // the probe stops the stream when done (and the port on destruction)
  EXPECT_FALSE(server.streaming());
  EXPECT_NE(probe_ft_rdt_json(r).find("\"rate_hz\""), std::string::npos);
}

TEST(ProbeFtRdt, BiasZeroesTheSensor) {
  hostsim::RdtServer server{hostsim::RdtServerConfig{}};
  control::FtMeasurement truth;
  truth.wrench_S << 0.0, 0.0, 0.0, 3.0, 4.0, 5.0;
  hostsim::PeriodicThread sensor([&](std::uint64_t) { server.tick(truth); }, 0.002);
  sensor.start();
  ProbeFtRdtOptions o;
  o.sensor = server.endpoint();
  o.samples = 50;
  o.bias = true;
  const ProbeFtRdtResult r = probe_ft_rdt(o);
  sensor.stop();
  EXPECT_EQ(server.counters().biases, 1u);
  EXPECT_LT(r.last_wrench_S.cwiseAbs().maxCoeff(), 1e-6);
}

TEST(ProbeRobot, SendsKeepAlivesOnlyAndReportsTheLink) {
  const control::DualArmModel model(control::sda10_params());
  hostsim::SimulatedRobot robot(model, hostsim::PlantParams{}, model.q_home());
  hostsim::HscBridge bridge(robot, hostsim::HscBridgeConfig{});
  hostsim::PeriodicThread rt([&](std::uint64_t) { bridge.tick(); }, 0.002);
  rt.start();
  ProbeRobotOptions o;
  o.robot = bridge.endpoint();
  o.duration_s = 0.5;
  const ProbeRobotResult r = probe_robot(o);
  rt.stop();
  EXPECT_TRUE(r.link_state == "ok" || r.link_state == "missed") << r.link_state;  // not lost
  EXPECT_GT(r.keepalives_sent, 150u);
  EXPECT_GT(r.states, 150u);
  EXPECT_EQ(r.max_applied_increment_rad, 0.0);
  EXPECT_EQ(bridge.counters().motions, 0u);  // never a motion command
  EXPECT_EQ(robot.q_commanded(), model.q_home());
  EXPECT_GT(r.round_trip.count, 100u);
  EXPECT_NE(r.status & drivers::kHscStatusServoOn, 0u);
  EXPECT_NEAR(r.q_rad[1], model.q_home()[1], 1e-12);
  EXPECT_NE(probe_robot_text(r).find("dualarm probe robot --hsc " + r.robot + ": link "), std::string::npos);
}

TEST(ProbeCommand, ErrorsAreClearAndNonZero) {
  std::string out;
  EXPECT_EQ(cli({"probe", "robot", "--hsc", "127.0.0.1:9", "--timeout-s", "0.1"}, &out), 2);
  EXPECT_NE(out.find("no valid state from the robot at 127.0.0.1:9"), std::string::npos) << out;
  EXPECT_EQ(cli({"probe", "robot", "--hsc", "127.0.0.1"}, &out), 2);
  EXPECT_NE(out.find("give the bridge's port"), std::string::npos) << out;
  EXPECT_EQ(cli({"probe", "ft", "--rdt", "127.0.0.1:9", "--timeout-s", "0.1"}, &out), 2);
  EXPECT_NE(out.find("RDT sensor 127.0.0.1:9: no valid record"), std::string::npos) << out;
  EXPECT_EQ(cli({"probe", "ft"}, &out), 2);
  EXPECT_NE(out.find("exactly one of --rdt"), std::string::npos) << out;
  EXPECT_EQ(cli({"probe", "ft", "--can", "vcan0", "--base-id", "0x99"}, &out), 2);
  EXPECT_NE(out.find("--base-id '0x99'"), std::string::npos) << out;
  // Without AF_CAN (this kernel) or without the interface, the message says which.
  EXPECT_EQ(cli({"probe", "ft", "--can", "dualarm-no-such-if0"}, &out), 2);
  EXPECT_NE(out.find("dualarm-no-such-if0"), std::string::npos) << out;
  EXPECT_EQ(cli({"probe", "--help"}, &out), 0);
  EXPECT_NE(out.find("robot"), std::string::npos);
}

TEST(ProbeCommand, RobotProbeJsonAgainstASimulatedBridge) {
  const control::DualArmModel model(control::sda10_params());
  hostsim::SimulatedRobot robot(model, hostsim::PlantParams{}, model.q_home());
  hostsim::HscBridge bridge(robot, hostsim::HscBridgeConfig{});
  hostsim::PeriodicThread rt([&](std::uint64_t) { bridge.tick(); }, 0.002);
  rt.start();
  std::string out;
  const int rc = cli(
      {"probe", "robot", "--hsc", drivers::to_string(bridge.endpoint()), "--duration-s", "0.2", "--json"}, &out);
  rt.stop();                     // the bridge belongs to its thread while it runs
  bridge.set_alarm(4321, true);  // an e-stop is reported as a failure
  rt.start();
  std::string out2;
  const int rc2 = cli(
      {"probe", "robot", "--hsc", drivers::to_string(bridge.endpoint()), "--duration-s", "0.2", "--json"}, &out2);
  rt.stop();
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\"status\": \"ok\""), std::string::npos) << out;
  EXPECT_EQ(rc2, 1) << out2;
  EXPECT_NE(out2.find("\"status\": \"robot_alarm\""), std::string::npos) << out2;
  EXPECT_NE(out2.find("4321"), std::string::npos) << out2;
}

}  // namespace
}  // namespace dualarm::firmware

// `dualarm probe ft --can`'s core against the simulated NETCANOEM node, serviced on its own thread
// (as a real sensor answers on its own), over the in-process seqpacket CAN pair.
#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/seqpacket_can_bus.hpp>
#include <dualarm/tools/probe_can.hpp>
#include <dualarm/hostsim/ati_can_server.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

namespace dualarm {
namespace {

using control::Vector6d;

// The node on its own thread; joined on destruction.
struct NodeThread {
  NodeThread(drivers::CanBus& bus, const hostsim::AtiCanServerParams& params, const Vector6d& w, bool silent = false)
      : server(bus, params), wrench(w) {
    server.faults().silent = silent;
    thread = std::thread([this, &bus] {
      while (!stop.load()) {
        (void)bus.wait_readable(std::chrono::milliseconds(1));
        (void)server.service(wrench);
      }
    });
  }
  ~NodeThread() {
    stop = true;
    thread.join();
  }
  hostsim::AtiCanSensorServer server;
  Vector6d wrench;
  std::atomic<bool> stop{false};
  std::thread thread;
};

TEST(ProbeFtCan, ReportsIdentityRateLossAndWrench) {
  auto pair = drivers::make_seqpacket_can_pair();
  pair.host->set_receive_filter(drivers::ati_can_answer_ids(0x20));
  hostsim::AtiCanServerParams params = hostsim::make_ati_can_server_params(11);
  params.status = drivers::kAtiCanWatchdogReset;  // reported, not an error
  Vector6d w;
  w << 0.2, -0.1, 0.05, 5.0, -12.0, 40.0;
  tools::ProbeFtCanResult r;
  {
    NodeThread node(*pair.device, params, w);
    tools::ProbeFtCanOptions o;
    o.duration_s = 0.4;
    o.period_us = 2000;
    o.bias = false;
    r = tools::probe_ft_can(*pair.host, o);
  }
  EXPECT_EQ(r.serial, "FT24042");
  EXPECT_EQ(r.firmware.build, 300);
  EXPECT_EQ(r.counts_per_force, 16.0);
  EXPECT_EQ(r.counts_per_torque, 752.0);
  EXPECT_EQ(r.interface_name, "seqpacket");
  EXPECT_EQ(r.cycles, 200u);
  EXPECT_EQ(r.polls, 200u);
  EXPECT_EQ(r.answered + r.lost, r.polls) << "every poll is answered in time or counted lost";
  EXPECT_LE(r.samples, r.polls + 1);
  // The node answers well within the 2 ms period unless this (shared, possibly sanitized) machine
  // stalls its thread for that long: allow some loss, not much.
  EXPECT_GE(r.samples, 150u);
  EXPECT_LE(r.loss_ratio, 0.25);
  EXPECT_GT(r.rate_hz, 250.0);
  EXPECT_LT(r.rate_hz, 520.0);
  EXPECT_GT(r.elapsed_s, 0.39);
  EXPECT_EQ(r.error_frames, 0u);
  EXPECT_TRUE(r.last_status.watchdog_reset);
  EXPECT_FALSE(r.last_status.any_error);
  EXPECT_FALSE(r.biased);
  // Without bias the node's gauge offsets show as a bias of several newtons.
  EXPECT_GT((r.mean_wrench_S - w).tail<3>().norm(), 1.0);

  const nlohmann::json j = nlohmann::json::parse(tools::probe_ft_can_json(r));
  EXPECT_EQ(j.at("serial"), "FT24042");
  EXPECT_EQ(j.at("firmware"), "2.5.300");
  EXPECT_EQ(j.at("polls"), 200);
  EXPECT_EQ(j.at("status").at("raw"), 1);
  EXPECT_EQ(j.at("status").at("watchdog_reset"), true);
  EXPECT_DOUBLE_EQ(j.at("mean_wrench").at("force_n").at(2).get<double>(), r.mean_wrench_S[5]);
  EXPECT_DOUBLE_EQ(j.at("last_wrench").at("torque_nm").at(0).get<double>(), r.last_wrench_S[0]);
  const std::string text = tools::probe_ft_can_text(r);
  EXPECT_NE(text.find("serial FT24042"), std::string::npos) << text;
  EXPECT_NE(text.find("watchdog reset"), std::string::npos) << text;
  EXPECT_NE(text.find("of 200 polls"), std::string::npos) << text;
}

TEST(ProbeFtCan, WithBiasTheMeanWrenchIsTheLoad) {
  auto pair = drivers::make_seqpacket_can_pair();
  pair.host->set_receive_filter(drivers::ati_can_answer_ids(0x20));
  const hostsim::AtiCanServerParams params = hostsim::make_ati_can_server_params(11);
  tools::ProbeFtCanResult r;
  {
    NodeThread node(*pair.device, params, Vector6d::Zero());
    tools::ProbeFtCanOptions o;
    o.duration_s = 0.1;
    o.bias = true;
    o.bias_samples = 20;
    r = tools::probe_ft_can(*pair.host, o);
  }
  ASSERT_TRUE(r.biased);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(r.bias_gauges[i], params.gauge_offsets[i]) << i;
  EXPECT_LT(r.mean_wrench_S.norm(), 1e-9) << "unloaded and noiseless: exactly zero after the bias";
  EXPECT_TRUE(nlohmann::json::parse(tools::probe_ft_can_json(r)).contains("bias_gauges"));
}

TEST(ProbeFtCan, ASilentSensorFailsWithWhatWasNotAnswered) {
  auto pair = drivers::make_seqpacket_can_pair();
  NodeThread node(*pair.device, hostsim::make_ati_can_server_params(11), Vector6d::Zero(), /*silent=*/true);
  tools::ProbeFtCanOptions o;
  o.startup_timeout = std::chrono::milliseconds(10);
  o.startup_retries = 1;
  try {
    (void)tools::probe_ft_can(*pair.host, o);
    FAIL() << "must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no answer to 'read serial number'"), std::string::npos) << e.what();
  }
  o.base_id = 0x80;
  EXPECT_THROW((void)tools::probe_ft_can(*pair.host, o), std::invalid_argument);
  o.base_id = 0x20;
  o.duration_s = 0.0;
  EXPECT_THROW((void)tools::probe_ft_can(*pair.host, o), std::invalid_argument);
}

}  // namespace
}  // namespace dualarm

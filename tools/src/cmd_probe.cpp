// `dualarm probe ft --rdt|--can` and `dualarm probe robot --hsc`: check a real sensor or the robot
// link through the real drivers. `probe robot` sends keep-alives only, never motion.
#include "commands.hpp"

#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/socketcan_bus.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/tools/probe.hpp>
#include <dualarm/tools/probe_can.hpp>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace dualarm::tools {
namespace {

struct ProbeFtArgs {
  std::string rdt, can, local = "0.0.0.0:0";
  std::uint32_t samples = 1000;
  double duration_s = 2.0, timeout_s = 2.0;
  double counts_per_force = 1'000'000.0, counts_per_torque = 1'000'000.0;
  std::string base_id = "0x20";
  bool bias = false, json = false;
};

struct ProbeRobotArgs {
  std::string hsc, local = "0.0.0.0:0";
  double duration_s = 2.0, timeout_s = 2.0;
  bool json = false;
};

std::uint8_t parse_base_id(const std::string& text) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(text.c_str(), &end, 0);
  if (text.empty() || *end != '\0' || v > drivers::kAtiCanMaxBase)
    throw std::invalid_argument("--base-id '" + text + "': a NETCANOEM base id 0..0x7F (e.g. 0x20)");
  return static_cast<std::uint8_t>(v);
}

int run_probe_ft(const ProbeFtArgs& a) {
  if (a.rdt.empty() == a.can.empty())
    throw std::invalid_argument("probe ft: give exactly one of --rdt HOST[:PORT] or --can IFACE");
  if (!a.rdt.empty()) {
    ProbeFtRdtOptions o;
    o.sensor = drivers::parse_udp_endpoint(a.rdt, drivers::kRdtPort, "--rdt");
    o.local = drivers::parse_udp_endpoint(a.local, 0, "--local");
    o.scale = drivers::RdtScale{a.counts_per_force, a.counts_per_torque};
    o.samples = a.samples;
    o.bias = a.bias;
    o.timeout_s = a.timeout_s;
    const ProbeFtRdtResult r = probe_ft_rdt(o);
    std::printf("%s\n", a.json ? probe_ft_rdt_json(r).c_str() : probe_ft_rdt_text(r).c_str());
    return r.timed_out || r.last_status.error ? 1 : 0;
  }
  ProbeFtCanOptions o;
  o.base_id = parse_base_id(a.base_id);
  o.duration_s = a.duration_s;
  o.bias = a.bias;
  drivers::SocketCanOptions so;
  so.interface_name = a.can;
  const auto ids = drivers::ati_can_answer_ids(o.base_id);
  drivers::SocketCanBus bus(so, ids);  // throws with the reason (no AF_CAN, no such interface)
  const ProbeFtCanResult r = probe_ft_can(bus, o);
  std::printf("%s\n", a.json ? probe_ft_can_json(r).c_str() : probe_ft_can_text(r).c_str());
  return r.samples == 0 || r.bus_off_events > 0 ? 1 : 0;
}

int run_probe_robot(const ProbeRobotArgs& a) {
  ProbeRobotOptions o;
  o.robot = drivers::parse_udp_endpoint(a.hsc, 0, "--hsc");
  if (o.robot.port == 0) throw std::invalid_argument("--hsc '" + a.hsc + "': give the bridge's port (HOST:PORT)");
  o.local = drivers::parse_udp_endpoint(a.local, 0, "--local");
  o.duration_s = a.duration_s;
  o.connect_timeout_s = a.timeout_s;
  const ProbeRobotResult r = probe_robot(o);
  std::printf("%s\n", a.json ? probe_robot_json(r).c_str() : probe_robot_text(r).c_str());
  const bool alarm = (r.status & (drivers::kHscStatusError | drivers::kHscStatusEstop)) != 0;
  const bool link_ok = r.link_state == "ok" || r.link_state == "missed";  // missed: just the last period
  return link_ok && !alarm ? 0 : 1;
}

}  // namespace

void add_probe_command(CLI::App& app, CommandContext& ctx) {
  CLI::App* probe = app.add_subcommand("probe", "Check a real F/T sensor or the robot link through the real drivers");
  probe->require_subcommand(1);

  auto f = std::make_shared<ProbeFtArgs>();
  CLI::App* ft = probe->add_subcommand(
      "ft",
      "Talk to one wrist F/T sensor (ATI Net F/T RDT over UDP, or ATI NETCANOEM over SocketCAN): rate, loss, "
      "status and the wrench. Exit 0 ok, 1 stream or sensor problem, 2 could not start");
  ft->add_option("--rdt", f->rdt, "the sensor's address, HOST[:PORT] (port default 49152)");
  ft->add_option("--can", f->can, "the CAN interface the sensor is on (e.g. can0)");
  ft->add_option("--base-id", f->base_id, "with --can: the sensor's NETCANOEM base id")->capture_default_str();
  ft->add_option("--samples", f->samples, "with --rdt: records to collect")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ft->add_option("--duration-s", f->duration_s, "with --can: measuring time [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ft->add_option("--timeout-s", f->timeout_s, "with --rdt: give up after this long without a record [s]")
      ->capture_default_str();
  ft->add_option("--counts-per-force", f->counts_per_force,
                 "with --rdt: the sensor's counts per N (its configuration page)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ft->add_option("--counts-per-torque", f->counts_per_torque, "with --rdt: counts per N m")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ft->add_option("--local", f->local, "with --rdt: local address to bind, HOST:PORT")->capture_default_str();
  ft->add_flag("--bias", f->bias, "zero the sensor first (RDT: the sensor's software bias; CAN: a host-side bias)");
  ft->add_flag("--json", f->json, "print the result as JSON");
  ft->callback([f, &ctx] { ctx.exit_code = run_probe_ft(*f); });

  auto r = std::make_shared<ProbeRobotArgs>();
  CLI::App* robot = probe->add_subcommand(
      "robot",
      "Check the HSC link to the robot bridge: round trip, loss, status, joint angles. Sends keep-alives "
      "only, never motion. Exit 0 ok, 1 link lost or robot alarm, 2 could not start");
  robot->add_option("--hsc", r->hsc, "the robot bridge's address, HOST:PORT")->required();
  robot->add_option("--duration-s", r->duration_s, "keep-alives for this long [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  robot->add_option("--timeout-s", r->timeout_s, "give up if the robot does not answer within this [s]")
      ->capture_default_str();
  robot->add_option("--local", r->local, "local address to bind, HOST:PORT")->capture_default_str();
  robot->add_flag("--json", r->json, "print the result as JSON");
  robot->callback([r, &ctx] { ctx.exit_code = run_probe_robot(*r); });
}

}  // namespace dualarm::tools

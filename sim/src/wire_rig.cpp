#include <dualarm/sim/wire_rig.hpp>

#include <cstdio>
#include <stdexcept>

namespace dualarm::sim {

using control::Arm;
using control::kArms;

WireRig::WireRig(control::RobotLink& plant, control::FtSource* world_ft, const WireRigOptions& options,
                 std::function<void(double)> before_tick)
    : plant_(plant), world_ft_(world_ft), options_(options), before_tick_(std::move(before_tick)) {
  for (const auto& f : options_.faults)
    if (!is_wire_fault(f.kind)) throw std::invalid_argument("WireRig: '" + f.kind + "' is not a wire fault");
  pending_ = options_.faults;
  hostsim::HscBridgeConfig bc;
  bc.seed = options_.seed;
  bc.session.loss_cycles = options_.loss_cycles;
  bridge_ = std::make_unique<hostsim::HscBridge>(plant_, bc);
  drivers::HscLinkConfig lc;
  lc.robot = bridge_->endpoint();
  lc.session.loss_cycles = options_.loss_cycles;
  link_ = std::make_unique<drivers::HscRobotLink>(lc);
  if (options_.ft_transport != "rdt" && options_.ft_transport != "can")
    throw std::invalid_argument("F/T transport '" + options_.ft_transport + "': rdt or can");
  if (world_ft_ != nullptr && options_.ft_transport == "can") {
    for (Arm arm : kArms) {
      const auto a = static_cast<std::size_t>(control::arm_index(arm));
      can_buses_[a] = drivers::make_seqpacket_can_pair();
      // Zero gauge offsets, as a sensor biased unloaded: the cycle compensates the tool's weight
      // itself, so a bias taken here (tool attached) would remove it twice. Offsets and the
      // host-side bias are tested with the driver (tests/wire/test_ati_can_port.cpp).
      hostsim::AtiCanServerParams cp = hostsim::make_ati_can_server_params(options_.seed * 10 + a);
      cp.gauge_offsets = {};
      can_servers_[a] = std::make_unique<hostsim::AtiCanSensorServer>(*can_buses_[a].device, cp);
      can_ports_[a] = std::make_unique<drivers::AtiCanFtPort>(*can_buses_[a].host, drivers::AtiCanPortOptions{});
    }
    ft_ = std::make_unique<drivers::DualFtSource>(*can_ports_[0], *can_ports_[1]);
  } else if (world_ft_ != nullptr) {
    for (Arm arm : kArms) {
      const auto a = static_cast<std::size_t>(control::arm_index(arm));
      hostsim::RdtServerConfig sc;
      sc.seed = options_.seed * 10 + a;
      servers_[a] = std::make_unique<hostsim::RdtServer>(sc);
      drivers::RdtPortConfig pc;
      pc.sensor = servers_[a]->endpoint();
      ports_[a] = std::make_unique<drivers::RdtFtPort>(pc);
    }
    ft_ = std::make_unique<drivers::DualFtSource>(*ports_[0], *ports_[1]);
  }
  thread_ = std::make_unique<hostsim::PeriodicThread>([this](std::uint64_t n) { tick(n); }, options_.period_s);
}

WireRig::~WireRig() { stop(); }

void WireRig::tick(std::uint64_t n) {
  const double t = static_cast<double>(n) * options_.period_s;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (t + 1e-12 < it->t_s) {
      ++it;
      continue;
    }
    const auto apply = [&](const std::function<void(hostsim::WireFaultConfig&, bool rdt)>& change) {
      hostsim::WireFaultConfig c = bridge_->outbound().config();
      change(c, false);
      bridge_->outbound().set_config(c);
      for (auto& s : servers_) {
        if (!s) continue;
        hostsim::WireFaultConfig r = s->outbound().config();
        change(r, true);
        s->outbound().set_config(r);
      }
    };
    const std::string& k = it->kind;
    if (k == "wire-loss") apply([](auto& c, bool) { c.loss = 0.05; });
    else if (k == "wire-delay") apply([](auto& c, bool) { c.delay_ticks = 15; });
    else if (k == "wire-reorder") apply([](auto& c, bool) { c.reorder = 0.1; });
    else if (k == "wire-duplicate") apply([](auto& c, bool) { c.duplicate = 0.1; });
    else if (k == "wire-corrupt")
      apply([](auto& c, bool rdt) {
        c.corrupt = 0.05;
        c.truncate_on_corrupt = rdt;
      });
    else if (k == "wire-spoof") apply([](auto& c, bool) { c.spoof = true; });
    else if (k == "can-stop" && can_servers_[0]) {
      can_servers_[0]->faults().silent = true;
    } else if (k == "rdt-stop" && servers_[0]) {
      hostsim::WireFaultConfig c = servers_[0]->outbound().config();
      c.stop = true;
      servers_[0]->outbound().set_config(c);
    } else if (k == "hsc-stop") {
      hostsim::WireFaultConfig c = bridge_->outbound().config();
      c.stop = true;
      bridge_->outbound().set_config(c);
    }
    it = pending_.erase(it);
  }
  if (before_tick_) before_tick_(t);
  bridge_->tick();  // applies one period's increments to the plant (the world advances) and answers
  if (world_ft_ != nullptr) {
    for (Arm arm : kArms) {
      const auto a = static_cast<std::size_t>(control::arm_index(arm));
      control::FtMeasurement m;
      // A sensor with no new sample (frozen, the ft-stale world fault) sends nothing this tick.
      const bool fresh = world_ft_->read(arm, m) == control::LinkStatus::kOk;
      if (servers_[a]) servers_[a]->tick(fresh ? &m : nullptr);
      if (can_servers_[a] && fresh) (void)can_servers_[a]->service(m.wrench_S);
    }
  }
}

void WireRig::start() {
  thread_->start(options_.simulator_priority);
  try {
    // Sensors first, the robot last: once the HSC session is open the robot's watchdog wants a
    // command every period, so the caller must start cycling right after this returns.
    for (auto& p : ports_)
      if (p) p->start(options_.connect_timeout_s);
    for (auto& p : can_ports_)
      if (p) p->start();  // identity and calibration over the bus (its own retries and timeouts)
    link_->connect(options_.connect_timeout_s);
  } catch (...) {
    thread_->stop();
    throw;
  }
}

void WireRig::stop() {
  if (thread_) thread_->stop();
}

WireSummary WireRig::summary() const {
  WireSummary w;
  w.link = link_->counters();
  w.round_trip = link_->round_trip();
  w.bridge = bridge_->counters();
  w.pipe_hsc = bridge_->outbound().counters();
  w.has_ft = world_ft_ != nullptr;
  w.ft_transport = options_.ft_transport;
  for (std::size_t a = 0; a < control::kNumArms; ++a) {
    if (can_ports_[a]) {
      w.ft[a] = can_ports_[a]->counters();
      w.can[a] = can_ports_[a]->can_counters();
    }
    if (!ports_[a]) continue;
    w.ft[a] = ports_[a]->counters();
    w.ft_server[a] = servers_[a]->counters();
    w.pipe_rdt[a] = servers_[a]->outbound().counters();
  }
  w.simulator_ticks = thread_->ticks();
  w.simulator_late_ticks = thread_->late_ticks();
  return w;
}

std::string describe(const WireSummary& w) {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "  wire: HSC sent %llu, states accepted %llu, foreign %llu, malformed %llu, duplicates %llu, old %llu, "
      "lost %llu, missed cycles %llu; round trip mean %.0f us, max %.0f us; longest gap between commands "
      "%.1f ms, between states %.1f ms\n"
      "        bridge applied %llu, underruns %llu, overflows %llu, foreign %llu, malformed %llu, timeouts %llu; "
      "simulator ticks %llu (late %llu)\n",
      static_cast<unsigned long long>(w.link.sent), static_cast<unsigned long long>(w.link.accepted),
      static_cast<unsigned long long>(w.link.foreign), static_cast<unsigned long long>(w.link.malformed),
      static_cast<unsigned long long>(w.link.duplicates), static_cast<unsigned long long>(w.link.old),
      static_cast<unsigned long long>(w.link.lost), static_cast<unsigned long long>(w.link.missed_cycles),
      w.round_trip.mean_us(), w.round_trip.max_us, static_cast<double>(w.link.max_send_gap_ns) * 1e-6,
      static_cast<double>(w.link.max_state_gap_ns) * 1e-6, static_cast<unsigned long long>(w.bridge.applied),
      static_cast<unsigned long long>(w.bridge.underruns), static_cast<unsigned long long>(w.bridge.overflows),
      static_cast<unsigned long long>(w.bridge.foreign), static_cast<unsigned long long>(w.bridge.malformed),
      static_cast<unsigned long long>(w.bridge.timeouts), static_cast<unsigned long long>(w.simulator_ticks),
      static_cast<unsigned long long>(w.simulator_late_ticks));
  std::string s = buf;
  if (w.has_ft) {
    for (std::size_t a = 0; a < control::kNumArms; ++a) {
      const auto& f = w.ft[a];
      std::snprintf(buf, sizeof buf,
                    "        F/T %s: received %llu, lost %llu, out of order %llu, malformed %llu, foreign %llu, stale "
                    "cycles %llu\n",
                    a == 0 ? "left " : "right", static_cast<unsigned long long>(f.received),
                    static_cast<unsigned long long>(f.lost), static_cast<unsigned long long>(f.out_of_order),
                    static_cast<unsigned long long>(f.malformed), static_cast<unsigned long long>(f.foreign),
                    static_cast<unsigned long long>(f.stale_cycles));
      s.append(buf);
    }
  }
  return s;
}

}  // namespace dualarm::sim

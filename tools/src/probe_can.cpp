#include <dualarm/tools/probe_can.hpp>

#include <dualarm/drivers/ati_can_port.hpp>

#include <nlohmann/json.hpp>
#include <time.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace dualarm::tools {

namespace {

void check(const ProbeFtCanOptions& o) {
  auto bad = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("probe ft --can: " + field + ": " + why);
  };
  if (o.base_id > drivers::kAtiCanMaxBase) bad("base id", std::to_string(o.base_id) + " > 0x7F");
  if (!(o.duration_s > 0.0) || !std::isfinite(o.duration_s)) bad("duration", "must be > 0 s");
  if (o.period_us < 100) bad("period", "must be >= 100 us");
  if (o.bias && o.bias_samples < 1) bad("bias samples", "must be >= 1");
}

// Absolute-deadline pacing on CLOCK_MONOTONIC.
class Pacer {
 public:
  explicit Pacer(std::uint32_t period_us) : period_ns_(static_cast<std::int64_t>(period_us) * 1000) {
    clock_gettime(CLOCK_MONOTONIC, &next_);
  }
  void wait() {
    next_.tv_nsec += period_ns_;
    while (next_.tv_nsec >= 1'000'000'000) {
      next_.tv_nsec -= 1'000'000'000;
      ++next_.tv_sec;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next_, nullptr) != 0) {
    }
  }

 private:
  std::int64_t period_ns_;
  timespec next_{};
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json wrench_json(const control::Vector6d& w) {
  return {{"torque_nm", {w[0], w[1], w[2]}}, {"force_n", {w[3], w[4], w[5]}}};
}

}  // namespace

ProbeFtCanResult probe_ft_can(drivers::CanBus& bus, const ProbeFtCanOptions& options) {
  check(options);
  drivers::AtiCanPortOptions po;
  po.base = options.base_id;
  po.stale_cycles = options.stale_cycles;
  po.startup_timeout = options.startup_timeout;
  po.startup_retries = options.startup_retries;
  drivers::AtiCanFtPort port(bus, po);
  port.start();

  ProbeFtCanResult r;
  r.interface_name = std::string(bus.name());
  r.base_id = options.base_id;
  r.serial = port.identity().serial_string();
  r.firmware = port.identity().firmware;
  r.counts_per_force = port.calibration().counts_per_force;
  r.counts_per_torque = port.calibration().counts_per_torque;

  control::FtMeasurement m;
  Pacer pacer(options.period_us);
  if (options.bias) {
    port.request_bias(options.bias_samples);
    const double limit_s = 2.0 * options.bias_samples * options.period_us * 1e-6 + 1.0;
    const auto t0 = std::chrono::steady_clock::now();
    while (port.bias_pending()) {
      if (seconds_since(t0) > limit_s)
        throw std::runtime_error("probe ft --can: bias of " + std::to_string(options.bias_samples) +
                                 " samples not complete after " + std::to_string(limit_s) + " s (" +
                                 std::to_string(port.counters().received) + " samples received)");
      (void)port.read(m);
      pacer.wait();
    }
    r.biased = true;
    r.bias_gauges = port.bias_gauges();
  }

  // Read 1 delivers the answer to a poll from before the window (if any): its counts are left
  // out. Reads 2..N+1 deliver the answers to the polls of reads 1..N.
  const auto cycles = static_cast<std::uint64_t>(std::ceil(options.duration_s * 1e6 / options.period_us));
  const std::uint64_t polls_before = port.can_counters().polls_sent;
  const auto t0 = std::chrono::steady_clock::now();
  (void)port.read(m);
  pacer.wait();
  const drivers::FtPortCounters c0 = port.counters();
  const drivers::AtiCanPortCounters k0 = port.can_counters();
  control::Vector6d sum = control::Vector6d::Zero();
  for (std::uint64_t i = 1; i <= cycles; ++i) {
    if (i == cycles) {
      r.elapsed_s = seconds_since(t0);
      r.polls = port.can_counters().polls_sent - polls_before;
    }
    if (port.read(m) == control::LinkStatus::kOk) {
      sum += m.wrench_S;
      r.last_wrench_S = m.wrench_S;
    }
    if (i < cycles) pacer.wait();
  }

  const drivers::FtPortCounters& c = port.counters();
  const drivers::AtiCanPortCounters& k = port.can_counters();
  r.cycles = cycles;
  r.samples = c.received - c0.received;
  r.lost = c.lost - c0.lost;
  r.answered = k.answered - k0.answered;
  r.late = k.unsolicited - k0.unsolicited;
  r.loss_ratio = r.polls > 0 ? static_cast<double>(r.lost) / static_cast<double>(r.polls) : 0.0;
  r.rate_hz = r.elapsed_s > 0 ? static_cast<double>(r.samples) / r.elapsed_s : 0.0;
  r.poll_rate_hz = r.elapsed_s > 0 ? static_cast<double>(r.polls) / r.elapsed_s : 0.0;
  r.stale_cycles = c.stale_cycles - c0.stale_cycles;
  r.malformed = c.malformed - c0.malformed;
  r.orphans = c.out_of_order - c0.out_of_order;
  r.incomplete = k.incomplete - k0.incomplete;
  r.status_errors = k.status_errors - k0.status_errors;
  r.saturated_samples = k.saturated_samples - k0.saturated_samples;
  r.error_frames = k.error_frames - k0.error_frames;
  r.bus_off_events = k.bus_off_events - k0.bus_off_events;
  r.transport_errors = c.transport_errors - c0.transport_errors;
  r.last_status = port.latest_status();
  if (r.samples > 0) r.mean_wrench_S = sum / static_cast<double>(r.samples);
  return r;
}

std::string probe_ft_can_json(const ProbeFtCanResult& r) {
  char fw[32];
  std::snprintf(fw, sizeof fw, "%u.%u.%u", static_cast<unsigned>(r.firmware.major),
                static_cast<unsigned>(r.firmware.minor), static_cast<unsigned>(r.firmware.build));
  const drivers::AtiCanStatusBits& s = r.last_status;
  nlohmann::json j;
  j["interface"] = r.interface_name;
  j["base_id"] = r.base_id;
  j["serial"] = r.serial;
  j["firmware"] = fw;
  j["counts_per_force"] = r.counts_per_force;
  j["counts_per_torque"] = r.counts_per_torque;
  j["biased"] = r.biased;
  if (r.biased) j["bias_gauges"] = r.bias_gauges;
  j["elapsed_s"] = r.elapsed_s;
  j["rate_hz"] = r.rate_hz;
  j["poll_rate_hz"] = r.poll_rate_hz;
  j["cycles"] = r.cycles;
  j["polls"] = r.polls;
  j["samples"] = r.samples;
  j["answered"] = r.answered;
  j["lost"] = r.lost;
  j["late"] = r.late;
  j["loss_ratio"] = r.loss_ratio;
  j["stale_cycles"] = r.stale_cycles;
  j["malformed"] = r.malformed;
  j["orphans"] = r.orphans;
  j["incomplete"] = r.incomplete;
  j["status_errors"] = r.status_errors;
  j["saturated_samples"] = r.saturated_samples;
  j["error_frames"] = r.error_frames;
  j["bus_off_events"] = r.bus_off_events;
  j["transport_errors"] = r.transport_errors;
  j["status"] = {{"raw", s.raw},
                 {"any_error", s.any_error},
                 {"watchdog_reset", s.watchdog_reset},
                 {"supply_out_of_range", s.supply_out_of_range},
                 {"bad_calibration", s.bad_calibration},
                 {"hardware_fault", s.hardware_fault},
                 {"temperature_out_of_range", s.temperature_out_of_range},
                 {"can_bus_error", s.can_bus_error}};
  j["mean_wrench"] = wrench_json(r.mean_wrench_S);
  j["last_wrench"] = wrench_json(r.last_wrench_S);
  return j.dump(2);
}

std::string probe_ft_can_text(const ProbeFtCanResult& r) {
  char buf[512];
  std::string out;
  std::snprintf(buf, sizeof buf, "ATI CAN F/T on %s, base 0x%02X: serial %s, firmware %u.%u.%u\n",
                r.interface_name.c_str(), static_cast<unsigned>(r.base_id), r.serial.c_str(),
                static_cast<unsigned>(r.firmware.major), static_cast<unsigned>(r.firmware.minor),
                static_cast<unsigned>(r.firmware.build));
  out.append(buf);
  std::snprintf(buf, sizeof buf, "  counts per unit   %.0f /N, %.0f /(N m)%s\n", r.counts_per_force,
                r.counts_per_torque, r.biased ? ", host-side bias taken" : "");
  out.append(buf);
  std::snprintf(buf, sizeof buf, "  rate              %.1f Hz samples, %.1f Hz polls over %.3f s\n", r.rate_hz,
                r.poll_rate_hz, r.elapsed_s);
  out.append(buf);
  std::snprintf(buf, sizeof buf,
                "  samples           %llu of %llu polls, lost %llu (%.2f %%), late %llu, stale cycles %llu\n",
                static_cast<unsigned long long>(r.samples), static_cast<unsigned long long>(r.polls),
                static_cast<unsigned long long>(r.lost), 100.0 * r.loss_ratio, static_cast<unsigned long long>(r.late),
                static_cast<unsigned long long>(r.stale_cycles));
  out.append(buf);
  std::snprintf(buf, sizeof buf,
                "  errors            malformed %llu, orphans %llu, incomplete %llu, status %llu, saturated %llu, "
                "error frames %llu, bus-off %llu, transport %llu\n",
                static_cast<unsigned long long>(r.malformed), static_cast<unsigned long long>(r.orphans),
                static_cast<unsigned long long>(r.incomplete), static_cast<unsigned long long>(r.status_errors),
                static_cast<unsigned long long>(r.saturated_samples), static_cast<unsigned long long>(r.error_frames),
                static_cast<unsigned long long>(r.bus_off_events), static_cast<unsigned long long>(r.transport_errors));
  out.append(buf);
  const drivers::AtiCanStatusBits& s = r.last_status;
  std::string bits;
  auto add = [&bits](bool on, const char* name) {
    if (!on) return;
    if (!bits.empty()) bits.append(", ");
    bits.append(name);
  };
  add(s.any_error, "ANY ERROR");
  add(s.watchdog_reset, "watchdog reset");
  add(s.supply_out_of_range, "supply");
  add(s.bad_calibration, "calibration");
  add(s.hardware_fault, "hardware");
  add(s.temperature_out_of_range, "temperature");
  add(s.can_bus_error, "CAN bus");
  std::snprintf(buf, sizeof buf, "  status            0x%04X%s%s\n", static_cast<unsigned>(s.raw),
                bits.empty() ? "" : " ", bits.c_str());
  out.append(buf);
  auto wrench = [&](const char* label, const control::Vector6d& w) {
    std::snprintf(buf, sizeof buf, "  %-17s F [%9.3f %9.3f %9.3f] N   T [%8.4f %8.4f %8.4f] N m\n", label, w[3], w[4],
                  w[5], w[0], w[1], w[2]);
    out.append(buf);
  };
  wrench("mean wrench", r.mean_wrench_S);
  wrench("last wrench", r.last_wrench_S);
  return out;
}

}  // namespace dualarm::tools

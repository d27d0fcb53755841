#include <dualarm/tools/probe.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace dualarm::tools {

namespace {

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000LL), static_cast<long>(t_ns % 1'000'000'000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

nlohmann::json wrench_json(const control::Vector6d& w) {
  return {{"torque_nm", {w[0], w[1], w[2]}}, {"force_n", {w[3], w[4], w[5]}}};
}

const char* link_state_name(drivers::HscLinkState s) {
  switch (s) {
    case drivers::HscLinkState::kWaiting: return "waiting";
    case drivers::HscLinkState::kOk: return "ok";
    case drivers::HscLinkState::kMissed: return "missed";
    case drivers::HscLinkState::kLost: return "lost";
    case drivers::HscLinkState::kDropped: return "dropped";
  }
  return "unknown";
}

}  // namespace

ProbeFtRdtResult probe_ft_rdt(const ProbeFtRdtOptions& o) {
  if (o.samples == 0) throw std::invalid_argument("--samples: must be >= 1");
  drivers::RdtPortConfig pc;
  pc.local = o.local;
  pc.sensor = o.sensor;
  pc.scale = o.scale;
  drivers::RdtFtPort port(pc);
  port.start(o.timeout_s, o.bias);  // throws naming the sensor

  ProbeFtRdtResult r;
  r.sensor = drivers::to_string(o.sensor);
  // Read as the cycle does, once per 2 ms period: every record that arrived is accounted for
  // (received, lost, out of order); the newest of each period goes into the wrench statistics.
  control::FtMeasurement m;
  control::Vector6d sum = control::Vector6d::Zero();
  std::uint64_t used = 0;
  const std::uint64_t received0 = port.counters().received;
  const std::int64_t t_first = drivers::monotonic_ns();
  std::int64_t deadline = t_first, t_last = t_first, t_last_new = t_first;
  while (port.counters().received - received0 < o.samples) {
    deadline += 2'000'000;
    sleep_until_ns(deadline);
    const std::uint64_t before = port.counters().received;
    const control::LinkStatus st = port.read(m);
    const std::int64_t now = drivers::monotonic_ns();
    if (port.counters().received > before) {
      r.max_gap_ms = std::max(r.max_gap_ms, static_cast<double>(now - t_last_new) * 1e-6);
      t_last_new = now;
      t_last = m.t_ns;
    }
    if (st == control::LinkStatus::kOk || st == control::LinkStatus::kError) {
      sum += m.wrench_S;
      r.last_wrench_S = m.wrench_S;
      ++used;
    } else if (static_cast<double>(now - t_last_new) * 1e-9 > o.timeout_s) {
      r.timed_out = true;
      break;
    }
  }
  r.samples = port.counters().received - received0;
  (void)port.stop();
  r.elapsed_s = static_cast<double>(t_last - t_first) * 1e-9;
  r.rate_hz = r.elapsed_s > 0.0 ? static_cast<double>(r.samples) / r.elapsed_s : 0.0;
  r.counters = port.counters();
  const double lost = static_cast<double>(r.counters.lost);
  r.loss_ratio = lost + static_cast<double>(r.samples) > 0.0 ? lost / (lost + static_cast<double>(r.samples)) : 0.0;
  r.last_status = drivers::decode_rdt_status(port.last_record().status);
  r.last_rdt_sequence = port.last_record().rdt_sequence;
  r.last_ft_sequence = port.last_record().ft_sequence;
  if (used > 0) r.mean_wrench_S = sum / static_cast<double>(used);
  return r;
}

std::string probe_ft_rdt_json(const ProbeFtRdtResult& r) {
  const auto& c = r.counters;
  nlohmann::json j = {{"status", r.timed_out ? "timed_out" : (r.last_status.error ? "sensor_error" : "ok")},
                      {"transport", "rdt"},
                      {"sensor", r.sensor},
                      {"samples", r.samples},
                      {"elapsed_s", r.elapsed_s},
                      {"rate_hz", r.rate_hz},
                      {"max_gap_ms", r.max_gap_ms},
                      {"lost", c.lost},
                      {"loss_ratio", r.loss_ratio},
                      {"out_of_order", c.out_of_order},
                      {"malformed", c.malformed},
                      {"foreign", c.foreign},
                      {"restarts", c.restarts},
                      {"transport_errors", c.transport_errors},
                      {"sensor_status",
                       {{"raw", r.last_status.raw},
                        {"error", r.last_status.error},
                        {"saturation", r.last_status.saturation},
                        {"monitor_latched", r.last_status.monitor_latched}}},
                      {"last_rdt_sequence", r.last_rdt_sequence},
                      {"last_ft_sequence", r.last_ft_sequence},
                      {"mean_wrench", wrench_json(r.mean_wrench_S)},
                      {"last_wrench", wrench_json(r.last_wrench_S)}};
  return j.dump(2);
}

std::string probe_ft_rdt_text(const ProbeFtRdtResult& r) {
  char buf[1024];
  const auto& c = r.counters;
  const auto& w = r.mean_wrench_S;
  std::snprintf(buf, sizeof buf,
                "dualarm probe ft --rdt %s: %s\n"
                "  samples      %llu in %.3f s = %.1f Hz, longest gap %.2f ms\n"
                "  loss         %llu lost (%.3f %%), %llu out of order, %llu malformed, %llu foreign, %llu restarts\n"
                "  status       0x%08x%s%s%s\n"
                "  mean force   %8.3f %8.3f %8.3f N\n"
                "  mean torque  %8.4f %8.4f %8.4f N m\n",
                r.sensor.c_str(), r.timed_out ? "TIMED OUT" : "ok", static_cast<unsigned long long>(r.samples),
                r.elapsed_s, r.rate_hz, r.max_gap_ms, static_cast<unsigned long long>(c.lost), 100.0 * r.loss_ratio,
                static_cast<unsigned long long>(c.out_of_order), static_cast<unsigned long long>(c.malformed),
                static_cast<unsigned long long>(c.foreign), static_cast<unsigned long long>(c.restarts),
                r.last_status.raw, r.last_status.error ? " ERROR" : "", r.last_status.saturation ? " SATURATED" : "",
                r.last_status.monitor_latched ? " MONITOR-LATCHED" : "", w[3], w[4], w[5], w[0], w[1], w[2]);
  return buf;
}

std::string hsc_status_names(std::uint32_t status) {
  static constexpr std::pair<std::uint32_t, const char*> kBits[] = {
      {drivers::kHscStatusServoOn, "servo_on"},
      {drivers::kHscStatusHscActive, "hsc_active"},
      {drivers::kHscStatusError, "error"},
      {drivers::kHscStatusEstop, "estop"},
      {drivers::kHscStatusHold, "hold"},
      {drivers::kHscStatusLimit, "limit"},
      {drivers::kHscStatusCommandTimeout, "command_timeout"}};
  std::string s;
  for (const auto& [bit, name] : kBits) {
    if ((status & bit) == 0) continue;
    if (!s.empty()) s.push_back(',');
    s.append(name);
  }
  return s.empty() ? "none" : s;
}

ProbeRobotResult probe_robot(const ProbeRobotOptions& o) {
  if (!(o.duration_s > 0.0) || !(o.period_s > 0.0))
    throw std::invalid_argument("--duration-s and the period must be > 0");
  drivers::HscLinkConfig lc;
  lc.local = o.local;
  lc.robot = o.robot;
  drivers::HscRobotLink link(lc);
  link.connect(o.connect_timeout_s);  // SESSION_START keep-alives; throws naming the robot

  ProbeRobotResult r;
  r.robot = drivers::to_string(o.robot);
  const auto period_ns = static_cast<std::int64_t>(o.period_s * 1e9);
  const std::int64_t t0 = drivers::monotonic_ns();
  std::int64_t deadline = t0;
  const std::uint64_t accepted0 = link.counters().accepted;
  control::JointMeasurement m;
  while (static_cast<double>(deadline - t0) * 1e-9 < o.duration_s) {
    deadline += period_ns;
    sleep_until_ns(deadline);
    (void)link.read(m);
    if (link.have_state()) {
      for (double d : link.last_state().applied_dq_rad)
        r.max_applied_increment_rad = std::max(r.max_applied_increment_rad, std::abs(d));
    }
    if (link.send_keepalive() == control::LinkStatus::kOk) ++r.keepalives_sent;  // never motion
  }
  sleep_until_ns(drivers::monotonic_ns() + 2 * period_ns);
  (void)link.read(m);
  r.counters = link.counters();
  r.round_trip = link.round_trip();
  r.states = r.counters.accepted - accepted0;
  r.state_rate_hz = static_cast<double>(r.states) / o.duration_s;
  r.link_state = link_state_name(link.link_state());
  r.status = link.last_state().status;
  r.alarm_code = link.last_state().alarm_code;
  r.q_rad = link.last_state().q_rad;
  return r;
}

std::string probe_robot_json(const ProbeRobotResult& r) {
  const auto& c = r.counters;
  const bool alarm = (r.status & (drivers::kHscStatusError | drivers::kHscStatusEstop)) != 0;
  // "missed" (no state in the very last period) is not a failure; loss or a dropped session is.
  const bool link_ok = r.link_state == "ok" || r.link_state == "missed";
  nlohmann::json j = {
      {"status", !link_ok ? "link_" + r.link_state : (alarm ? "robot_alarm" : "ok")},
      {"robot", r.robot},
      {"keepalives_sent", r.keepalives_sent},
      {"states", r.states},
      {"state_rate_hz", r.state_rate_hz},
      {"round_trip_us",
       {{"mean", r.round_trip.mean_us()},
        {"min", r.round_trip.min_us},
        {"max", r.round_trip.max_us},
        {"count", r.round_trip.count}}},
      {"lost", c.lost},
      {"missed_cycles", c.missed_cycles},
      {"duplicates", c.duplicates},
      {"old", c.old},
      {"malformed", c.malformed},
      {"foreign", c.foreign},
      {"link_state", r.link_state},
      {"robot_status", {{"raw", r.status}, {"bits", hsc_status_names(r.status)}, {"alarm_code", r.alarm_code}}},
      {"q_rad", r.q_rad},
      {"max_applied_increment_rad", r.max_applied_increment_rad}};
  return j.dump(2);
}

std::string probe_robot_text(const ProbeRobotResult& r) {
  std::string s;
  char buf[512];
  const auto& c = r.counters;
  std::snprintf(
      buf, sizeof buf,
      "dualarm probe robot --hsc %s: link %s\n"
      "  keep-alives  %llu sent (no motion), %llu states = %.1f Hz\n"
      "  round trip   mean %.0f us, min %.0f us, max %.0f us (%llu)\n"
      "  loss         %llu lost, %llu missed cycles, %llu duplicates, %llu old, %llu malformed, %llu foreign\n"
      "  robot status 0x%08x (%s), alarm %u\n  q [rad]     ",
      r.robot.c_str(), r.link_state.c_str(), static_cast<unsigned long long>(r.keepalives_sent),
      static_cast<unsigned long long>(r.states), r.state_rate_hz, r.round_trip.mean_us(), r.round_trip.min_us,
      r.round_trip.max_us, static_cast<unsigned long long>(r.round_trip.count), static_cast<unsigned long long>(c.lost),
      static_cast<unsigned long long>(c.missed_cycles), static_cast<unsigned long long>(c.duplicates),
      static_cast<unsigned long long>(c.old), static_cast<unsigned long long>(c.malformed),
      static_cast<unsigned long long>(c.foreign), r.status, hsc_status_names(r.status).c_str(), r.alarm_code);
  s = buf;
  for (double q : r.q_rad) {
    std::snprintf(buf, sizeof buf, " %.4f", q);
    s.append(buf);
  }
  s.push_back('\n');
  return s;
}

}  // namespace dualarm::tools

#pragma once
/// @file `dualarm doctor`: checks a host for running the 500 Hz cycle (PREEMPT_RT kernel,
/// privileges, CPU isolation, interrupts, the robot's NIC and the CAN bus, a short jitter run)
/// and says, per check, pass / warn / fail / skip, what it found and the fix.
///
/// The checks are functions over DoctorInputs: a root prefix under which every /sys, /proc, /etc
/// and /dev path is read (so tests give a fake tree) and HostCalls, the things that are not files
/// (uname, getrlimit, a SCHED_FIFO probe, an mlockall probe, interface flags, AF_CAN, the CAN
/// link details), each a std::function the tests replace. Start-up tool: allocates, never on the
/// cycle.

#include <dualarm/tools/jitter.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::tools {

/// Outcome of one check.
enum class CheckStatus {
  kPass,
  kWarn,
  kFail,
  kSkip,  ///< could not be checked here; counts as a warning only if the user asked for it
};

/// @return "pass", "warn", "fail" or "skip".
[[nodiscard]] const char* to_string(CheckStatus status) noexcept;

/// One line of the report.
struct CheckResult {
  std::string id;  ///< "group.name", e.g. "kernel.preempt_rt"
  CheckStatus status = CheckStatus::kSkip;
  std::string found;       ///< what was found, one line
  std::string fix;         ///< how to fix it; empty on pass
  bool requested = false;  ///< a skip of something the user asked for (a named device) warns
  std::string device;      ///< the interface a device check is about ("eth1", "can0"); empty otherwise
};

/// A resource limit as getrlimit() gives it; kUnlimited stands for RLIM_INFINITY.
struct Rlimit {
  static constexpr std::uint64_t kUnlimited = ~std::uint64_t{0};
  std::uint64_t soft = 0;
  std::uint64_t hard = 0;
};

/// A network interface's state from SIOCGIFFLAGS.
struct InterfaceFlags {
  bool up = false;       ///< IFF_UP: administratively up
  bool running = false;  ///< IFF_RUNNING: carrier / operational
};

/// A CAN interface's settings (`ip -details link show`): bitrate 0 = no bit timing (vcan).
struct CanLinkInfo {
  std::uint32_t bitrate = 0;     ///< [bit/s]
  std::uint32_t restart_ms = 0;  ///< [ms] automatic restart after bus-off; 0 = never
  std::string state;             ///< "ERROR-ACTIVE", "BUS-OFF", ... (may be empty)
};

/// The host facts that are not files. Each returns errno (0 = it worked) or a value.
struct HostCalls {
  std::function<std::string()> uname_version;       ///< `uname -v`
  std::function<std::string()> uname_release;       ///< `uname -r`
  std::function<Rlimit(int resource)> get_rlimit;   ///< RLIMIT_RTPRIO, RLIMIT_MEMLOCK
  std::function<int(int priority)> try_sched_fifo;  ///< SCHED_FIFO at P on a throwaway thread
  std::function<int()> try_mlockall;                ///< mlockall(MCL_CURRENT), then undone
  std::function<std::optional<InterfaceFlags>(const std::string&)> interface_flags;  ///< nullopt: none
  std::function<bool()> af_can_available;                                       ///< socket(PF_CAN, SOCK_RAW, CAN_RAW)
  std::function<std::optional<CanLinkInfo>(const std::string&)> can_link_info;  ///< nullopt: unknown
};

/// The real calls on this host.
[[nodiscard]] HostCalls real_host_calls();

/// Where the checks read from.
struct DoctorInputs {
  std::string root = "/";               ///< prefix for every file path (a fake tree in tests)
  HostCalls calls = real_host_calls();  ///< the non-file facts
};

/// What the user configured.
struct DoctorOptions {
  int priority = 80;        ///< SCHED_FIFO priority of the cycle (the executive's default)
  int cpu = -1;             ///< the cycle CPU; -1 = not given
  std::string robot_iface;  ///< the NIC that faces the robot; empty = not given
  /// The wrists' CAN interfaces (one, or one per wrist); empty = not given. Each gets its own
  /// can.* and interrupts.can_* lines (CheckResult::device names it).
  std::vector<std::string> can_ifaces;
  /// The run configuration the values came from (`--config`), or empty. With it, an interface
  /// the configuration does not name is a requested skip that says so (not "no option given").
  std::string config_path;
  /// The configuration's F/T transport ("rdt", "can"), or empty: with "rdt" there is no CAN bus.
  std::string ft_transport;
  double jitter_s = 5.0;          ///< [s] length of the jitter run; 0 = skip it
  std::int64_t period_us = 2000;  ///< [us] the cycle period for the jitter run
  double budget_p99_us = 100.0;   ///< [us] wake latency p99 must be <= this
  double budget_max_us = 500.0;   ///< [us] wake latency max must be <= this
};

/// A setting of the installed dualarm.service as systemd would apply it: the unit file first
/// found in /etc/systemd/system, /run/systemd/system, /usr/local/lib/systemd/system,
/// /usr/lib/systemd/system, /lib/systemd/system (under the root), then its drop-ins
/// (`dualarm.service.d/*.conf` in any of them, `systemctl edit dualarm`) in file-name order;
/// the last assignment wins.
struct UnitSetting {
  std::string unit;                  ///< the unit file found; empty = none installed
  std::optional<std::string> value;  ///< the effective value; nullopt = not set
  std::string source;                ///< the file the value came from
};
[[nodiscard]] UnitSetting unit_setting(const DoctorInputs& in, const std::string& key);

/// The processes holding /dev/cpu_dma_latency open (from /proc/PID/fd links), as "PID (comm)".
[[nodiscard]] std::vector<std::string> cpu_dma_latency_holders(const DoctorInputs& in);

/// The path `p` (absolute, e.g. "/proc/cmdline") under `root`.
[[nodiscard]] std::string under_root(const std::string& root, const std::string& p);

/// A CPU list as the kernel writes it ("0-3,8,10-11"), optionally after flags as in
/// `isolcpus=managed_irq,domain,2-3`. @return the CPUs, sorted; empty for an empty list.
/// @throws std::invalid_argument on a malformed list.
[[nodiscard]] std::vector<int> parse_cpu_list(const std::string& text);

// The checks, one function per group. Each returns one or more results.
[[nodiscard]] std::vector<CheckResult> check_kernel(const DoctorInputs& in, const DoctorOptions& opt);
[[nodiscard]] std::vector<CheckResult> check_privileges(const DoctorInputs& in, const DoctorOptions& opt);
[[nodiscard]] std::vector<CheckResult> check_cpus(const DoctorInputs& in, const DoctorOptions& opt);
[[nodiscard]] std::vector<CheckResult> check_interrupts(const DoctorInputs& in, const DoctorOptions& opt);
[[nodiscard]] std::vector<CheckResult> check_network(const DoctorInputs& in, const DoctorOptions& opt);

/// Judges a jitter run against the budget: fail if any deadline was missed or p99 is over
/// budget, warn if only the max is over budget, else pass.
[[nodiscard]] CheckResult judge_jitter(const JitterReport& report, const DoctorOptions& opt);

/// The whole report.
struct DoctorReport {
  std::vector<CheckResult> checks;
  std::optional<JitterReport> jitter;  ///< set when the jitter run was made
  [[nodiscard]] int count(CheckStatus status) const noexcept;
  /// 0 all pass (skips of what was not asked for included), 1 warnings only (a skip of a
  /// requested device counts as one), 2 any failure.
  [[nodiscard]] int exit_status() const noexcept;
};

/// @return the exit status for `checks` (the rule of DoctorReport::exit_status()).
[[nodiscard]] int doctor_exit_status(const std::vector<CheckResult>& checks) noexcept;

/// Runs every check; the jitter run (idle payload, run_jitter() with opt.priority and opt.cpu)
/// only if opt.jitter_s > 0. `log` receives the jitter run's warnings (may be null).
[[nodiscard]] DoctorReport run_doctor(const DoctorInputs& in, const DoctorOptions& opt, std::FILE* log);

/// One line per check, then a summary line.
[[nodiscard]] std::string format_doctor_text(const DoctorReport& report, const DoctorInputs& in,
                                             const DoctorOptions& opt);
/// A JSON object: settings, checks (id, status, found, fix, requested), summary, exit_status.
[[nodiscard]] std::string format_doctor_json(const DoctorReport& report, const DoctorInputs& in,
                                             const DoctorOptions& opt);

}  // namespace dualarm::tools

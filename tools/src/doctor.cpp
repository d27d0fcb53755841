#include <dualarm/tools/doctor.hpp>

#include <linux/can.h>
#include <net/if.h>
#include <pthread.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

namespace fs = std::filesystem;

std::string errno_text(int error) { return std::system_category().message(error); }

std::string trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b])) != 0) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1])) != 0) --e;
  return s.substr(b, e - b);
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// A file under the root, trimmed; nullopt if it cannot be read.
std::optional<std::string> read_text(const DoctorInputs& in, const std::string& p) {
  std::ifstream f(under_root(in.root, p));
  if (!f) return std::nullopt;
  std::ostringstream o;
  o << f.rdbuf();
  return trim(o.str());
}

bool path_exists(const DoctorInputs& in, const std::string& p) {
  std::error_code ec;
  return fs::exists(under_root(in.root, p), ec);
}

std::vector<std::string> list_dir(const DoctorInputs& in, const std::string& p) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(under_root(in.root, p), ec), end; !ec && it != end; it.increment(ec)) {
    names.push_back(it->path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool all_digits(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; });
}

std::string join_cpus(const std::vector<int>& cpus) {
  if (cpus.empty()) return "none";
  std::string out;
  for (std::size_t i = 0; i < cpus.size(); ++i) {
    if (i > 0) out.append(",");
    out.append(std::to_string(cpus[i]));
  }
  return out;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out.append(out.empty() ? "" : ",").append(n);
  return out;
}

bool has_cpu(const std::vector<int>& cpus, int cpu) { return std::binary_search(cpus.begin(), cpus.end(), cpu); }

bool covers(const std::vector<int>& outer, const std::vector<int>& inner) {
  return std::includes(outer.begin(), outer.end(), inner.begin(), inner.end());
}

// pass < warn < fail; a skip is treated as pass here (callers set skips explicitly).
int severity(CheckStatus s) {
  switch (s) {
    case CheckStatus::kFail: return 2;
    case CheckStatus::kWarn: return 1;
    default: return 0;
  }
}
CheckStatus worst(CheckStatus a, CheckStatus b) { return severity(b) > severity(a) ? b : a; }

CheckResult make(std::string id, CheckStatus status, std::string found, std::string fix = {}, bool requested = false) {
  return CheckResult{std::move(id), status, std::move(found), std::move(fix), requested, {}};
}

// `key=value` of the kernel command line; nullopt if the key is absent.
std::optional<std::string> cmdline_value(const std::string& cmdline, const std::string& key) {
  std::istringstream s(cmdline);
  std::string token;
  std::optional<std::string> value;
  while (s >> token) {
    if (token == "--") break;                                                  // the rest goes to init
    if (token.rfind(key + "=", 0) == 0) value = token.substr(key.size() + 1);  // the last one wins
  }
  return value;
}

std::string rlimit_text(std::uint64_t v) { return v == Rlimit::kUnlimited ? "unlimited" : std::to_string(v); }

// The unit directories in systemd's order of precedence (the first that has dualarm.service
// provides it; drop-ins from every directory's dualarm.service.d apply on top).
constexpr std::array<const char*, 5> kUnitDirs{"/etc/systemd/system", "/run/systemd/system",
                                               "/usr/local/lib/systemd/system", "/usr/lib/systemd/system",
                                               "/lib/systemd/system"};

// The last `key=` line of one unit file (systemd: a later assignment overrides an earlier one).
std::optional<std::string> last_assignment(const DoctorInputs& in, const std::string& file, const std::string& key) {
  std::ifstream f(under_root(in.root, file));
  std::optional<std::string> value;
  std::string line;
  while (std::getline(f, line)) {
    const std::string t = trim(line);
    if (t.rfind(key + "=", 0) == 0) value = trim(t.substr(key.size() + 1));
  }
  return value;
}

}  // namespace

UnitSetting unit_setting(const DoctorInputs& in, const std::string& key) {
  UnitSetting out;
  for (const char* dir : kUnitDirs) {
    const std::string unit = std::string(dir) + "/dualarm.service";
    if (!path_exists(in, unit)) continue;
    out.unit = unit;
    if (auto v = last_assignment(in, unit, key)) {
      out.value = std::move(v);
      out.source = unit;
    }
    break;
  }
  if (out.unit.empty()) return out;  // no unit installed: its drop-ins do nothing
  // Drop-ins: by file name across all directories (a name in an earlier directory hides the same
  // name in a later one), applied in lexical order; the last assignment wins.
  std::map<std::string, std::string> dropins;
  for (const char* dir : kUnitDirs) {
    const std::string d = std::string(dir) + "/dualarm.service.d";
    for (const std::string& name : list_dir(in, d)) {
      if (name.size() > 5 && name.substr(name.size() - 5) == ".conf") dropins.emplace(name, d + "/" + name);
    }
  }
  for (const auto& [name, file] : dropins) {
    if (auto v = last_assignment(in, file, key)) {
      out.value = std::move(v);
      out.source = file;
    }
  }
  return out;
}

std::vector<std::string> cpu_dma_latency_holders(const DoctorInputs& in) {
  std::vector<std::string> out;
  for (const std::string& pid : list_dir(in, "/proc")) {
    if (!all_digits(pid)) continue;
    for (const std::string& fd : list_dir(in, "/proc/" + pid + "/fd")) {
      std::error_code ec;
      const fs::path target = fs::read_symlink(under_root(in.root, "/proc/" + pid + "/fd/" + fd), ec);
      if (ec || target != "/dev/cpu_dma_latency") continue;
      out.push_back(pid + " (" + read_text(in, "/proc/" + pid + "/comm").value_or("?") + ")");
      break;
    }
  }
  return out;
}

namespace {

// rtprio / memlock lines of limits.conf and limits.d, and the service unit's Limit* lines.
std::string limit_sources(const DoctorInputs& in, const std::string& item, const std::string& unit_key,
                          const UnitSetting& unit) {
  std::vector<std::string> files{"/etc/security/limits.conf"};
  for (const std::string& name : list_dir(in, "/etc/security/limits.d")) {
    if (name.size() > 5 && name.substr(name.size() - 5) == ".conf") files.push_back("/etc/security/limits.d/" + name);
  }
  std::string out;
  for (const std::string& file : files) {
    std::ifstream f(under_root(in.root, file));
    std::string line;
    while (std::getline(f, line)) {
      const std::string t = trim(line);
      if (t.empty() || t[0] == '#') continue;
      std::istringstream fields(t);
      std::string domain, type, what, value;
      if ((fields >> domain >> type >> what >> value) && what == item) {
        out.append("; ")
            .append(file)
            .append(": ")
            .append(domain)
            .append(" ")
            .append(type)
            .append(" ")
            .append(what)
            .append(" ")
            .append(value);
      }
    }
  }
  if (unit.value) out.append("; ").append(unit.source).append(": ").append(unit_key).append("=").append(*unit.value);
  if (out.empty())
    return "; no " + item + " line in limits.conf / limits.d, no " + unit_key + "= in an installed dualarm.service";
  return out;
}

// The limit an installed unit's setting gives, if any ("infinity" -> kUnlimited).
std::optional<std::uint64_t> unit_limit(const UnitSetting& u) {
  if (!u.value) return std::nullopt;
  if (*u.value == "infinity") return Rlimit::kUnlimited;
  if (all_digits(*u.value)) return std::stoull(*u.value);
  return std::nullopt;
}

// Online CPUs, or nullopt if unknown.
std::optional<std::vector<int>> online_cpus(const DoctorInputs& in) {
  const auto text = read_text(in, "/sys/devices/system/cpu/online");
  if (!text) return std::nullopt;
  try {
    return parse_cpu_list(*text);
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

struct Isolation {
  std::vector<int> isolcpus, nohz_full, rcu_nocbs;
  std::string text;  // what was found, for the report
};

std::vector<int> cpu_list_or_empty(const std::optional<std::string>& text) {
  if (!text || *text == "(null)") return {};
  try {
    return parse_cpu_list(*text);
  } catch (const std::invalid_argument&) {
    return {};
  }
}

Isolation read_isolation(const DoctorInputs& in) {
  Isolation iso;
  const std::string cmdline = read_text(in, "/proc/cmdline").value_or("");
  const auto iso_arg = cmdline_value(cmdline, "isolcpus");
  const auto nohz_arg = cmdline_value(cmdline, "nohz_full");
  const auto rcu_arg = cmdline_value(cmdline, "rcu_nocbs");
  // The kernel's effective sets where it publishes them; the command line otherwise.
  const auto iso_sys = read_text(in, "/sys/devices/system/cpu/isolated");
  const auto nohz_sys = read_text(in, "/sys/devices/system/cpu/nohz_full");
  iso.isolcpus = iso_sys ? cpu_list_or_empty(iso_sys) : cpu_list_or_empty(iso_arg);
  iso.nohz_full = nohz_sys ? cpu_list_or_empty(nohz_sys) : cpu_list_or_empty(nohz_arg);
  iso.rcu_nocbs = cpu_list_or_empty(rcu_arg);
  iso.text = "isolated " + join_cpus(iso.isolcpus) + ", nohz_full " + join_cpus(iso.nohz_full) + ", rcu_nocbs " +
             join_cpus(iso.rcu_nocbs) + " (/proc/cmdline: isolcpus=" + iso_arg.value_or("-") +
             " nohz_full=" + nohz_arg.value_or("-") + " rcu_nocbs=" + rcu_arg.value_or("-") + ")";
  return iso;
}

std::string cpu_dir(int cpu) { return "/sys/devices/system/cpu/cpu" + std::to_string(cpu); }

// IRQ numbers of an interface: its device's MSI vectors or legacy IRQ, plus /proc/interrupts
// lines naming it (e.g. "eth0-TxRx-0").
std::vector<int> interface_irqs(const DoctorInputs& in, const std::string& iface) {
  std::set<int> irqs;
  const std::string dev = "/sys/class/net/" + iface + "/device";
  for (const std::string& name : list_dir(in, dev + "/msi_irqs")) {
    if (all_digits(name)) irqs.insert(std::stoi(name));
  }
  if (const auto legacy = read_text(in, dev + "/irq"); legacy && all_digits(*legacy) && *legacy != "0") {
    irqs.insert(std::stoi(*legacy));
  }
  // A virtio NIC (a VM): the device is virtioN under a PCI function that holds the MSI vectors,
  // and /proc/interrupts names them "virtioN-input.0", "virtioN-output.0", ...
  std::string virtio;
  {
    std::error_code ec;
    const fs::path real = fs::canonical(under_root(in.root, dev), ec);
    if (!ec && real.filename().string().rfind("virtio", 0) == 0) {
      virtio = real.filename().string();
      for (fs::directory_iterator it(real.parent_path() / "msi_irqs", ec), end; !ec && it != end; it.increment(ec)) {
        if (all_digits(it->path().filename().string())) irqs.insert(std::stoi(it->path().filename().string()));
      }
    }
  }
  std::ifstream f(under_root(in.root, "/proc/interrupts"));
  std::string line;
  while (std::getline(f, line)) {
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string number = trim(line.substr(0, colon));
    if (!all_digits(number)) continue;
    std::istringstream fields(line.substr(colon + 1));
    std::string field;
    while (fields >> field) {
      // The device name is the last field; match it whole or as "iface-..." / "iface:...".
      if (field == iface || field.rfind(iface + "-", 0) == 0 || field.rfind(iface + ":", 0) == 0 ||
          (!virtio.empty() && field.rfind(virtio + "-", 0) == 0)) {
        irqs.insert(std::stoi(number));
      }
    }
  }
  return {irqs.begin(), irqs.end()};
}

struct IrqThread {
  int pid = 0;
  std::string comm;
  int rt_priority = 0;
  int policy = 0;
};

// Kernel threads "irq/N-name" serving `irqs`, with their real-time priority (/proc/PID/stat).
std::vector<IrqThread> irq_threads(const DoctorInputs& in, const std::vector<int>& irqs) {
  std::vector<IrqThread> out;
  for (const std::string& pid : list_dir(in, "/proc")) {
    if (!all_digits(pid)) continue;
    const auto comm = read_text(in, "/proc/" + pid + "/comm");
    if (!comm || comm->rfind("irq/", 0) != 0) continue;
    const std::size_t dash = comm->find('-', 4);
    const std::string number = comm->substr(4, dash == std::string::npos ? std::string::npos : dash - 4);
    if (!all_digits(number) || std::find(irqs.begin(), irqs.end(), std::stoi(number)) == irqs.end()) continue;
    const auto stat = read_text(in, "/proc/" + pid + "/stat");
    if (!stat) continue;
    const std::size_t paren = stat->rfind(')');
    if (paren == std::string::npos) continue;
    std::istringstream fields(stat->substr(paren + 1));
    std::vector<std::string> f;
    std::string field;
    while (fields >> field) f.push_back(field);
    // Fields after "(comm)" start at field 3 (state); rt_priority is field 40, policy 41.
    if (f.size() < 39 || !all_digits(f[37]) || !all_digits(f[38])) continue;
    out.push_back(IrqThread{std::stoi(pid), *comm, std::stoi(f[37]), std::stoi(f[38])});
  }
  return out;
}

std::string cycle_cpu_text(const DoctorOptions& opt) {
  return opt.cpu >= 0 ? std::to_string(opt.cpu) : std::string("(not given)");
}

// Why a device check has no interface to look at: no option given (not counted), or the run
// configuration names none (counted as a warning: the configuration should name it), or the
// configuration has no such device (F/T over RDT: no CAN bus; not counted).
struct Unnamed {
  std::string found;
  std::string fix;
  bool requested = false;
};
Unnamed unnamed(const DoctorOptions& opt, bool can, const std::string& option) {
  if (opt.config_path.empty()) return {"no " + option + " given", "", false};
  const std::string cfg = "the run configuration " + opt.config_path;
  if (can && opt.ft_transport != "can") {
    return {cfg + " reads the F/T sensors over " +
                (opt.ft_transport == "rdt" ? std::string("RDT (UDP)") : opt.ft_transport) + ": no CAN bus to check",
            "", false};
  }
  if (can)
    return {cfg + " names no CAN interface (ft.left.interface, ft.right.interface)",
            "name it there, or give --can-iface", true};
  return {cfg + " names no robot NIC (robot.hsc.interface)",
          "add robot.hsc.interface: NAME (the NIC that faces the robot) to it, or give --robot-iface", true};
}

// Sets `device` on the results from `from` on.
void tag_device(std::vector<CheckResult>& out, std::size_t from, const std::string& device) {
  for (std::size_t i = from; i < out.size(); ++i) out[i].device = device;
}

// The affinity and IRQ-thread checks for one interface.
void check_device_irqs(const DoctorInputs& in, const DoctorOptions& opt, const std::string& label,
                       const std::string& iface, const std::string& option, std::vector<CheckResult>& out) {
  const std::string aff_id = "interrupts." + label + "_affinity";
  const std::string thr_id = "interrupts." + label + "_irq_thread";
  if (iface.empty()) {
    const Unnamed u = unnamed(opt, label == "can", option);
    out.push_back(make(aff_id, CheckStatus::kSkip, u.found, u.fix, u.requested));
    out.push_back(make(thr_id, CheckStatus::kSkip, u.found, u.fix, u.requested));
    return;
  }
  if (!path_exists(in, "/sys/class/net/" + iface)) {
    const std::string why = "no interface " + iface + " (no /sys/class/net/" + iface + ")";
    out.push_back(make(aff_id, CheckStatus::kSkip, why, "check the name (`ip link`)", true));
    out.push_back(make(thr_id, CheckStatus::kSkip, why, "check the name (`ip link`)", true));
    return;
  }
  const std::vector<int> irqs = interface_irqs(in, iface);
  if (irqs.empty()) {
    const std::string why = "no IRQ found for " + iface + " (no /sys/class/net/" + iface +
                            "/device/{msi_irqs,irq}, no /proc/interrupts line naming it:"
                            " a virtual device, or the driver names its IRQs otherwise)";
    out.push_back(make(aff_id, CheckStatus::kSkip, why, "check /proc/interrupts by hand", true));
    out.push_back(make(thr_id, CheckStatus::kSkip, why, "check `ps -eLo pid,rtprio,comm | grep irq/` by hand", true));
    return;
  }
  // Affinity.
  std::string found;
  std::vector<int> on_cycle_cpu;
  std::map<int, std::vector<int>> affinity;
  for (int irq : irqs) {
    const auto text = read_text(in, "/proc/irq/" + std::to_string(irq) + "/smp_affinity_list");
    std::vector<int> cpus = cpu_list_or_empty(text);
    affinity[irq] = cpus;
    found.append(found.empty() ? "" : ", ")
        .append("IRQ ")
        .append(std::to_string(irq))
        .append(" -> CPU ")
        .append(text ? join_cpus(cpus) : std::string("?"));
    if (opt.cpu >= 0 && (!text || has_cpu(cpus, opt.cpu))) on_cycle_cpu.push_back(irq);
  }
  if (opt.cpu < 0) {
    out.push_back(make(aff_id, CheckStatus::kSkip, found + "; no --cpu given to compare with",
                       "give the cycle CPU (--cpu)", true));
  } else if (!on_cycle_cpu.empty()) {
    out.push_back(make(aff_id, CheckStatus::kWarn,
                       found + "; IRQ " + join_cpus(on_cycle_cpu) + " may run on the cycle CPU " + cycle_cpu_text(opt),
                       "echo HOUSEKEEPING_CPU > /proc/irq/N/smp_affinity_list for each (and keep irqbalance off "
                       "those IRQs: IRQBALANCE_BANNED_CPULIST)"));
  } else {
    out.push_back(make(aff_id, CheckStatus::kPass, found + "; none on the cycle CPU " + cycle_cpu_text(opt)));
  }
  // IRQ threads.
  const std::vector<IrqThread> threads = irq_threads(in, irqs);
  if (threads.empty()) {
    out.push_back(
        make(thr_id, CheckStatus::kSkip,
             "no irq/N-" + iface + " thread: interrupts are not threaded here (not PREEMPT_RT, no threadirqs)",
             "boot a PREEMPT_RT kernel (docs/realtime.md)", true));
    return;
  }
  CheckStatus status = CheckStatus::kPass;
  std::string tfound;
  std::string fix;
  for (const IrqThread& t : threads) {
    tfound.append(tfound.empty() ? "" : ", ")
        .append(t.comm)
        .append(" (pid ")
        .append(std::to_string(t.pid))
        .append(") FIFO ")
        .append(std::to_string(t.rt_priority));
    const int irq = std::stoi(t.comm.substr(4));
    const bool shares_cpu = std::find(on_cycle_cpu.begin(), on_cycle_cpu.end(), irq) != on_cycle_cpu.end();
    if (t.rt_priority <= opt.priority && (shares_cpu || opt.cpu < 0)) {
      status = CheckStatus::kWarn;
      fix.append(fix.empty() ? "" : "; ")
          .append("chrt -f -p ")
          .append(std::to_string(opt.priority + 1))
          .append(" ")
          .append(std::to_string(t.pid));
    }
  }
  tfound.append(" vs the cycle's ").append(std::to_string(opt.priority));
  if (status == CheckStatus::kWarn) {
    tfound.append(opt.cpu < 0 ? "; at or below the cycle (no --cpu: assuming they share its CPU)"
                              : "; at or below the cycle and allowed on its CPU: the cycle can hold up its packets");
    fix.append(" (or move the IRQ off the cycle CPU)");
  } else {
    tfound.append("; above the cycle, or kept off its CPU");
  }
  out.push_back(make(thr_id, status, tfound, fix));
}

// Names that can go on a command line unquoted.
bool safe_iface_name(const std::string& name) {
  return !name.empty() && name.size() < IFNAMSIZ && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
  });
}

std::optional<CanLinkInfo> real_can_link_info(const std::string& iface) {
  if (!safe_iface_name(iface)) return std::nullopt;
  const std::string command = "ip -details -json link show dev " + iface + " 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), &::pclose);
  if (!pipe) return std::nullopt;
  std::string text;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe.get())) > 0) text.append(buffer, n);
  try {
    const auto j = nlohmann::json::parse(text);
    if (!j.is_array() || j.empty()) return std::nullopt;
    const auto& link = j[0];
    CanLinkInfo info;
    if (!link.contains("linkinfo") || !link["linkinfo"].contains("info_data")) return info;  // vcan: no data
    const auto& data = link["linkinfo"]["info_data"];
    if (data.contains("bittiming") && data["bittiming"].contains("bitrate")) {
      info.bitrate = data["bittiming"]["bitrate"].get<std::uint32_t>();
    }
    if (data.contains("restart_ms")) info.restart_ms = data["restart_ms"].get<std::uint32_t>();
    if (data.contains("state")) info.state = data["state"].get<std::string>();
    return info;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

double us(std::int64_t ns) { return static_cast<double>(ns) / 1e3; }
double pct(const LatencyHistogram& h, double p) { return std::min(h.percentile_us(p), us(h.max_ns())); }

}  // namespace

const char* to_string(CheckStatus status) noexcept {
  switch (status) {
    case CheckStatus::kPass: return "pass";
    case CheckStatus::kWarn: return "warn";
    case CheckStatus::kFail: return "fail";
    case CheckStatus::kSkip: return "skip";
  }
  return "unknown";
}

HostCalls real_host_calls() {
  HostCalls c;
  c.uname_version = [] {
    utsname u{};
    return uname(&u) == 0 ? std::string(u.version) : std::string("unknown");
  };
  c.uname_release = [] {
    utsname u{};
    return uname(&u) == 0 ? std::string(u.release) : std::string("unknown");
  };
  c.get_rlimit = [](int resource) {
    rlimit r{};
    Rlimit out;
    if (::getrlimit(static_cast<__rlimit_resource_t>(resource), &r) == 0) {
      out.soft = r.rlim_cur == RLIM_INFINITY ? Rlimit::kUnlimited : static_cast<std::uint64_t>(r.rlim_cur);
      out.hard = r.rlim_max == RLIM_INFINITY ? Rlimit::kUnlimited : static_cast<std::uint64_t>(r.rlim_max);
    }
    return out;
  };
  c.try_sched_fifo = [](int priority) {
    // On a throwaway thread, so the caller's own policy never changes.
    int error = 0;
    std::thread probe([&] {
      sched_param param{};
      param.sched_priority = priority;
      error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    });
    probe.join();
    return error;
  };
  c.try_mlockall = [] {
    if (::mlockall(MCL_CURRENT) != 0) return errno;
    ::munlockall();
    return 0;
  };
  c.interface_flags = [](const std::string& name) -> std::optional<InterfaceFlags> {
    if (name.empty() || name.size() >= IFNAMSIZ) return std::nullopt;
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return std::nullopt;
    ifreq req{};
    std::memcpy(req.ifr_name, name.c_str(), name.size());
    const int rc = ::ioctl(fd, SIOCGIFFLAGS, &req);
    ::close(fd);
    if (rc != 0) return std::nullopt;
    const auto flags = static_cast<unsigned>(static_cast<unsigned short>(req.ifr_flags));
    return InterfaceFlags{(flags & IFF_UP) != 0, (flags & IFF_RUNNING) != 0};
  };
  c.af_can_available = [] {
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) return false;
    ::close(fd);
    return true;
  };
  c.can_link_info = real_can_link_info;
  return c;
}

std::string under_root(const std::string& root, const std::string& p) {
  if (root.empty() || root == "/") return p;
  std::string out = root;
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out + p;
}

std::vector<int> parse_cpu_list(const std::string& text) {
  std::set<int> cpus;
  std::istringstream s(trim(text));
  std::string item;
  const auto number = [&](const std::string& t) {
    if (!all_digits(t) || t.size() > 5) throw std::invalid_argument("bad CPU list \"" + text + "\"");
    return std::stoi(t);
  };
  while (std::getline(s, item, ',')) {
    item = trim(item);
    if (item.empty()) continue;
    if (std::isalpha(static_cast<unsigned char>(item[0])) != 0) continue;  // isolcpus flags: domain, managed_irq
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      cpus.insert(number(item));
      continue;
    }
    const int first = number(item.substr(0, dash));
    const int last = number(item.substr(dash + 1));
    if (last < first) throw std::invalid_argument("bad CPU range \"" + item + "\"");
    for (int c = first; c <= last; ++c) cpus.insert(c);
  }
  return {cpus.begin(), cpus.end()};
}

std::vector<CheckResult> check_kernel(const DoctorInputs& in, const DoctorOptions& /*opt*/) {
  std::vector<CheckResult> out;
  // PREEMPT_RT.
  const auto realtime = read_text(in, "/sys/kernel/realtime");
  const std::string version = in.calls.uname_version();
  const bool rt = (realtime && *realtime == "1") || contains(version, "PREEMPT_RT");
  const std::string found = "/sys/kernel/realtime " + (realtime ? "= " + *realtime : std::string("absent")) +
                            "; uname -r " + in.calls.uname_release() + "; uname -v " + version;
  out.push_back(rt ? make("kernel.preempt_rt", CheckStatus::kPass, found)
                   : make("kernel.preempt_rt", CheckStatus::kFail, found,
                          "boot a PREEMPT_RT kernel (Debian 12: apt install linux-image-rt-amd64; "
                          "mainline >= 6.12: CONFIG_PREEMPT_RT=y), see docs/realtime.md"));
  // High-resolution timers: every CPU's clock event device in high-resolution mode.
  if (const auto timer_list = read_text(in, "/proc/timer_list")) {
    int on = 0;
    int off = 0;
    std::istringstream lines(*timer_list);
    std::string line;
    while (std::getline(lines, line)) {
      if (!contains(line, "hres_active")) continue;
      (trim(line.substr(line.find(':') + 1)) == "1" ? on : off) += 1;
    }
    if (on + off == 0) {
      out.push_back(make("kernel.hrtimers", CheckStatus::kSkip, "/proc/timer_list has no hres_active line"));
    } else if (off == 0) {
      out.push_back(make("kernel.hrtimers", CheckStatus::kPass, "hres_active 1 on " + std::to_string(on) + " CPU(s)"));
    } else {
      out.push_back(make("kernel.hrtimers", CheckStatus::kFail,
                         "hres_active 0 on " + std::to_string(off) + " of " + std::to_string(on + off) + " CPU(s)",
                         "CONFIG_HIGH_RES_TIMERS=y and do not boot with highres=off"));
    }
  } else {
    out.push_back(make("kernel.hrtimers", CheckStatus::kSkip, "/proc/timer_list not readable (needs root)"));
  }
  // Clock source.
  const auto current = read_text(in, "/sys/devices/system/clocksource/clocksource0/current_clocksource");
  const auto available = read_text(in, "/sys/devices/system/clocksource/clocksource0/available_clocksource");
  if (!current) {
    out.push_back(make("kernel.clocksource", CheckStatus::kSkip, "no /sys/devices/system/clocksource/clocksource0"));
  } else if (*current == "tsc") {
    out.push_back(make("kernel.clocksource", CheckStatus::kPass, "tsc"));
  } else {
    out.push_back(make("kernel.clocksource", CheckStatus::kWarn,
                       *current + " (available: " + available.value_or("?") + ")",
                       "on bare metal use tsc (boot with tsc=reliable clocksource=tsc if it is listed); hpet and "
                       "acpi_pm are slow to read; kvm-clock means a VM"));
  }
  return out;
}

std::vector<CheckResult> check_privileges(const DoctorInputs& in, const DoctorOptions& opt) {
  std::vector<CheckResult> out;
  const std::string p = std::to_string(opt.priority);
  const int fifo_error = in.calls.try_sched_fifo(opt.priority);
  if (fifo_error == 0) {
    out.push_back(make("privileges.sched_fifo", CheckStatus::kPass, "SCHED_FIFO priority " + p + " permitted"));
  } else {
    out.push_back(make("privileges.sched_fifo", CheckStatus::kFail,
                       "SCHED_FIFO priority " + p + ": " + errno_text(fifo_error),
                       "run as root (the service does), or RLIMIT_RTPRIO >= " + p +
                           " (limits.conf `@realtime - rtprio " + p + "` or LimitRTPRIO= in the unit)"));
  }
  // RLIMIT_RTPRIO.
  {
    const Rlimit r = in.calls.get_rlimit(RLIMIT_RTPRIO);
    const UnitSetting setting = unit_setting(in, "LimitRTPRIO");
    const std::string found = "RLIMIT_RTPRIO soft " + rlimit_text(r.soft) + ", hard " + rlimit_text(r.hard) +
                              limit_sources(in, "rtprio", "LimitRTPRIO", setting);
    const auto unit = unit_limit(setting);
    const auto need = static_cast<std::uint64_t>(std::max(opt.priority, 0));
    if (r.soft >= need) {
      out.push_back(make("privileges.rlimit_rtprio", CheckStatus::kPass, found));
    } else if (unit && *unit >= need) {
      // The service runs with its own limit, whatever this shell has.
      out.push_back(make("privileges.rlimit_rtprio", CheckStatus::kPass,
                         found + "; below " + p + " in this shell, but the installed service sets enough"));
    } else if (fifo_error == 0) {
      out.push_back(make("privileges.rlimit_rtprio", CheckStatus::kWarn,
                         found + "; below " + p + ", SCHED_FIFO works here through CAP_SYS_NICE (root)",
                         "install the unit (LimitRTPRIO=" + p + ", docs/realtime.md) or `rtprio " + p +
                             "` in limits.conf for a user"));
    } else {
      out.push_back(make("privileges.rlimit_rtprio", CheckStatus::kFail, found + "; below " + p,
                         "LimitRTPRIO=" + p + " in the unit, or `@realtime - rtprio " + p + "` in limits.conf"));
    }
  }
  // RLIMIT_MEMLOCK and mlockall.
  const int mlock_error = in.calls.try_mlockall();
  {
    const Rlimit r = in.calls.get_rlimit(RLIMIT_MEMLOCK);
    const UnitSetting setting = unit_setting(in, "LimitMEMLOCK");
    const std::string found = "RLIMIT_MEMLOCK soft " + rlimit_text(r.soft) + ", hard " + rlimit_text(r.hard) +
                              limit_sources(in, "memlock", "LimitMEMLOCK", setting);
    const auto unit = unit_limit(setting);
    if (r.soft == Rlimit::kUnlimited) {
      out.push_back(make("privileges.rlimit_memlock", CheckStatus::kPass, found));
    } else if (unit && *unit == Rlimit::kUnlimited) {
      out.push_back(make("privileges.rlimit_memlock", CheckStatus::kPass,
                         found + "; finite in this shell, but the installed service sets infinity"));
    } else if (mlock_error == 0) {
      out.push_back(make("privileges.rlimit_memlock", CheckStatus::kWarn,
                         found + "; finite: mlockall works through CAP_IPC_LOCK (root) here",
                         "install the unit (LimitMEMLOCK=infinity, docs/realtime.md) or `memlock unlimited` in "
                         "limits.conf for a user"));
    } else {
      out.push_back(make("privileges.rlimit_memlock", CheckStatus::kFail, found + "; finite",
                         "LimitMEMLOCK=infinity in the unit, or `@realtime - memlock unlimited` in limits.conf"));
    }
  }
  if (mlock_error == 0) {
    out.push_back(make("privileges.mlockall", CheckStatus::kPass, "mlockall(MCL_CURRENT) works"));
  } else {
    out.push_back(make("privileges.mlockall", CheckStatus::kFail, "mlockall(MCL_CURRENT): " + errno_text(mlock_error),
                       "root or CAP_IPC_LOCK, or RLIMIT_MEMLOCK unlimited (LimitMEMLOCK=infinity)"));
  }
  return out;
}

std::vector<CheckResult> check_cpus(const DoctorInputs& in, const DoctorOptions& opt) {
  std::vector<CheckResult> out;
  const Isolation iso = read_isolation(in);
  const std::string c = cycle_cpu_text(opt);
  const std::string boot_fix =
      "boot with isolcpus=managed_irq,domain,N nohz_full=N rcu_nocbs=N (N = the cycle CPU), "
      "see docs/realtime.md";
  // Isolation as such.
  if (iso.isolcpus.empty()) {
    out.push_back(make("cpus.isolation", CheckStatus::kWarn, "no isolated CPU: " + iso.text, boot_fix));
  } else if (!covers(iso.nohz_full, iso.isolcpus) || !covers(iso.rcu_nocbs, iso.isolcpus)) {
    out.push_back(make("cpus.isolation", CheckStatus::kWarn,
                       iso.text + "; nohz_full / rcu_nocbs do not cover every isolated CPU", boot_fix));
  } else {
    out.push_back(make("cpus.isolation", CheckStatus::kPass, iso.text));
  }
  // The cycle CPU.
  const auto online = online_cpus(in);
  if (opt.cpu < 0) {
    out.push_back(make("cpus.cycle_cpu", CheckStatus::kWarn, "no --cpu given: the cycle would not be pinned",
                       "pin the cycle to an isolated CPU (--cpu N; the service's config)"));
  } else if (online && !has_cpu(*online, opt.cpu)) {
    out.push_back(make("cpus.cycle_cpu", CheckStatus::kFail,
                       "CPU " + c + " is not online (online: " + join_cpus(*online) + ")", "choose an online CPU"));
  } else if (!has_cpu(iso.isolcpus, opt.cpu)) {
    out.push_back(make(
        "cpus.cycle_cpu", CheckStatus::kWarn,
        "CPU " + c + " is not isolated (isolated: " + join_cpus(iso.isolcpus) + "): other tasks share it", boot_fix));
  } else if (!has_cpu(iso.nohz_full, opt.cpu) || !has_cpu(iso.rcu_nocbs, opt.cpu)) {
    out.push_back(make("cpus.cycle_cpu", CheckStatus::kWarn,
                       "CPU " + c + " is isolated but not in both nohz_full and rcu_nocbs", boot_fix));
  } else {
    out.push_back(make("cpus.cycle_cpu", CheckStatus::kPass, "CPU " + c + " is isolated, nohz_full and rcu_nocbs"));
  }
  // Frequency governor: the cycle CPU, or every online CPU.
  std::vector<int> cpus;
  if (opt.cpu >= 0) {
    cpus.push_back(opt.cpu);
  } else if (online) {
    cpus = *online;
  }
  std::string gfound;
  bool any_governor = false;
  bool all_performance = true;
  for (int cpu : cpus) {
    const auto g = read_text(in, cpu_dir(cpu) + "/cpufreq/scaling_governor");
    if (!g) continue;
    any_governor = true;
    all_performance = all_performance && *g == "performance";
    gfound.append(gfound.empty() ? "" : ", ").append("CPU ").append(std::to_string(cpu)).append(" ").append(*g);
  }
  if (!any_governor) {
    out.push_back(make("cpus.governor", CheckStatus::kSkip,
                       "no cpufreq/scaling_governor for CPU " + join_cpus(cpus) +
                           " (no frequency-scaling driver here, e.g. a VM): nothing to set"));
  } else if (all_performance) {
    out.push_back(make("cpus.governor", CheckStatus::kPass, gfound));
  } else {
    out.push_back(make("cpus.governor", CheckStatus::kWarn, gfound,
                       "cpupower frequency-set -g performance (or echo performance > "
                       "/sys/devices/system/cpu/cpuN/cpufreq/scaling_governor at boot)"));
  }
  // Deep C-states on the cycle CPU (or CPU 0): kept off by /dev/cpu_dma_latency only while held.
  {
    const int cpu = opt.cpu >= 0 ? opt.cpu : 0;
    std::string deep;
    bool any_state = false;
    for (const std::string& state : list_dir(in, cpu_dir(cpu) + "/cpuidle")) {
      if (state.rfind("state", 0) != 0) continue;
      any_state = true;
      const std::string dir = cpu_dir(cpu) + "/cpuidle/" + state;
      const auto latency = read_text(in, dir + "/latency");
      const auto disabled = read_text(in, dir + "/disable");
      if (!latency || !all_digits(*latency) || std::stoi(*latency) <= 10 || (disabled && *disabled == "1")) continue;
      deep.append(deep.empty() ? "" : ", ")
          .append(read_text(in, dir + "/name").value_or(state))
          .append(" (")
          .append(*latency)
          .append(" us)");
    }
    const bool qos = path_exists(in, "/dev/cpu_dma_latency");
    // Reading the device gives the current PM QoS target [us] (int32): what the holders ask for.
    std::optional<std::int32_t> target;
    if (std::ifstream f(under_root(in.root, "/dev/cpu_dma_latency"), std::ios::binary); f) {
      std::int32_t value = 0;
      if (f.read(reinterpret_cast<char*>(&value), sizeof value)) target = value;
    }
    const std::vector<std::string> holders = cpu_dma_latency_holders(in);
    bool executive = false;
    std::string held;
    for (const std::string& h : holders) {
      executive = executive || contains(h, "(dualarm)");
      held.append(held.empty() ? "; held open by " : ", ").append(h);
    }
    if (executive) held.append(" (the executive)");
    const std::string id = "cpus.cstates";
    const std::string where = "CPU " + std::to_string(cpu);
    const std::string now = target ? "; /dev/cpu_dma_latency now " + std::to_string(*target) + " us" : "";
    const std::string boot_cstate_fix =
        "boot with intel_idle.max_cstate=1 processor.max_cstate=1 (or write 1 to .../cpuidle/stateK/disable), or run "
        "the executive with its cpu_dma_latency step (dualarm jitter and dualarm run do)";
    if (target && *target <= 10) {
      out.push_back(make(id, CheckStatus::kPass,
                         where + (deep.empty() ? std::string(": no enabled deep state") : " deep states " + deep) +
                             now + held + ": held off while that process runs"));
    } else if (!any_state) {
      const std::string driver =
          read_text(in, "/sys/devices/system/cpu/cpuidle/current_driver").value_or("not readable");
      out.push_back(make(id, CheckStatus::kSkip,
                         where + ": no " + cpu_dir(cpu) + "/cpuidle states (cpuidle driver: " + driver +
                             "): the idle states cannot be read here" + now + held));
    } else if (deep.empty()) {
      out.push_back(
          make(id, CheckStatus::kPass, where + ": no enabled idle state with exit latency > 10 us" + now + held));
    } else if (qos && !target) {
      out.push_back(make(
          id, CheckStatus::kWarn,
          where + " deep states " + deep +
              "; /dev/cpu_dma_latency cannot be read (root only): whether a process holds it low is unknown" + held,
          "run dualarm doctor as root (as the service runs), or " + boot_cstate_fix));
    } else if (qos) {
      out.push_back(
          make(id, CheckStatus::kWarn,
               where + " deep states " + deep + now + held +
                   (holders.empty() ? ": kept off only while a process holds /dev/cpu_dma_latency (nobody does now)"
                                    : ": the holders' target is above 10 us"),
               boot_cstate_fix));
    } else {
      out.push_back(make(id, CheckStatus::kWarn, where + " deep states " + deep + "; no /dev/cpu_dma_latency",
                         "boot with intel_idle.max_cstate=1 processor.max_cstate=1 (or write 1 to "
                         ".../cpuidle/stateK/disable for the deep states)"));
    }
  }
  // SMT sibling.
  if (opt.cpu < 0) {
    out.push_back(make("cpus.smt_sibling", CheckStatus::kSkip, "no --cpu given"));
  } else if (const auto siblings_text = read_text(in, cpu_dir(opt.cpu) + "/topology/thread_siblings_list")) {
    std::vector<int> siblings = cpu_list_or_empty(siblings_text);
    siblings.erase(std::remove(siblings.begin(), siblings.end(), opt.cpu), siblings.end());
    if (siblings.empty()) {
      out.push_back(make("cpus.smt_sibling", CheckStatus::kPass, "CPU " + c + " has no SMT sibling"));
    } else if (covers(iso.isolcpus, siblings)) {
      out.push_back(make("cpus.smt_sibling", CheckStatus::kPass,
                         "CPU " + c + " shares its core with CPU " + join_cpus(siblings) + ", isolated too"));
    } else {
      out.push_back(make("cpus.smt_sibling", CheckStatus::kWarn,
                         "CPU " + c + " shares its core with CPU " + join_cpus(siblings) +
                             ", which is not isolated: its work slows the cycle",
                         "isolate the sibling too (isolcpus=...," + join_cpus(siblings) +
                             "), or turn SMT off (nosmt, or echo off > /sys/devices/system/cpu/smt/control)"));
    }
  } else {
    out.push_back(
        make("cpus.smt_sibling", CheckStatus::kSkip, "no " + cpu_dir(opt.cpu) + "/topology/thread_siblings_list"));
  }
  return out;
}

std::vector<CheckResult> check_interrupts(const DoctorInputs& in, const DoctorOptions& opt) {
  std::vector<CheckResult> out;
  check_device_irqs(in, opt, "robot_nic", opt.robot_iface, "--robot-iface", out);
  tag_device(out, 0, opt.robot_iface);
  if (opt.can_ifaces.empty()) check_device_irqs(in, opt, "can", "", "--can-iface", out);
  for (const std::string& iface : opt.can_ifaces) {
    const std::size_t from = out.size();
    check_device_irqs(in, opt, "can", iface, "--can-iface", out);
    tag_device(out, from, iface);
  }
  return out;
}

namespace {

// can.iface and can.bitrate for one interface.
void check_can(const DoctorInputs& in, const std::string& iface, std::vector<CheckResult>& out) {
  const std::string up_fix = "ip link set " + iface + " up type can bitrate 500000 restart-ms 100";
  if (!in.calls.af_can_available()) {
    const std::string why = "no AF_CAN here (socket(PF_CAN, SOCK_RAW, CAN_RAW) fails)";
    out.push_back(
        make("can.iface", CheckStatus::kSkip, why, "modprobe can can_raw (CONFIG_CAN, CONFIG_CAN_RAW)", true));
    out.push_back(make("can.bitrate", CheckStatus::kSkip, why, "modprobe can can_raw", true));
    return;
  }
  const auto flags = in.calls.interface_flags(iface);
  const auto type = read_text(in, "/sys/class/net/" + iface + "/type");
  if (!flags) {
    out.push_back(make("can.iface", CheckStatus::kFail, "no interface " + iface,
                       "check the name (`ip link`) and the CAN adapter's driver"));
  } else if (type && *type != "280") {  // ARPHRD_CAN
    out.push_back(make("can.iface", CheckStatus::kFail, iface + " is not a CAN interface (type " + *type + ")",
                       "name the CAN interface (`ip -details link show type can`)"));
  } else if (!flags->up) {
    out.push_back(make("can.iface", CheckStatus::kFail, iface + " is down", up_fix));
  } else {
    out.push_back(make("can.iface", CheckStatus::kPass, iface + " is up" + (flags->running ? "" : " (not running)")));
  }
  const auto info = flags ? in.calls.can_link_info(iface) : std::nullopt;
  if (!info) {
    out.push_back(make("can.bitrate", CheckStatus::kSkip,
                       "cannot read " + iface + "'s CAN settings (`ip -details -json link show dev " + iface + "`)",
                       "check by hand: ip -details link show " + iface, true));
  } else if (info->bitrate == 0) {
    out.push_back(
        make("can.bitrate", CheckStatus::kSkip, iface + " has no bit timing (a virtual CAN, vcan)", "", true));
  } else {
    CheckStatus status = CheckStatus::kPass;
    std::string found = "bitrate " + std::to_string(info->bitrate) + " bit/s, restart-ms " +
                        std::to_string(info->restart_ms) + (info->state.empty() ? "" : ", state " + info->state);
    std::string fix;
    if (info->bitrate < 250000) {
      status = CheckStatus::kFail;
      found.append("; below 250 kbit/s: one ATI poll (305 bits) does not fit a 2 ms cycle");
      fix = up_fix;
    } else if (info->bitrate < 500000) {
      status = CheckStatus::kWarn;
      found.append("; below 500 kbit/s: one sensor per bus only (docs/protocols.md)");
      fix = up_fix;
    }
    if (info->restart_ms == 0) {
      status = worst(status, CheckStatus::kWarn);
      found.append("; restart-ms 0: a bus-off stays off until restarted by hand");
      fix = up_fix;
    }
    if (info->state == "BUS-OFF") {
      status = CheckStatus::kFail;
      fix = "check wiring and termination, then ip link set " + iface + " type can restart";
    }
    out.push_back(make("can.bitrate", status, found, fix));
  }
}

}  // namespace

std::vector<CheckResult> check_network(const DoctorInputs& in, const DoctorOptions& opt) {
  std::vector<CheckResult> out;
  // The robot-facing NIC.
  if (opt.robot_iface.empty()) {
    const Unnamed u = unnamed(opt, false, "--robot-iface");
    out.push_back(make("network.robot_iface", CheckStatus::kSkip, u.found, u.fix, u.requested));
  } else if (const auto flags = in.calls.interface_flags(opt.robot_iface); !flags) {
    out.push_back(make("network.robot_iface", CheckStatus::kFail, "no interface " + opt.robot_iface,
                       "check the name (`ip link`) and the driver"));
  } else if (!flags->up) {
    out.push_back(make("network.robot_iface", CheckStatus::kFail, opt.robot_iface + " is down",
                       "ip link set " + opt.robot_iface + " up (and configure it at boot)"));
  } else if (!flags->running) {
    out.push_back(make("network.robot_iface", CheckStatus::kFail, opt.robot_iface + " is up but has no carrier",
                       "check the cable and that the robot controller is on"));
  } else {
    out.push_back(make("network.robot_iface", CheckStatus::kPass, opt.robot_iface + " is up and running"));
  }
  // CAN: each interface the wrists use.
  if (opt.can_ifaces.empty()) {
    const Unnamed u = unnamed(opt, true, "--can-iface");
    out.push_back(make("can.iface", CheckStatus::kSkip, u.found, u.fix, u.requested));
    out.push_back(make("can.bitrate", CheckStatus::kSkip, u.found, u.fix, u.requested));
  }
  for (const std::string& iface : opt.can_ifaces) {
    const std::size_t from = out.size();
    check_can(in, iface, out);
    tag_device(out, from, iface);
  }
  out[0].device = opt.robot_iface;  // network.robot_iface
  return out;
}

CheckResult judge_jitter(const JitterReport& report, const DoctorOptions& opt) {
  if (report.refused || !report.stats) {
    return make("jitter.run", CheckStatus::kFail, "no cycle ran: " + report.realtime.first_failure(),
                "fix the failed set-up step");
  }
  const TimingStats& st = *report.stats;
  const double p50 = pct(st.wake, 50);
  const double p99 = pct(st.wake, 99);
  const double max = us(st.wake.max_ns());
  char line[320];
  std::snprintf(line, sizeof line,
                "%llu cycles in %.1f s: wake p50 %.0f us, p99 %.0f us, max %.0f us, misses %llu "
                "(budget p99 <= %.0f us, max <= %.0f us, no miss)",
                static_cast<unsigned long long>(report.cycles), report.elapsed_s, p50, p99, max,
                static_cast<unsigned long long>(st.misses), opt.budget_p99_us, opt.budget_max_us);
  std::string found = line;
  CheckStatus status = CheckStatus::kPass;
  if (st.misses > 0 || p99 > opt.budget_p99_us || report.cycles == 0) {
    status = CheckStatus::kFail;
  } else if (max > opt.budget_max_us) {
    status = CheckStatus::kWarn;
  }
  if (report.realtime.any_failed()) {
    status = worst(status, CheckStatus::kWarn);
    found.append("; set-up step failed: ").append(report.realtime.first_failure());
  }
  return make("jitter.run", status, found,
              status == CheckStatus::kPass ? ""
                                           : "work through the failed checks above; compare with cyclictest "
                                             "(docs/realtime.md)");
}

int DoctorReport::count(CheckStatus status) const noexcept {
  return static_cast<int>(
      std::count_if(checks.begin(), checks.end(), [status](const CheckResult& c) { return c.status == status; }));
}

int doctor_exit_status(const std::vector<CheckResult>& checks) noexcept {
  int exit = 0;
  for (const CheckResult& c : checks) {
    if (c.status == CheckStatus::kFail) return 2;
    if (c.status == CheckStatus::kWarn || (c.status == CheckStatus::kSkip && c.requested)) exit = 1;
  }
  return exit;
}

int DoctorReport::exit_status() const noexcept { return doctor_exit_status(checks); }

DoctorReport run_doctor(const DoctorInputs& in, const DoctorOptions& opt, std::FILE* log) {
  DoctorReport report;
  for (auto* group : {&check_kernel, &check_privileges, &check_cpus, &check_interrupts, &check_network}) {
    std::vector<CheckResult> results = group(in, opt);
    report.checks.insert(report.checks.end(), results.begin(), results.end());
  }
  if (!(opt.jitter_s > 0.0)) {
    report.checks.push_back(make("jitter.run", CheckStatus::kSkip, "--jitter-s 0: no jitter run"));
    return report;
  }
  JitterOptions jo;
  jo.period_ns = opt.period_us * 1000;
  jo.duration_s = opt.jitter_s;
  jo.realtime.priority = opt.priority;
  jo.realtime.cpu = opt.cpu;
  jo.realtime.cpu_dma_latency_us = 0;
  jo.payload_name = "idle";
  jo.log = log;
  jo.progress_interval_s = 0.0;
  if (const std::string reason = validate_jitter_options(jo); !reason.empty()) {
    report.checks.push_back(make("jitter.run", CheckStatus::kFail, "cannot run: " + reason, "fix the option"));
    return report;
  }
  IdlePayload payload;
  try {
    report.jitter = run_jitter(jo, payload);
    report.checks.push_back(judge_jitter(*report.jitter, opt));
  } catch (const std::exception& e) {
    report.checks.push_back(make("jitter.run", CheckStatus::kFail, std::string("run failed: ") + e.what()));
  }
  return report;
}

std::string format_doctor_text(const DoctorReport& report, const DoctorInputs& in, const DoctorOptions& opt) {
  std::string o = "dualarm doctor: priority " + std::to_string(opt.priority) + ", cycle CPU " + cycle_cpu_text(opt) +
                  ", robot iface " + (opt.robot_iface.empty() ? "(none)" : opt.robot_iface) + ", CAN iface " +
                  (opt.can_ifaces.empty() ? "(none)" : join_names(opt.can_ifaces)) + ", root " + in.root +
                  (opt.config_path.empty() ? "" : ", config " + opt.config_path) + "\n";
  int requested_skips = 0;
  for (const CheckResult& c : report.checks) {
    char head[64];
    std::snprintf(head, sizeof head, "%-4s  %-32s ", to_string(c.status), c.id.c_str());
    o.append(head).append(c.found);
    if (!c.fix.empty()) o.append("  | fix: ").append(c.fix);
    o.append("\n");
    if (c.status == CheckStatus::kSkip && c.requested) ++requested_skips;
  }
  o.append("summary: ")
      .append(std::to_string(report.count(CheckStatus::kPass)))
      .append(" pass, ")
      .append(std::to_string(report.count(CheckStatus::kWarn)))
      .append(" warn, ")
      .append(std::to_string(report.count(CheckStatus::kFail)))
      .append(" fail, ")
      .append(std::to_string(report.count(CheckStatus::kSkip)))
      .append(" skip (")
      .append(std::to_string(requested_skips))
      .append(" of a requested device, counted as warnings) -> exit ")
      .append(std::to_string(report.exit_status()))
      .append("\n");
  return o;
}

std::string format_doctor_json(const DoctorReport& report, const DoctorInputs& in, const DoctorOptions& opt) {
  using nlohmann::json;
  json checks = json::array();
  for (const CheckResult& c : report.checks) {
    checks.push_back({{"id", c.id},
                      {"status", to_string(c.status)},
                      {"found", c.found},
                      {"fix", c.fix},
                      {"requested", c.requested},
                      {"device", c.device}});
  }
  json j;
  j["tool"] = "dualarm doctor";
  j["settings"] = {{"root", in.root},
                   {"priority", opt.priority},
                   {"cpu", opt.cpu},
                   {"robot_iface", opt.robot_iface},
                   {"can_ifaces", opt.can_ifaces},
                   {"config", opt.config_path},
                   {"jitter_s", opt.jitter_s},
                   {"period_us", opt.period_us},
                   {"budget_p99_us", opt.budget_p99_us},
                   {"budget_max_us", opt.budget_max_us}};
  j["checks"] = checks;
  j["summary"] = {{"pass", report.count(CheckStatus::kPass)},
                  {"warn", report.count(CheckStatus::kWarn)},
                  {"fail", report.count(CheckStatus::kFail)},
                  {"skip", report.count(CheckStatus::kSkip)}};
  if (report.jitter && report.jitter->stats) {
    const TimingStats& st = *report.jitter->stats;
    j["jitter"] = {{"cycles", report.jitter->cycles},
                   {"misses", st.misses},
                   {"wake_latency_us",
                    {{"p50", pct(st.wake, 50)},
                     {"p99", pct(st.wake, 99)},
                     {"p99_9", pct(st.wake, 99.9)},
                     {"max", us(st.wake.max_ns())}}}};
  }
  j["exit_status"] = report.exit_status();
  return j.dump(2);
}

}  // namespace dualarm::tools

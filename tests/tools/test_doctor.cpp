// `dualarm doctor` against fake hosts (a fake /sys, /proc, /etc, /dev tree and fake HostCalls),
// `dualarm jitter --load` orchestration through a fake load, the UDP flood, and the installed
// systemd unit. No stress-ng, no jitter run longer than 0.1 s.

#include <dualarm/tools/cli.hpp>
#include <dualarm/tools/doctor.hpp>
#include <dualarm/tools/load.hpp>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::sim;
using namespace dualarm::tools;
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const fs::path dir = fs::temp_directory_path() /
                       ("dualarm_doctor_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_all(const fs::path& p) {
  std::ifstream f(p);
  std::ostringstream o;
  o << f.rdbuf();
  return o.str();
}

// /proc/PID/stat with `rt_priority` in field 40 and SCHED_FIFO (1) in field 41.
std::string proc_stat(int pid, const std::string& comm, int rt_priority) {
  std::string s = std::to_string(pid) + " (" + comm + ")";
  for (int field = 3; field <= 52; ++field) {
    s.append(" ").append(field == 3 ? "S" : field == 40 ? std::to_string(rt_priority) : field == 41 ? "1" : "0");
  }
  return s + "\n";
}

// A host on which every check passes: PREEMPT_RT, CPU 1 isolated, eth1 and can0 with threaded
// IRQs above the cycle on CPU 0, limits in place. Tests then break one thing at a time.
class FakeHost {
 public:
  FakeHost() : root_(fresh_dir("root")) {
    in.root = root_.string();
    write("/sys/kernel/realtime", "1\n");
    write("/proc/timer_list", "cpu: 0\n  .hres_active    : 1\ncpu: 1\n  .hres_active    : 1\n");
    write("/sys/devices/system/clocksource/clocksource0/current_clocksource", "tsc\n");
    write("/sys/devices/system/clocksource/clocksource0/available_clocksource", "tsc hpet acpi_pm\n");
    write("/proc/cmdline", "BOOT_IMAGE=/vmlinuz isolcpus=managed_irq,domain,1 nohz_full=1 rcu_nocbs=1 quiet\n");
    write("/sys/devices/system/cpu/online", "0-1\n");
    write("/sys/devices/system/cpu/isolated", "1\n");
    write("/sys/devices/system/cpu/nohz_full", "1\n");
    for (int cpu = 0; cpu < 2; ++cpu) {
      const std::string d = "/sys/devices/system/cpu/cpu" + std::to_string(cpu);
      write(d + "/cpufreq/scaling_governor", "performance\n");
      write(d + "/topology/thread_siblings_list", std::to_string(cpu) + "\n");
      write(d + "/cpuidle/state0/name", "POLL\n");
      write(d + "/cpuidle/state0/latency", "0\n");
      write(d + "/cpuidle/state1/name", "C1\n");
      write(d + "/cpuidle/state1/latency", "1\n");
    }
    write("/dev/cpu_dma_latency", "");
    // eth1: two MSI vectors; can0: a legacy IRQ and a /proc/interrupts line.
    write("/sys/class/net/eth1/device/msi_irqs/40", "msix\n");
    write("/sys/class/net/eth1/device/msi_irqs/41", "msix\n");
    write("/sys/class/net/eth1/type", "1\n");
    write("/sys/class/net/can0/type", "280\n");
    write("/proc/interrupts",
          "           CPU0       CPU1\n  40:   100   0  PCI-MSIX eth1-TxRx-0\n"
          "  41:   100   0  PCI-MSIX eth1-TxRx-1\n  50:   7   0  IO-APIC can0\n");
    irq(40, "0", 90, "eth1");
    irq(41, "0", 90, "eth1");
    irq(50, "0", 90, "can0");
    calls.uname_version = [] { return std::string("#1 SMP PREEMPT_RT Debian 6.1.0-rt"); };
    calls.uname_release = [] { return std::string("6.1.0-27-rt-amd64"); };
    calls.get_rlimit = [this](int resource) { return resource == RLIMIT_RTPRIO ? rtprio : memlock; };
    calls.try_sched_fifo = [this](int priority) {
      probed_priority = priority;
      return fifo_error;
    };
    calls.try_mlockall = [this] { return mlock_error; };
    calls.interface_flags = [this](const std::string& name) -> std::optional<InterfaceFlags> {
      const auto it = ifaces.find(name);
      if (it == ifaces.end()) return std::nullopt;
      return it->second;
    };
    calls.af_can_available = [this] { return af_can; };
    calls.can_link_info = [this](const std::string&) { return can_info; };
    in.calls = calls;
    opt.cpu = 1;
    opt.robot_iface = "eth1";
    opt.can_ifaces = {"can0"};
    opt.jitter_s = 0.0;
  }
  ~FakeHost() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  FakeHost(const FakeHost&) = delete;
  FakeHost& operator=(const FakeHost&) = delete;

  void write(const std::string& path, const std::string& text) {
    const fs::path p = root_ / path.substr(1);
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  void remove(const std::string& path) { fs::remove_all(root_ / path.substr(1)); }
  // IRQ `n` with its affinity, served by the thread irq/n-name at FIFO `priority`.
  void irq(int n, const std::string& affinity, int priority, const std::string& name) {
    write("/proc/irq/" + std::to_string(n) + "/smp_affinity_list", affinity + "\n");
    const int pid = 1000 + n;
    const std::string comm = "irq/" + std::to_string(n) + "-" + name;
    write("/proc/" + std::to_string(pid) + "/comm", comm + "\n");
    write("/proc/" + std::to_string(pid) + "/stat", proc_stat(pid, comm, priority));
  }

  CheckResult find(const std::vector<CheckResult>& results, const std::string& id) const {
    for (const CheckResult& r : results) {
      if (r.id == id) return r;
    }
    ADD_FAILURE() << "no check " << id;
    return {};
  }
  // Runs everything (no jitter run) and returns the check `id`.
  CheckResult check(const std::string& id) {
    in.calls = calls;
    last = run_doctor(in, opt, nullptr);
    return find(last.checks, id);
  }

  DoctorInputs in;
  HostCalls calls;
  DoctorOptions opt;
  DoctorReport last;
  Rlimit rtprio{80, 80};
  Rlimit memlock{Rlimit::kUnlimited, Rlimit::kUnlimited};
  int fifo_error = 0;
  int mlock_error = 0;
  int probed_priority = -1;
  bool af_can = true;
  std::map<std::string, InterfaceFlags> ifaces{{"eth1", {true, true}}, {"can0", {true, true}}};
  std::optional<CanLinkInfo> can_info = CanLinkInfo{500000, 100, "ERROR-ACTIVE"};

 private:
  fs::path root_;
};

// ---- the rule and the parsing ----

TEST(DoctorExitStatus, FollowsTheRule) {
  const auto r = [](CheckStatus s, bool requested = false) { return CheckResult{"x.y", s, "", "", requested, ""}; };
  EXPECT_EQ(doctor_exit_status({}), 0);
  EXPECT_EQ(doctor_exit_status({r(CheckStatus::kPass), r(CheckStatus::kPass)}), 0);
  EXPECT_EQ(doctor_exit_status({r(CheckStatus::kPass), r(CheckStatus::kSkip)}), 0);  // not asked for
  EXPECT_EQ(doctor_exit_status({r(CheckStatus::kPass), r(CheckStatus::kSkip, true)}), 1);
  EXPECT_EQ(doctor_exit_status({r(CheckStatus::kWarn), r(CheckStatus::kPass)}), 1);
  EXPECT_EQ(doctor_exit_status({r(CheckStatus::kWarn), r(CheckStatus::kFail), r(CheckStatus::kSkip, true)}), 2);
  EXPECT_EQ(doctor_exit_status({r(CheckStatus::kFail)}), 2);
}

TEST(DoctorCpuList, ParsesKernelListsAndIsolcpusFlags) {
  EXPECT_EQ(parse_cpu_list("0-3,8,10-11\n"), (std::vector<int>{0, 1, 2, 3, 8, 10, 11}));
  EXPECT_EQ(parse_cpu_list("managed_irq,domain,2-3"), (std::vector<int>{2, 3}));
  EXPECT_EQ(parse_cpu_list("5,1"), (std::vector<int>{1, 5}));
  EXPECT_TRUE(parse_cpu_list("").empty());
  EXPECT_THROW((void)parse_cpu_list("3-1"), std::invalid_argument);
  EXPECT_THROW((void)parse_cpu_list("1-x"), std::invalid_argument);
}

TEST(DoctorRoot, PrefixesPaths) {
  EXPECT_EQ(under_root("/", "/proc/cmdline"), "/proc/cmdline");
  EXPECT_EQ(under_root("/tmp/fake/", "/proc/cmdline"), "/tmp/fake/proc/cmdline");
}

// ---- the whole good host ----

TEST(DoctorHost, EveryCheckPassesOnAGoodHost) {
  FakeHost h;
  (void)h.check("kernel.preempt_rt");
  for (const CheckResult& c : h.last.checks) {
    if (c.id == "jitter.run") {
      EXPECT_EQ(c.status, CheckStatus::kSkip);
      EXPECT_FALSE(c.requested);
      continue;
    }
    EXPECT_EQ(c.status, CheckStatus::kPass) << c.id << ": " << c.found << " | " << c.fix;
  }
  EXPECT_EQ(h.last.checks.size(), 20u);
  EXPECT_EQ(h.last.exit_status(), 0);
  EXPECT_EQ(h.probed_priority, 80);
  std::set<std::string> ids;
  for (const CheckResult& c : h.last.checks) ids.insert(c.id);
  EXPECT_EQ(ids.size(), h.last.checks.size()) << "ids are unique";
}

// ---- kernel ----

TEST(DoctorKernel, PreemptRtFromFileOrUname) {
  FakeHost h;
  h.remove("/sys/kernel/realtime");
  EXPECT_EQ(h.check("kernel.preempt_rt").status, CheckStatus::kPass);  // uname -v says PREEMPT_RT
  h.calls.uname_version = [] { return std::string("#1 SMP PREEMPT_DYNAMIC @0"); };
  const CheckResult c = h.check("kernel.preempt_rt");
  EXPECT_EQ(c.status, CheckStatus::kFail);
  EXPECT_NE(c.found.find("absent"), std::string::npos) << c.found;
  EXPECT_NE(c.fix.find("linux-image-rt-amd64"), std::string::npos);
  EXPECT_EQ(h.last.exit_status(), 2);
  h.write("/sys/kernel/realtime", "1\n");
  EXPECT_EQ(h.check("kernel.preempt_rt").status, CheckStatus::kPass);
}

TEST(DoctorKernel, HighResolutionTimers) {
  FakeHost h;
  h.write("/proc/timer_list", "cpu: 0\n  .hres_active    : 1\ncpu: 1\n  .hres_active    : 0\n");
  const CheckResult c = h.check("kernel.hrtimers");
  EXPECT_EQ(c.status, CheckStatus::kFail);
  EXPECT_NE(c.found.find("1 of 2"), std::string::npos) << c.found;
  h.remove("/proc/timer_list");
  const CheckResult skipped = h.check("kernel.hrtimers");
  EXPECT_EQ(skipped.status, CheckStatus::kSkip);
  EXPECT_FALSE(skipped.requested);
}

TEST(DoctorKernel, ClockSource) {
  FakeHost h;
  h.write("/sys/devices/system/clocksource/clocksource0/current_clocksource", "kvm-clock\n");
  const CheckResult c = h.check("kernel.clocksource");
  EXPECT_EQ(c.status, CheckStatus::kWarn);
  EXPECT_NE(c.found.find("kvm-clock"), std::string::npos);
  EXPECT_EQ(h.last.exit_status(), 1);
}

// ---- privileges ----

TEST(DoctorPrivileges, SchedFifoRefused) {
  FakeHost h;
  h.fifo_error = EPERM;
  h.rtprio = Rlimit{0, 0};
  const CheckResult fifo = h.check("privileges.sched_fifo");
  EXPECT_EQ(fifo.status, CheckStatus::kFail);
  EXPECT_NE(fifo.found.find("Operation not permitted"), std::string::npos) << fifo.found;
  EXPECT_EQ(h.find(h.last.checks, "privileges.rlimit_rtprio").status, CheckStatus::kFail);
}

TEST(DoctorPrivileges, RtprioBelowPriorityWarnsWhenRootMakesItWork) {
  FakeHost h;
  h.rtprio = Rlimit{0, 0};  // root: SCHED_FIFO works through CAP_SYS_NICE
  const CheckResult c = h.check("privileges.rlimit_rtprio");
  EXPECT_EQ(c.status, CheckStatus::kWarn);
  EXPECT_NE(c.found.find("CAP_SYS_NICE"), std::string::npos) << c.found;
  h.rtprio = Rlimit{79, 99};
  h.opt.priority = 80;
  EXPECT_EQ(h.check("privileges.rlimit_rtprio").status, CheckStatus::kWarn);
  h.rtprio = Rlimit{99, 99};
  EXPECT_EQ(h.check("privileges.rlimit_rtprio").status, CheckStatus::kPass);
}

TEST(DoctorPrivileges, LimitSourcesAndTheServiceUnit) {
  FakeHost h;
  h.fifo_error = EPERM;
  h.mlock_error = EPERM;
  h.rtprio = Rlimit{0, 0};
  h.memlock = Rlimit{65536, 65536};
  h.write("/etc/security/limits.d/99-realtime.conf",
          "# comment\n@realtime - rtprio 95\n@realtime - memlock unlimited\n");
  // Nothing makes up for this shell's limits yet: fail.
  EXPECT_EQ(h.check("privileges.rlimit_rtprio").status, CheckStatus::kFail);
  EXPECT_EQ(h.find(h.last.checks, "privileges.rlimit_memlock").status, CheckStatus::kFail);
  // The installed service runs with its own limits: pass, whatever this shell has.
  h.write("/lib/systemd/system/dualarm.service", "[Service]\nLimitRTPRIO=80\nLimitMEMLOCK=infinity\n");
  const CheckResult c = h.check("privileges.rlimit_rtprio");
  EXPECT_EQ(c.status, CheckStatus::kPass) << c.found;
  EXPECT_NE(c.found.find("@realtime - rtprio 95"), std::string::npos) << c.found;
  EXPECT_NE(c.found.find("/lib/systemd/system/dualarm.service: LimitRTPRIO=80"), std::string::npos) << c.found;
  EXPECT_NE(c.found.find("the installed service sets enough"), std::string::npos) << c.found;
  const CheckResult m = h.find(h.last.checks, "privileges.rlimit_memlock");
  EXPECT_EQ(m.status, CheckStatus::kPass) << m.found;
  EXPECT_NE(m.found.find("LimitMEMLOCK=infinity"), std::string::npos) << m.found;
  // A drop-in (`systemctl edit dualarm`) overrides the unit: the last assignment wins.
  h.write("/etc/systemd/system/dualarm.service.d/override.conf", "[Service]\nLimitRTPRIO=50\n");
  const CheckResult low = h.check("privileges.rlimit_rtprio");
  EXPECT_EQ(low.status, CheckStatus::kFail) << low.found;
  EXPECT_NE(low.found.find("dualarm.service.d/override.conf: LimitRTPRIO=50"), std::string::npos) << low.found;
  // A later drop-in (by file name) raises it again.
  h.write("/lib/systemd/system/dualarm.service.d/zz-rt.conf", "[Service]\nLimitRTPRIO=\nLimitRTPRIO=90\n");
  EXPECT_EQ(h.check("privileges.rlimit_rtprio").status, CheckStatus::kPass);
  // A unit in /etc hides the one in /lib (the drop-ins still apply).
  h.remove("/lib/systemd/system/dualarm.service.d");
  h.remove("/etc/systemd/system/dualarm.service.d");
  h.write("/etc/systemd/system/dualarm.service", "[Service]\nLimitRTPRIO=10\n");
  EXPECT_EQ(h.check("privileges.rlimit_rtprio").status, CheckStatus::kFail);
  EXPECT_EQ(h.find(h.last.checks, "privileges.rlimit_memlock").status, CheckStatus::kFail);  // /etc's unit has none
  // Drop-ins without an installed unit do nothing.
  h.remove("/etc/systemd/system/dualarm.service");
  h.remove("/lib/systemd/system/dualarm.service");
  h.write("/etc/systemd/system/dualarm.service.d/override.conf", "[Service]\nLimitRTPRIO=90\n");
  EXPECT_EQ(h.check("privileges.rlimit_rtprio").status, CheckStatus::kFail);
}

TEST(DoctorPrivileges, UnitSettingFollowsSystemdsOrder) {
  FakeHost h;
  EXPECT_TRUE(unit_setting(h.in, "LimitRTPRIO").unit.empty());
  h.write("/usr/lib/systemd/system/dualarm.service", "[Service]\nLimitRTPRIO=70\nLimitRTPRIO=75\n");
  UnitSetting u = unit_setting(h.in, "LimitRTPRIO");
  EXPECT_EQ(u.unit, "/usr/lib/systemd/system/dualarm.service");
  ASSERT_TRUE(u.value.has_value());
  EXPECT_EQ(*u.value, "75");
  // Same drop-in name in /etc and /lib: /etc's hides /lib's; b.conf is applied after a.conf.
  h.write("/lib/systemd/system/dualarm.service.d/a.conf", "LimitRTPRIO=1\n");
  h.write("/etc/systemd/system/dualarm.service.d/a.conf", "LimitRTPRIO=2\n");
  u = unit_setting(h.in, "LimitRTPRIO");
  EXPECT_EQ(*u.value, "2");
  EXPECT_EQ(u.source, "/etc/systemd/system/dualarm.service.d/a.conf");
  h.write("/run/systemd/system/dualarm.service.d/b.conf", "LimitRTPRIO=3\n");
  EXPECT_EQ(*unit_setting(h.in, "LimitRTPRIO").value, "3");
  EXPECT_FALSE(unit_setting(h.in, "LimitMEMLOCK").value.has_value());
}

TEST(DoctorPrivileges, Memlock) {
  FakeHost h;
  h.memlock = Rlimit{65536, 65536};
  const CheckResult root = h.check("privileges.rlimit_memlock");
  EXPECT_EQ(root.status, CheckStatus::kWarn);  // mlockall still works
  EXPECT_NE(root.found.find("CAP_IPC_LOCK"), std::string::npos) << root.found;
  h.mlock_error = ENOMEM;
  EXPECT_EQ(h.check("privileges.rlimit_memlock").status, CheckStatus::kFail);
  const CheckResult m = h.find(h.last.checks, "privileges.mlockall");
  EXPECT_EQ(m.status, CheckStatus::kFail);
  EXPECT_NE(m.found.find("Cannot allocate memory"), std::string::npos) << m.found;
}

// ---- CPUs ----

TEST(DoctorCpus, Isolation) {
  FakeHost h;
  h.remove("/sys/devices/system/cpu/isolated");
  h.remove("/sys/devices/system/cpu/nohz_full");
  EXPECT_EQ(h.check("cpus.isolation").status, CheckStatus::kPass);  // from /proc/cmdline
  EXPECT_EQ(h.find(h.last.checks, "cpus.cycle_cpu").status, CheckStatus::kPass);
  h.write("/proc/cmdline", "BOOT_IMAGE=/vmlinuz isolcpus=1 quiet -- isolcpus=0\n");
  EXPECT_EQ(h.check("cpus.isolation").status, CheckStatus::kWarn);  // no nohz_full / rcu_nocbs
  EXPECT_EQ(h.find(h.last.checks, "cpus.cycle_cpu").status, CheckStatus::kWarn);
  h.write("/proc/cmdline", "quiet\n");
  const CheckResult none = h.check("cpus.isolation");
  EXPECT_EQ(none.status, CheckStatus::kWarn);
  EXPECT_NE(none.fix.find("isolcpus="), std::string::npos);
  EXPECT_NE(h.find(h.last.checks, "cpus.cycle_cpu").found.find("not isolated"), std::string::npos);
}

TEST(DoctorCpus, CycleCpu) {
  FakeHost h;
  h.opt.cpu = 7;
  EXPECT_EQ(h.check("cpus.cycle_cpu").status, CheckStatus::kFail);  // not online
  h.opt.cpu = 0;
  EXPECT_EQ(h.check("cpus.cycle_cpu").status, CheckStatus::kWarn);  // online, not isolated
  h.opt.cpu = -1;
  EXPECT_EQ(h.check("cpus.cycle_cpu").status, CheckStatus::kWarn);  // not pinned
}

TEST(DoctorCpus, Governor) {
  FakeHost h;
  h.write("/sys/devices/system/cpu/cpu1/cpufreq/scaling_governor", "powersave\n");
  const CheckResult c = h.check("cpus.governor");
  EXPECT_EQ(c.status, CheckStatus::kWarn);
  EXPECT_NE(c.found.find("powersave"), std::string::npos);
  h.remove("/sys/devices/system/cpu/cpu1/cpufreq");
  const CheckResult none = h.check("cpus.governor");
  EXPECT_EQ(none.status, CheckStatus::kSkip);
  EXPECT_FALSE(none.requested);
  EXPECT_EQ(h.last.exit_status(), 0);
}

TEST(DoctorCpus, DeepCStates) {
  FakeHost h;
  h.write("/sys/devices/system/cpu/cpu1/cpuidle/state2/name", "C6\n");
  h.write("/sys/devices/system/cpu/cpu1/cpuidle/state2/latency", "133\n");
  h.write("/dev/cpu_dma_latency", std::string("\x00\x94\x35\x77", 4));  // 2000000000: nobody holds it
  const CheckResult free = h.check("cpus.cstates");
  EXPECT_EQ(free.status, CheckStatus::kWarn) << free.found;
  EXPECT_NE(free.found.find("C6 (133 us)"), std::string::npos) << free.found;
  EXPECT_NE(free.found.find("now 2000000000 us"), std::string::npos) << free.found;
  h.write("/dev/cpu_dma_latency", std::string(4, '\0'));  // held at 0 us
  EXPECT_EQ(h.check("cpus.cstates").status, CheckStatus::kPass);
  h.remove("/dev/cpu_dma_latency");
  EXPECT_EQ(h.check("cpus.cstates").status, CheckStatus::kWarn);
  h.write("/sys/devices/system/cpu/cpu1/cpuidle/state2/disable", "1\n");
  EXPECT_EQ(h.check("cpus.cstates").status, CheckStatus::kPass);
}

TEST(DoctorCpus, DeepCStatesSayWhatTheyCannotSeeAndWhoHoldsTheDevice) {
  FakeHost h;
  h.write("/sys/devices/system/cpu/cpu1/cpuidle/state2/name", "C6\n");
  h.write("/sys/devices/system/cpu/cpu1/cpuidle/state2/latency", "133\n");
  // The device is there but gives nothing (as for a user who may not read it): unknown, said so.
  h.write("/dev/cpu_dma_latency", "");
  const CheckResult unreadable = h.check("cpus.cstates");
  EXPECT_EQ(unreadable.status, CheckStatus::kWarn) << unreadable.found;
  EXPECT_NE(unreadable.found.find("cannot be read"), std::string::npos) << unreadable.found;
  EXPECT_NE(unreadable.fix.find("as root"), std::string::npos) << unreadable.fix;
  // Held at 0 us by the executive, seen through its open file descriptor.
  h.write("/dev/cpu_dma_latency", std::string(4, '\0'));
  h.write("/proc/4242/comm", "dualarm\n");
  fs::create_directories(fs::path(h.in.root) / "proc/4242/fd");
  fs::create_symlink("/dev/cpu_dma_latency", fs::path(h.in.root) / "proc/4242/fd/7");
  fs::create_symlink("/dev/null", fs::path(h.in.root) / "proc/4242/fd/0");
  const std::vector<std::string> holders = cpu_dma_latency_holders(h.in);
  ASSERT_EQ(holders.size(), 1u);
  EXPECT_EQ(holders[0], "4242 (dualarm)");
  const CheckResult held = h.check("cpus.cstates");
  EXPECT_EQ(held.status, CheckStatus::kPass) << held.found;
  EXPECT_NE(held.found.find("held open by 4242 (dualarm) (the executive)"), std::string::npos) << held.found;
  // Held, but too high a target (another process asked for 100 us): a warning naming it.
  h.write("/dev/cpu_dma_latency", std::string("\x64\0\0\0", 4));
  h.write("/proc/4242/comm", "tuned\n");
  const CheckResult high = h.check("cpus.cstates");
  EXPECT_EQ(high.status, CheckStatus::kWarn) << high.found;
  EXPECT_NE(high.found.find("4242 (tuned)"), std::string::npos) << high.found;
  EXPECT_NE(high.found.find("target is above 10 us"), std::string::npos) << high.found;
  // No cpuidle states at all (a VM, cpuidle driver "none"): cannot be checked, not a pass.
  h.remove("/sys/devices/system/cpu/cpu1/cpuidle");
  h.write("/sys/devices/system/cpu/cpuidle/current_driver", "none\n");
  const CheckResult none = h.check("cpus.cstates");
  EXPECT_EQ(none.status, CheckStatus::kSkip) << none.found;
  EXPECT_FALSE(none.requested);
  EXPECT_NE(none.found.find("cpuidle driver: none"), std::string::npos) << none.found;
  // ... unless the device is held low: then no deep state can be entered anyway.
  h.write("/dev/cpu_dma_latency", std::string(4, '\0'));
  EXPECT_EQ(h.check("cpus.cstates").status, CheckStatus::kPass);
}

TEST(DoctorCpus, SmtSibling) {
  FakeHost h;
  h.write("/sys/devices/system/cpu/cpu1/topology/thread_siblings_list", "0-1\n");
  const CheckResult c = h.check("cpus.smt_sibling");
  EXPECT_EQ(c.status, CheckStatus::kWarn);
  EXPECT_NE(c.found.find("CPU 0"), std::string::npos) << c.found;
  h.write("/sys/devices/system/cpu/isolated", "0-1\n");
  EXPECT_EQ(h.check("cpus.smt_sibling").status, CheckStatus::kPass);
  h.remove("/sys/devices/system/cpu/cpu1/topology");
  const CheckResult no_topology = h.check("cpus.smt_sibling");
  EXPECT_EQ(no_topology.status, CheckStatus::kSkip);
  EXPECT_NE(no_topology.found.find("thread_siblings_list"), std::string::npos) << no_topology.found;
  h.opt.cpu = -1;
  const CheckResult no_cpu = h.check("cpus.smt_sibling");
  EXPECT_EQ(no_cpu.status, CheckStatus::kSkip);
  EXPECT_NE(no_cpu.found.find("no --cpu"), std::string::npos) << no_cpu.found;
}

// ---- interrupts ----

TEST(DoctorInterrupts, AffinityOfTheRobotNic) {
  FakeHost h;
  h.irq(41, "0-1", 90, "eth1");
  const CheckResult c = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(c.status, CheckStatus::kWarn);
  EXPECT_NE(c.found.find("IRQ 41 may run on the cycle CPU 1"), std::string::npos) << c.found;
  EXPECT_NE(c.found.find("IRQ 40 -> CPU 0"), std::string::npos) << c.found;
}

TEST(DoctorInterrupts, IrqThreadPriorityRelativeToTheCycle) {
  FakeHost h;
  h.irq(40, "0", 50, "eth1");  // below the cycle, but off its CPU: fine
  EXPECT_EQ(h.check("interrupts.robot_nic_irq_thread").status, CheckStatus::kPass);
  h.irq(40, "1", 50, "eth1");  // below the cycle and on its CPU
  const CheckResult c = h.check("interrupts.robot_nic_irq_thread");
  EXPECT_EQ(c.status, CheckStatus::kWarn);
  EXPECT_NE(c.fix.find("chrt -f -p 81 1040"), std::string::npos) << c.fix;
  h.irq(40, "1", 80, "eth1");  // equal to the cycle: FIFO at one priority runs in turn, still a warning
  EXPECT_EQ(h.check("interrupts.robot_nic_irq_thread").status, CheckStatus::kWarn);
  h.irq(40, "1", 81, "eth1");  // above the cycle
  EXPECT_EQ(h.check("interrupts.robot_nic_irq_thread").status, CheckStatus::kPass);
}

TEST(DoctorInterrupts, IrqsNamedOnlyInProcInterrupts) {
  FakeHost h;
  h.write("/sys/class/net/eth3/type", "1\n");  // no device/msi_irqs, no device/irq
  h.write("/proc/interrupts",
          " 60:  5  0  PCI-MSIX  eth3-TxRx-0\n 61:  5  0  PCI-MSIX  eth30-TxRx-0\n"
          " 62:  5  0  PCI-MSIX  eth3\n");
  h.irq(60, "0", 90, "eth3");
  h.irq(61, "1", 90, "eth30");  // another interface: must not be counted
  h.irq(62, "0", 90, "eth3");
  h.opt.robot_iface = "eth3";
  h.ifaces["eth3"] = {true, true};
  const CheckResult c = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(c.status, CheckStatus::kPass) << c.found;
  EXPECT_NE(c.found.find("IRQ 60 -> CPU 0, IRQ 62 -> CPU 0;"), std::string::npos) << c.found;
}

TEST(DoctorInterrupts, CanIrqFoundThroughProcInterrupts) {
  FakeHost h;
  h.irq(50, "1", 10, "can0");
  EXPECT_EQ(h.check("interrupts.can_affinity").status, CheckStatus::kWarn);
  EXPECT_EQ(h.find(h.last.checks, "interrupts.can_irq_thread").status, CheckStatus::kWarn);
}

TEST(DoctorInterrupts, VirtioNicIrqsFromItsPciFunction) {
  FakeHost h;
  const std::string pci = "/sys/devices/pci0000:00/0000:00:03.0";
  h.write(pci + "/msi_irqs/37", "msix\n");
  h.write(pci + "/virtio2/vendor", "0x1af4\n");
  h.write("/sys/class/net/eth2/type", "1\n");
  fs::create_directory_symlink(fs::path(h.in.root) / pci.substr(1) / "virtio2",
                               fs::path(h.in.root) / "sys/class/net/eth2/device");
  h.write("/proc/interrupts",
          " 37:  0  0  PCI-MSIX-0000:00:03.0   0-edge  virtio2-config\n"
          " 38:  0  9  PCI-MSIX-0000:00:03.0   1-edge  virtio2-input.0\n");
  h.irq(37, "0", 90, "virtio2");
  h.irq(38, "1", 90, "virtio2");
  h.opt.robot_iface = "eth2";
  h.ifaces["eth2"] = {true, true};
  const CheckResult c = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(c.status, CheckStatus::kWarn) << c.found;
  EXPECT_NE(c.found.find("IRQ 37 -> CPU 0, IRQ 38 -> CPU 1"), std::string::npos) << c.found;
}

TEST(DoctorInterrupts, NotThreadedOrNotFoundIsARequestedSkip) {
  FakeHost h;
  h.remove("/proc/1040");
  h.remove("/proc/1041");
  const CheckResult t = h.check("interrupts.robot_nic_irq_thread");
  EXPECT_EQ(t.status, CheckStatus::kSkip);
  EXPECT_TRUE(t.requested);
  EXPECT_EQ(h.last.exit_status(), 1);
  h.opt.robot_iface = "eth9";  // no such interface
  const CheckResult missing = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(missing.status, CheckStatus::kSkip);
  EXPECT_TRUE(missing.requested);
  EXPECT_NE(missing.found.find("no interface eth9"), std::string::npos) << missing.found;
  h.write("/sys/class/net/eth9/type", "1\n");  // there, but no IRQ anywhere
  h.ifaces["eth9"] = {true, true};
  const CheckResult a = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(a.status, CheckStatus::kSkip);
  EXPECT_TRUE(a.requested);
  EXPECT_NE(a.found.find("no IRQ found for eth9"), std::string::npos) << a.found;
  h.opt.robot_iface.clear();  // not asked for: a skip that does not count
  h.opt.can_ifaces.clear();
  const CheckResult none = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(none.status, CheckStatus::kSkip);
  EXPECT_FALSE(none.requested);
  EXPECT_EQ(h.last.exit_status(), 0);
}

TEST(DoctorInterrupts, WithoutTheCycleCpuTheyCannotBeJudgedAndSaySo) {
  FakeHost h;
  h.opt.cpu = -1;
  h.irq(40, "0", 50, "eth1");  // at or below the cycle: without --cpu, assumed to share it
  const CheckResult a = h.check("interrupts.robot_nic_affinity");
  EXPECT_EQ(a.status, CheckStatus::kSkip);
  EXPECT_TRUE(a.requested);
  EXPECT_NE(a.found.find("no --cpu given to compare with"), std::string::npos) << a.found;
  const CheckResult t = h.find(h.last.checks, "interrupts.robot_nic_irq_thread");
  EXPECT_EQ(t.status, CheckStatus::kWarn) << t.found;
  EXPECT_NE(t.found.find("assuming they share its CPU"), std::string::npos) << t.found;
  EXPECT_EQ(h.find(h.last.checks, "interrupts.can_irq_thread").status, CheckStatus::kPass);  // FIFO 90
  // The CAN interface's missing-interface skip, as the NIC's.
  h.opt.cpu = 1;
  h.opt.can_ifaces = {"can7"};
  const CheckResult c = h.check("interrupts.can_affinity");
  EXPECT_EQ(c.status, CheckStatus::kSkip);
  EXPECT_TRUE(c.requested);
  EXPECT_NE(c.found.find("no interface can7"), std::string::npos) << c.found;
  EXPECT_EQ(c.device, "can7");
}

// ---- network and CAN ----

TEST(DoctorNetwork, RobotInterface) {
  FakeHost h;
  h.ifaces["eth1"] = {true, false};
  const CheckResult carrier = h.check("network.robot_iface");
  EXPECT_EQ(carrier.status, CheckStatus::kFail);
  EXPECT_NE(carrier.found.find("no carrier"), std::string::npos);
  h.ifaces["eth1"] = {false, false};
  EXPECT_NE(h.check("network.robot_iface").fix.find("ip link set eth1 up"), std::string::npos);
  h.ifaces.erase("eth1");
  EXPECT_EQ(h.check("network.robot_iface").status, CheckStatus::kFail);
  EXPECT_EQ(h.last.exit_status(), 2);
}

TEST(DoctorNetwork, CanInterfaceAndBitrate) {
  FakeHost h;
  h.can_info = CanLinkInfo{250000, 100, "ERROR-ACTIVE"};
  EXPECT_EQ(h.check("can.bitrate").status, CheckStatus::kWarn);
  h.can_info = CanLinkInfo{125000, 100, "ERROR-ACTIVE"};
  EXPECT_EQ(h.check("can.bitrate").status, CheckStatus::kFail);
  h.can_info = CanLinkInfo{1000000, 0, "ERROR-ACTIVE"};
  const CheckResult restart = h.check("can.bitrate");
  EXPECT_EQ(restart.status, CheckStatus::kWarn);
  EXPECT_NE(restart.found.find("restart-ms 0"), std::string::npos);
  h.can_info = CanLinkInfo{1000000, 100, "BUS-OFF"};
  EXPECT_EQ(h.check("can.bitrate").status, CheckStatus::kFail);
  h.can_info = CanLinkInfo{0, 0, ""};  // vcan
  const CheckResult vcan = h.check("can.bitrate");
  EXPECT_EQ(vcan.status, CheckStatus::kSkip);
  EXPECT_TRUE(vcan.requested);
  h.write("/sys/class/net/can0/type", "1\n");
  EXPECT_EQ(h.check("can.iface").status, CheckStatus::kFail);
}

TEST(DoctorNetwork, CanInterfaceMissingDownOrUnreadable) {
  FakeHost h;
  h.ifaces["can0"] = {false, false};
  const CheckResult down = h.check("can.iface");
  EXPECT_EQ(down.status, CheckStatus::kFail);
  EXPECT_NE(down.fix.find("ip link set can0 up type can bitrate 500000 restart-ms 100"), std::string::npos) << down.fix;
  h.ifaces.erase("can0");
  const CheckResult missing = h.check("can.iface");
  EXPECT_EQ(missing.status, CheckStatus::kFail);
  EXPECT_NE(missing.found.find("no interface can0"), std::string::npos) << missing.found;
  EXPECT_EQ(h.last.exit_status(), 2);
  h.ifaces["can0"] = {true, true};
  h.can_info.reset();  // `ip -details -json link` gave nothing
  const CheckResult unknown = h.check("can.bitrate");
  EXPECT_EQ(unknown.status, CheckStatus::kSkip);
  EXPECT_TRUE(unknown.requested);
  EXPECT_NE(unknown.found.find("cannot read can0's CAN settings"), std::string::npos) << unknown.found;
  EXPECT_EQ(h.last.exit_status(), 1);
}

TEST(DoctorNetwork, OneCanBusPerWristIsCheckedBusByBus) {
  FakeHost h;
  h.opt.can_ifaces = {"can0", "can1"};
  h.write("/sys/class/net/can1/type", "280\n");
  h.ifaces["can1"] = {false, false};
  h.irq(51, "0-1", 50, "can1");
  h.write("/proc/interrupts",
          "           CPU0       CPU1\n  40:   100   0  PCI-MSIX eth1-TxRx-0\n"
          "  41:   100   0  PCI-MSIX eth1-TxRx-1\n  50:   7   0  IO-APIC can0\n  51:   7   0  IO-APIC can1\n");
  (void)h.check("can.iface");
  std::map<std::string, std::map<std::string, CheckStatus>> by_device;
  for (const CheckResult& c : h.last.checks) {
    if (c.id.rfind("can.", 0) == 0 || c.id.rfind("interrupts.can_", 0) == 0) by_device[c.device][c.id] = c.status;
  }
  ASSERT_EQ(by_device.size(), 2u);
  EXPECT_EQ(by_device["can0"]["can.iface"], CheckStatus::kPass);
  EXPECT_EQ(by_device["can0"]["interrupts.can_affinity"], CheckStatus::kPass);
  EXPECT_EQ(by_device["can1"]["can.iface"], CheckStatus::kFail);                  // down
  EXPECT_EQ(by_device["can1"]["interrupts.can_affinity"], CheckStatus::kWarn);    // allowed on CPU 1
  EXPECT_EQ(by_device["can1"]["interrupts.can_irq_thread"], CheckStatus::kWarn);  // FIFO 50 there
  const auto j = nlohmann::json::parse(format_doctor_json(h.last, h.in, h.opt));
  EXPECT_EQ(j["settings"]["can_ifaces"].size(), 2u);
  int can_lines = 0;
  for (const auto& c : j["checks"])
    if (c["id"] == "can.iface") ++can_lines;
  EXPECT_EQ(can_lines, 2);
  EXPECT_NE(format_doctor_text(h.last, h.in, h.opt).find("CAN iface can0,can1"), std::string::npos);
}

TEST(DoctorNetwork, AnInterfaceTheRunConfigurationDoesNotNameIsSaidAndCounted) {
  FakeHost h;
  h.opt.config_path = "/etc/dualarm/dualarm.yaml";
  h.opt.robot_iface.clear();
  h.opt.can_ifaces.clear();
  h.opt.ft_transport = "rdt";
  const CheckResult nic = h.check("network.robot_iface");
  EXPECT_EQ(nic.status, CheckStatus::kSkip);
  EXPECT_TRUE(nic.requested);
  EXPECT_NE(nic.found.find("/etc/dualarm/dualarm.yaml names no robot NIC (robot.hsc.interface)"), std::string::npos)
      << nic.found;
  EXPECT_TRUE(h.find(h.last.checks, "interrupts.robot_nic_affinity").requested);
  // F/T over RDT: there is no CAN bus, and that is not a warning.
  const CheckResult can = h.find(h.last.checks, "can.iface");
  EXPECT_EQ(can.status, CheckStatus::kSkip);
  EXPECT_FALSE(can.requested);
  EXPECT_NE(can.found.find("RDT (UDP)"), std::string::npos) << can.found;
  EXPECT_EQ(h.last.exit_status(), 1);  // only because of the unnamed NIC
  h.opt.robot_iface = "eth1";
  EXPECT_EQ(h.check("network.robot_iface").status, CheckStatus::kPass);
  EXPECT_EQ(h.last.exit_status(), 0);
  // F/T over CAN without an interface: counted.
  h.opt.ft_transport = "can";
  EXPECT_TRUE(h.check("can.iface").requested);
  EXPECT_EQ(h.last.exit_status(), 1);
}

TEST(DoctorNetwork, NoAfCanSaysSo) {
  FakeHost h;
  h.af_can = false;
  const CheckResult c = h.check("can.iface");
  EXPECT_EQ(c.status, CheckStatus::kSkip);
  EXPECT_TRUE(c.requested);
  EXPECT_NE(c.found.find("AF_CAN"), std::string::npos);
  EXPECT_EQ(h.last.exit_status(), 1);
}

// ---- the jitter run ----

JitterReport synthetic_jitter(int n, std::int64_t latency_ns, int outliers, std::int64_t outlier_ns) {
  JitterReport r;
  r.stats = std::make_unique<TimingStats>();
  r.stats->reset();
  for (int i = 0; i < n; ++i) r.stats->wake.add(i < outliers ? outlier_ns : latency_ns);
  r.cycles = static_cast<std::uint64_t>(n);
  r.elapsed_s = 2.0;
  return r;
}

TEST(DoctorJitter, JudgedAgainstTheBudget) {
  DoctorOptions opt;  // p99 <= 100 us, max <= 500 us
  EXPECT_EQ(judge_jitter(synthetic_jitter(1000, 40'000, 0, 0), opt).status, CheckStatus::kPass);
  // One 800 us wake in 1000: p99 still 41 us, the max over budget.
  const CheckResult one = judge_jitter(synthetic_jitter(1000, 40'000, 1, 800'000), opt);
  EXPECT_EQ(one.status, CheckStatus::kWarn) << one.found;
  EXPECT_NE(one.found.find("max 800 us"), std::string::npos) << one.found;
  // 2 % at 200 us: p99 over budget.
  EXPECT_EQ(judge_jitter(synthetic_jitter(1000, 40'000, 20, 200'000), opt).status, CheckStatus::kFail);
  JitterReport missed = synthetic_jitter(1000, 40'000, 0, 0);
  missed.stats->misses = 1;
  EXPECT_EQ(judge_jitter(missed, opt).status, CheckStatus::kFail);
  // A budget from the configuration is the one judged against.
  DoctorOptions tight = opt;
  tight.budget_p99_us = 30.0;
  EXPECT_EQ(judge_jitter(synthetic_jitter(1000, 40'000, 0, 0), tight).status, CheckStatus::kFail);
  // No cycle: a failure, never a pass.
  EXPECT_EQ(judge_jitter(synthetic_jitter(0, 0, 0, 0), opt).status, CheckStatus::kFail);
  JitterReport refused = synthetic_jitter(0, 0, 0, 0);
  refused.refused = true;
  refused.realtime.steps.push_back(
      StepResult{RealtimeStep::kSchedFifo, StepStatus::kFailed, EPERM, "priority 80: Operation not permitted"});
  const CheckResult r = judge_jitter(refused, opt);
  EXPECT_EQ(r.status, CheckStatus::kFail);
  EXPECT_NE(r.found.find("no cycle ran"), std::string::npos) << r.found;
  // Within budget, but a set-up step failed (not enforced): a warning naming the step.
  JitterReport weak = synthetic_jitter(1000, 40'000, 0, 0);
  weak.realtime.steps.push_back(
      StepResult{RealtimeStep::kLockMemory, StepStatus::kFailed, ENOMEM, "Cannot allocate memory"});
  const CheckResult w = judge_jitter(weak, opt);
  EXPECT_EQ(w.status, CheckStatus::kWarn);
  EXPECT_NE(w.found.find("set-up step failed"), std::string::npos) << w.found;
}

TEST(DoctorJitter, RunsRunJitterWhenAsked) {
  FakeHost h;
  h.opt.jitter_s = 0.1;
  h.opt.priority = 80;
  h.opt.cpu = -1;
  const CheckResult c = h.check("jitter.run");
  ASSERT_TRUE(h.last.jitter.has_value());
  ASSERT_TRUE(h.last.jitter->stats);
  EXPECT_GT(h.last.jitter->cycles, 0u);
  EXPECT_EQ(c.status, judge_jitter(*h.last.jitter, h.opt).status) << c.found;
  EXPECT_NE(c.found.find(std::to_string(h.last.jitter->cycles) + " cycles"), std::string::npos) << c.found;
}

// ---- output ----

TEST(DoctorFormat, OneLinePerCheckAndJsonAgree) {
  FakeHost h;
  h.ifaces["eth1"] = {false, false};
  (void)h.check("network.robot_iface");
  const std::string text = format_doctor_text(h.last, h.in, h.opt);
  std::istringstream lines(text);
  std::string line;
  std::size_t check_lines = 0;
  while (std::getline(lines, line)) {
    for (const char* s : {"pass  ", "warn  ", "fail  ", "skip  "}) {
      if (line.rfind(s, 0) == 0) ++check_lines;
    }
  }
  EXPECT_EQ(check_lines, h.last.checks.size());
  EXPECT_NE(text.find("fail  network.robot_iface"), std::string::npos) << text;
  EXPECT_NE(text.find("-> exit 2"), std::string::npos);
  const auto j = nlohmann::json::parse(format_doctor_json(h.last, h.in, h.opt));
  EXPECT_EQ(j["exit_status"].get<int>(), 2);
  EXPECT_EQ(j["checks"].size(), h.last.checks.size());
  EXPECT_EQ(j["summary"]["fail"].get<int>(), h.last.count(CheckStatus::kFail));
}

TEST(DoctorCli, ExitStatusMatchesItsJson) {
  FakeHost h;
  const std::string root = h.in.root;
  std::vector<std::string> args{"dualarm", "doctor", "--root", root, "--jitter-s", "0", "--json", "--cpu", "1"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  const int status = run_cli(static_cast<int>(argv.size()), argv.data());
  const std::string out = testing::internal::GetCapturedStdout();
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(status, j["exit_status"].get<int>());
  EXPECT_EQ(j["settings"]["root"].get<std::string>(), root);
  // The fake tree's files are read: CPU 1 is isolated there.
  bool saw = false;
  for (const auto& c : j["checks"]) {
    if (c["id"] == "cpus.cycle_cpu") {
      saw = true;
      EXPECT_EQ(c["status"], "pass") << c.dump();
    }
  }
  EXPECT_TRUE(saw);

  std::vector<std::string> bad{"dualarm", "doctor", "--priority", "0"};
  std::vector<char*> bad_argv;
  for (std::string& a : bad) bad_argv.push_back(a.data());
  EXPECT_EQ(run_cli(static_cast<int>(bad_argv.size()), bad_argv.data()), 2);
}

// ---- jitter under load ----

TEST(JitterLoad, MissingStressNgNamesThePackage) {
  const fs::path empty = fresh_dir("path");
  EXPECT_EQ(find_program("stress-ng", empty.string()), "");
  LoadOptions lo;
  lo.kind = LoadKind::kCpu;
  lo.path_env = empty.string();
  try {
    (void)make_load(lo);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("apt-get install stress-ng"), std::string::npos) << e.what();
  }
  // A program that is there is found.
  std::ofstream(empty / "stress-ng") << "#!/bin/sh\n";
  fs::permissions(empty / "stress-ng", fs::perms::owner_all);
  EXPECT_EQ(find_program("stress-ng", "/nonexistent:" + empty.string()), (empty / "stress-ng").string());
  fs::remove_all(empty);
}

TEST(JitterLoad, StressNgArguments) {
  LoadOptions lo;
  lo.kind = LoadKind::kCpu;
  lo.workers = 3;
  lo.timeout_s = 16.2;
  EXPECT_EQ(stress_ng_args(lo), (std::vector<std::string>{"-q", "--cpu", "3", "--timeout", "17s"}));
  lo.kind = LoadKind::kIo;
  lo.workers = 0;
  lo.temp_dir = "/var/tmp";
  EXPECT_EQ(stress_ng_args(lo), (std::vector<std::string>{"-q", "--hdd", "1", "--hdd-bytes", "64m", "--io", "1",
                                                          "--temp-path", "/var/tmp", "--timeout", "17s"}));
  EXPECT_EQ(parse_load_kind("net"), LoadKind::kNet);
  EXPECT_FALSE(parse_load_kind("disk").has_value());
}

TEST(JitterLoad, UdpFloodSendsAndStops) {
  UdpFloodLoad flood(1);
  flood.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  flood.stop();
  const std::uint64_t sent = flood.sent();
  EXPECT_GT(sent, 0u);
  EXPECT_GT(flood.received(), 0u);
  EXPECT_LE(flood.received(), sent);
  EXPECT_NE(flood.description().find("sent"), std::string::npos) << flood.description();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(flood.sent(), sent) << "nothing is sent after stop()";
  flood.stop();  // twice is fine
}

// Records whether the load was running while the payload ran.
struct FakeLoad final : LoadGenerator {
  std::atomic<bool> running{false};
  int starts = 0;
  int stops = 0;
  void start() override {
    ++starts;
    running = true;
  }
  void stop() override {
    ++stops;
    running = false;
  }
  std::string description() const override { return "fake load"; }
};

struct ProbePayload final : CyclePayload {
  explicit ProbePayload(const FakeLoad& l) : load(l) {}
  void run_once() noexcept override { (load.running ? with_load : without_load).fetch_add(1); }
  const FakeLoad& load;
  std::atomic<int> with_load{0};
  std::atomic<int> without_load{0};
};

TEST(JitterLoad, IdleThenLoadedSideBySide) {
  FakeLoad load;
  ProbePayload payload(load);
  JitterOptions jo;
  jo.period_ns = 1'000'000;
  jo.duration_s = 0.05;
  jo.realtime.lock_memory = false;
  const LoadedJitterReport r = run_jitter_under_load(jo, payload, load, 0.0);
  ASSERT_TRUE(r.loaded_ran);
  EXPECT_EQ(load.starts, 1);
  EXPECT_EQ(load.stops, 1);
  EXPECT_FALSE(load.running.load());
  EXPECT_EQ(static_cast<std::uint64_t>(payload.without_load.load()), r.idle.cycles);
  EXPECT_EQ(static_cast<std::uint64_t>(payload.with_load.load()), r.loaded.cycles);
  EXPECT_GT(r.idle.cycles, 0u);
  EXPECT_GT(r.loaded.cycles, 0u);

  const std::string text = format_load_text(r, jo, LoadKind::kNet);
  EXPECT_NE(text.find("loaded (net)"), std::string::npos) << text;
  EXPECT_NE(text.find("load net: fake load"), std::string::npos) << text;
  EXPECT_NE(text.find("wake latency p99.9 [us]"), std::string::npos) << text;
  const auto j = nlohmann::json::parse(format_load_json(r, jo, LoadKind::kNet, false));
  EXPECT_EQ(j["load"]["kind"], "net");
  EXPECT_EQ(j["idle"]["cycles"].get<std::uint64_t>(), r.idle.cycles);
  EXPECT_EQ(j["loaded"]["cycles"].get<std::uint64_t>(), r.loaded.cycles);
}

// A fake stress-ng on its own PATH directory: `body` is the script after the #! line.
fs::path fake_stress_ng(const std::string& body) {
  const fs::path dir = fresh_dir("stressng");
  std::ofstream(dir / "stress-ng") << "#!/bin/sh\n" << body << "\n";
  fs::permissions(dir / "stress-ng", fs::perms::owner_all);
  return dir;
}

// `dualarm ARGS...` through the real command line; stdout captured into *out.
int jitter_cli(std::vector<std::string> args, std::string* out = nullptr) {
  std::string program = "dualarm";
  std::vector<char*> argv{program.data()};
  for (std::string& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  const int status = run_cli(static_cast<int>(argv.size()), argv.data());
  const std::string captured = testing::internal::GetCapturedStdout();
  if (out != nullptr) *out = captured;
  return status;
}

// Sets PATH for one scope.
class ScopedPath {
 public:
  explicit ScopedPath(const std::string& path) : old_(std::getenv("PATH") != nullptr ? std::getenv("PATH") : "") {
    ::setenv("PATH", path.c_str(), 1);
  }
  ~ScopedPath() { ::setenv("PATH", old_.c_str(), 1); }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;

 private:
  std::string old_;
};

TEST(JitterLoad, StressNgIsStartedStoppedAndAnEarlyExitIsAnError) {
  const fs::path sleeper = fake_stress_ng("exec sleep 30");
  LoadOptions lo;
  lo.kind = LoadKind::kCpu;
  lo.path_env = sleeper.string();
  std::unique_ptr<LoadGenerator> load = make_load(lo);
  load->start();
  EXPECT_NE(load->description().find((sleeper / "stress-ng").string() + " "), std::string::npos) << load->description();
  const auto t0 = std::chrono::steady_clock::now();
  load->stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(4))
      << "SIGTERM ends it, no 5 s SIGKILL fallback";
  EXPECT_NE(load->description().find("stopped with SIGTERM"), std::string::npos) << load->description();

  const fs::path quitter = fake_stress_ng("exit 3");  // e.g. a bad argument
  lo.path_env = quitter.string();
  std::unique_ptr<LoadGenerator> bad = make_load(lo);
  try {
    bad->start();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ended at once (exit status 3)"), std::string::npos) << e.what();
  }
  fs::remove_all(sleeper);
  fs::remove_all(quitter);
}

TEST(JitterLoad, TheCommandLineRefusesBadLoadsAndRunsBesideAFakeStressNg) {
  EXPECT_EQ(jitter_cli({"jitter", "--duration-s", "0.1", "--load", "disk"}), 2);
  EXPECT_EQ(jitter_cli({"jitter", "--duration-s", "0.1", "--load-only"}), 2);
  {
    const fs::path empty = fresh_dir("nopath");
    ScopedPath path(empty.string());
    testing::internal::CaptureStderr();
    EXPECT_EQ(jitter_cli({"jitter", "--duration-s", "0.1", "--load", "cpu", "--quiet"}), 1);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("stress-ng"), std::string::npos) << err;
    fs::remove_all(empty);
  }
  const fs::path sleeper = fake_stress_ng("exec sleep 30");
  ScopedPath path(sleeper.string() + ":/usr/bin:/bin");
  std::string out;
  ASSERT_EQ(jitter_cli({"jitter", "--duration-s", "0.1", "--period-us", "1000", "--load", "cpu", "--load-warmup-s", "0",
                        "--no-mlock", "--quiet", "--json"},
                       &out),
            0)
      << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["load"]["kind"], "cpu");
  EXPECT_GT(j["idle"]["cycles"].get<std::uint64_t>(), 0u);
  EXPECT_GT(j["loaded"]["cycles"].get<std::uint64_t>(), 0u);
  EXPECT_NE(j["load"].dump().find("stopped with SIGTERM"), std::string::npos) << j["load"].dump();
  fs::remove_all(sleeper);
}

// ---- the systemd unit ----

TEST(SystemdUnit, InstalledWithRestartNoAndTheLimits) {
  const fs::path prefix = fresh_dir("prefix");
  const std::string cmd = std::string("cmake --install \"") + DUALARM_BINARY_DIR +
                          "\" --component systemd --prefix \"" + prefix.string() + "\" > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const fs::path unit = prefix / "lib/systemd/system/dualarm.service";
  ASSERT_TRUE(fs::exists(unit)) << unit;
  const std::string text = read_all(unit);
  std::istringstream lines(text);
  std::string line;
  std::vector<std::string> restart, exec;
  while (std::getline(lines, line)) {
    if (line.rfind("Restart", 0) == 0) restart.push_back(line);
    if (line.rfind("ExecStart=", 0) == 0) exec.push_back(line);
  }
  EXPECT_EQ(restart, (std::vector<std::string>{"Restart=no"}));
  ASSERT_EQ(exec.size(), 1u);
  // ExecStart names the binary under the prefix it was installed to (configured at install time).
  EXPECT_EQ(exec[0], "ExecStart=" + prefix.string() + "/bin/dualarm run --config /etc/dualarm/dualarm.yaml");
  for (const char* want : {"\nLimitRTPRIO=80\n", "\nLimitMEMLOCK=infinity\n", "\nCPUAffinity=", "[Install]"}) {
    EXPECT_NE(text.find(want), std::string::npos) << want;
  }
  EXPECT_EQ(text.find('@'), std::string::npos) << "every @VAR@ substituted";
  EXPECT_EQ(text.find("\nCPUSchedulingPolicy="), std::string::npos) << "would make every thread SCHED_FIFO";

  // DESTDIR staging puts it under DESTDIR/prefix.
  const fs::path stage = fresh_dir("destdir");
  const std::string staged = "DESTDIR=\"" + stage.string() + "\" cmake --install \"" + DUALARM_BINARY_DIR +
                             "\" --component systemd --prefix /opt/dualarm > /dev/null";
  ASSERT_EQ(std::system(staged.c_str()), 0) << staged;
  const fs::path staged_unit = stage / "opt/dualarm/lib/systemd/system/dualarm.service";
  ASSERT_TRUE(fs::exists(staged_unit));
  EXPECT_NE(read_all(staged_unit).find("\nExecStart=/opt/dualarm/bin/dualarm run --config /etc/dualarm/dualarm.yaml\n"),
            std::string::npos)
      << "DESTDIR stages; the unit names the final prefix";
  fs::remove_all(prefix);
  fs::remove_all(stage);
}

}  // namespace
}  // namespace dualarm::firmware

#include <dualarm/tools/load.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

extern char** environ;

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

std::string errno_text(int error) { return std::system_category().message(error); }

std::string seconds_arg(double s) { return std::to_string(static_cast<long long>(std::ceil(std::max(s, 1.0)))) + "s"; }

// A stress-ng child in its own process group (so stop() ends its workers too, and a Ctrl-C on
// the terminal reaches only us; we stop it ourselves).
class StressNgLoad final : public LoadGenerator {
 public:
  StressNgLoad(std::string program, std::vector<std::string> args)
      : program_(std::move(program)), args_(std::move(args)) {}
  ~StressNgLoad() override { stop(); }
  StressNgLoad(const StressNgLoad&) = delete;
  StressNgLoad& operator=(const StressNgLoad&) = delete;

  void start() override {
    if (pid_ > 0) return;
    std::vector<char*> argv;
    argv.push_back(program_.data());
    for (std::string& a : args_) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawnattr_t attr;
    posix_spawn_file_actions_t actions;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    pid_t pid = -1;
    const int error = posix_spawn(&pid, program_.c_str(), &actions, &attr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (error != 0) {
      throw std::runtime_error("cannot start " + program_ + ": " + errno_text(error));
    }
    pid_ = pid;
    // A bad argument or a missing temp dir ends stress-ng at once: catch that before measuring.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error(command_line() + " ended at once (exit status " +
                               std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
    }
  }

  void stop() override {
    if (pid_ <= 0) return;
    ::kill(-pid_, SIGTERM);
    int status = 0;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > give_up) {
        ::kill(-pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ::kill(-pid_, SIGKILL);  // any worker left in the group
    ended_ = "stopped with SIGTERM";
    pid_ = -1;
  }

  [[nodiscard]] std::string description() const override {
    std::string d = command_line();
    if (!ended_.empty()) d.append(" (").append(ended_).append(")");
    return d;
  }

 private:
  std::string command_line() const {
    std::string line = program_;
    for (const std::string& a : args_) line.append(" ").append(a);
    return line;
  }

  std::string program_;
  std::vector<std::string> args_;
  pid_t pid_ = -1;
  std::string ended_;
};

int online_cpus() {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

}  // namespace

const char* to_string(LoadKind kind) noexcept {
  switch (kind) {
    case LoadKind::kCpu: return "cpu";
    case LoadKind::kIo: return "io";
    case LoadKind::kNet: return "net";
  }
  return "unknown";
}

std::optional<LoadKind> parse_load_kind(const std::string& text) {
  if (text == "cpu") return LoadKind::kCpu;
  if (text == "io") return LoadKind::kIo;
  if (text == "net") return LoadKind::kNet;
  return std::nullopt;
}

std::string find_program(const std::string& program, const std::string& path_env) {
  std::istringstream dirs(path_env);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const std::string candidate = dir + "/" + program;
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return {};
}

std::vector<std::string> stress_ng_args(const LoadOptions& options) {
  const std::string timeout = seconds_arg(options.timeout_s);
  if (options.kind == LoadKind::kCpu) {
    const int w = options.workers > 0 ? options.workers : online_cpus();
    return {"-q", "--cpu", std::to_string(w), "--timeout", timeout};
  }
  const std::string w = std::to_string(options.workers > 0 ? options.workers : 1);
  return {"-q", "--hdd", w, "--hdd-bytes", "64m", "--io", w, "--temp-path", options.temp_dir, "--timeout", timeout};
}

std::unique_ptr<LoadGenerator> make_load(const LoadOptions& options) {
  if (options.kind == LoadKind::kNet) {
    return std::make_unique<UdpFloodLoad>(options.workers > 0 ? options.workers : 1);
  }
  std::string path_env = options.path_env;
  if (path_env.empty()) {
    const char* env = std::getenv("PATH");
    path_env = env != nullptr ? env : "/usr/bin:/bin";
  }
  const std::string program = find_program("stress-ng", path_env);
  if (program.empty()) {
    throw std::runtime_error(std::string("--load ") + to_string(options.kind) +
                             " needs stress-ng, which is not on PATH: install the Debian package stress-ng "
                             "(apt-get install stress-ng)");
  }
  return std::make_unique<StressNgLoad>(program, stress_ng_args(options));
}

// ---- the loopback UDP flood ----

struct UdpFloodLoad::State {
  int senders = 1;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> sent{0};
  std::atomic<std::uint64_t> received{0};
  std::vector<std::thread> threads;
  int rx_fd = -1;
  std::uint16_t port = 0;
  std::chrono::steady_clock::time_point started;
  double ran_s = 0.0;
  bool running = false;
};

UdpFloodLoad::UdpFloodLoad(int senders) : state_(std::make_unique<State>()) { state_->senders = std::max(senders, 1); }

UdpFloodLoad::~UdpFloodLoad() { stop(); }

void UdpFloodLoad::start() {
  State& s = *state_;
  if (s.running) return;
  s.rx_fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s.rx_fd < 0) throw std::runtime_error("UDP flood: socket: " + errno_text(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  timeval tv{};
  tv.tv_usec = 100'000;  // the receiver re-checks the stop flag every 100 ms
  if (::bind(s.rx_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::getsockname(s.rx_fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0 ||
      ::setsockopt(s.rx_fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv) != 0) {
    const int error = errno;
    ::close(s.rx_fd);
    s.rx_fd = -1;
    throw std::runtime_error("UDP flood: bind 127.0.0.1: " + errno_text(error));
  }
  s.port = ntohs(addr.sin_port);
  s.stop.store(false);
  s.started = std::chrono::steady_clock::now();
  s.threads.emplace_back([&s] {
    char buffer[2048];
    while (!s.stop.load(std::memory_order_relaxed)) {
      if (::recv(s.rx_fd, buffer, sizeof buffer, 0) > 0) s.received.fetch_add(1, std::memory_order_relaxed);
    }
  });
  for (int i = 0; i < s.senders; ++i) {
    s.threads.emplace_back([&s, addr] {
      const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
      if (fd < 0) return;
      if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        ::close(fd);
        return;
      }
      char payload[1472] = {};
      while (!s.stop.load(std::memory_order_relaxed)) {
        // ECONNREFUSED / ENOBUFS under the flood are expected; keep going.
        if (::send(fd, payload, sizeof payload, 0) > 0) s.sent.fetch_add(1, std::memory_order_relaxed);
      }
      ::close(fd);
    });
  }
  s.running = true;
}

void UdpFloodLoad::stop() {
  State& s = *state_;
  if (!s.running) return;
  s.stop.store(true);
  for (std::thread& t : s.threads) t.join();
  s.threads.clear();
  ::close(s.rx_fd);
  s.rx_fd = -1;
  s.ran_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.started).count();
  s.running = false;
}

std::uint64_t UdpFloodLoad::sent() const noexcept { return state_->sent.load(); }
std::uint64_t UdpFloodLoad::received() const noexcept { return state_->received.load(); }

std::string UdpFloodLoad::description() const {
  const State& s = *state_;
  char line[256];
  std::snprintf(line, sizeof line,
                "loopback UDP flood: %d sender thread(s), 1 receiver, 1472-byte datagrams to 127.0.0.1", s.senders);
  std::string d = line;
  if (!s.running && s.ran_s > 0.0) {
    std::snprintf(line, sizeof line, " (%llu sent, %llu received in %.1f s: %.0f datagrams/s)",
                  static_cast<unsigned long long>(sent()), static_cast<unsigned long long>(received()), s.ran_s,
                  static_cast<double>(sent()) / s.ran_s);
    d.append(line);
  }
  return d;
}

// ---- both runs ----

LoadedJitterReport run_jitter_under_load(const JitterOptions& options, CyclePayload& payload, LoadGenerator& load,
                                         double warmup_s) {
  LoadedJitterReport report;
  report.idle = run_jitter(options, payload);
  if (report.idle.refused || report.idle.stopped_early) {
    report.loaded.stats = std::make_unique<TimingStats>();
    report.load_description = load.description();
    return report;
  }
  load.start();
  try {
    if (warmup_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(warmup_s));
    report.loaded = run_jitter(options, payload);
  } catch (...) {
    load.stop();
    throw;
  }
  load.stop();
  report.loaded_ran = true;
  report.load_description = load.description();
  return report;
}

namespace {

double us(std::int64_t ns) { return static_cast<double>(ns) / 1e3; }
double pct(const LatencyHistogram& h, double p) { return std::min(h.percentile_us(p), us(h.max_ns())); }

std::string jitter_column(const JitterReport& r, const char* what) {
  char cell[64];
  const TimingStats& st = *r.stats;
  const std::string w = what;
  if (w == "cycles") {
    std::snprintf(cell, sizeof cell, "%llu", static_cast<unsigned long long>(r.cycles));
  } else if (w == "p50") {
    std::snprintf(cell, sizeof cell, "%.0f", pct(st.wake, 50));
  } else if (w == "p99") {
    std::snprintf(cell, sizeof cell, "%.0f", pct(st.wake, 99));
  } else if (w == "p99.9") {
    std::snprintf(cell, sizeof cell, "%.0f", pct(st.wake, 99.9));
  } else if (w == "max") {
    std::snprintf(cell, sizeof cell, "%.1f", us(st.wake.max_ns()));
  } else if (w == "mean") {
    std::snprintf(cell, sizeof cell, "%.1f", st.wake.mean_ns() / 1e3);
  } else if (w == "compute") {
    std::snprintf(cell, sizeof cell, "%.0f / %.0f / %.1f", pct(st.compute, 50), pct(st.compute, 99),
                  us(st.compute.max_ns()));
  } else if (w == "period") {
    std::snprintf(cell, sizeof cell, "%.1f / %.1f", us(st.period.min_ns()), us(st.period.max_ns()));
  } else {  // misses
    std::snprintf(cell, sizeof cell, "%llu (%llu + %llu)", static_cast<unsigned long long>(st.misses),
                  static_cast<unsigned long long>(r.skipped), static_cast<unsigned long long>(st.late));
  }
  return cell;
}

}  // namespace

std::string format_load_text(const LoadedJitterReport& report, const JitterOptions& options, LoadKind kind) {
  std::string o = format_jitter_text(report.idle, options);
  // The idle report's header and set-up, then the side-by-side table.
  const std::size_t cut = o.find("cycles:");
  if (cut != std::string::npos) o.resize(cut);
  o.append("load ").append(to_string(kind)).append(": ").append(report.load_description).append("\n");
  if (!report.loaded_ran) {
    o.append(report.idle.refused ? "refused: no run\n" : "stopped early: the loaded run was not made\n");
    return o;
  }
  char line[256];
  const std::string loaded_head = std::string("loaded (") + to_string(kind) + ")";
  std::snprintf(line, sizeof line, "%-30s %-22s %-22s\n", "", "idle", loaded_head.c_str());
  o.append(line);
  const struct {
    const char* label;
    const char* what;
  } rows[] = {{"cycles", "cycles"},
              {"wake latency p50 [us]", "p50"},
              {"wake latency p99 [us]", "p99"},
              {"wake latency p99.9 [us]", "p99.9"},
              {"wake latency max [us]", "max"},
              {"wake latency mean [us]", "mean"},
              {"compute p50/p99/max [us]", "compute"},
              {"period min/max [us]", "period"},
              {"misses (skipped + late)", "misses"}};
  for (const auto& row : rows) {
    std::snprintf(line, sizeof line, "%-30s %-22s %-22s\n", row.label, jitter_column(report.idle, row.what).c_str(),
                  jitter_column(report.loaded, row.what).c_str());
    o.append(line);
  }
  o.append("(percentile = upper edge of its 1 us bin, capped at the exact max; min/max/mean exact)\n");
  return o;
}

std::string format_load_json(const LoadedJitterReport& report, const JitterOptions& options, LoadKind kind,
                             bool with_histogram) {
  using nlohmann::json;
  json j;
  j["tool"] = "dualarm jitter";
  j["load"] = {{"kind", to_string(kind)}, {"description", report.load_description}};
  j["idle"] = json::parse(format_jitter_json(report.idle, options, with_histogram));
  j["loaded"] = report.loaded_ran ? json::parse(format_jitter_json(report.loaded, options, with_histogram)) : json();
  return j.dump(2);
}

}  // namespace dualarm::tools

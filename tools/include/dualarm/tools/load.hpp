#pragma once
/// @file Jitter under load (`dualarm jitter --load cpu|io|net`): a background load beside the
/// measurement, and the two runs (idle, then loaded) side by side. CPU and I/O load come from
/// stress-ng (Debian package stress-ng); the network load is a loopback UDP flood on threads of
/// this process. Start-up and measurement orchestration only, never on the cycle.

#include <dualarm/tools/jitter.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::tools {

/// The kind of background load.
enum class LoadKind { kCpu, kIo, kNet };

/// @return "cpu", "io" or "net".
[[nodiscard]] const char* to_string(LoadKind kind) noexcept;
/// @return the kind named `text`, or nullopt.
[[nodiscard]] std::optional<LoadKind> parse_load_kind(const std::string& text);

/// A background load. start() and stop() are called from the same (non-real-time) thread.
class LoadGenerator {
 public:
  virtual ~LoadGenerator() = default;
  /// Starts the load. @throws std::runtime_error with a one-line reason.
  virtual void start() = 0;
  /// Stops the load and waits for it to end; safe to call twice or without start().
  virtual void stop() = 0;
  /// What runs: the command line, and after stop() what it did (one line).
  [[nodiscard]] virtual std::string description() const = 0;
};

/// What make_load() builds.
struct LoadOptions {
  LoadKind kind = LoadKind::kCpu;
  int workers = 0;                ///< stress-ng workers / flood senders; 0 = the default of the kind
  double timeout_s = 60.0;        ///< [s] stress-ng's own --timeout, a safety net if we die
  std::string temp_dir = "/tmp";  ///< where stress-ng --hdd writes (io)
  std::string path_env;           ///< PATH to look stress-ng up on; empty = the environment's PATH
};

/// @return the full path of `program` on `path_env` (colon-separated directories), or "".
[[nodiscard]] std::string find_program(const std::string& program, const std::string& path_env);

/// The stress-ng arguments (after the program name) for a cpu or io load.
/// cpu: `-q --cpu W --timeout Ts` with W = workers or the online CPU count;
/// io: `-q --hdd W --hdd-bytes 64m --io W --temp-path DIR --timeout Ts` with W = workers or 1.
[[nodiscard]] std::vector<std::string> stress_ng_args(const LoadOptions& options);

/// A stress-ng process (cpu or io), in its own process group, stdout to /dev/null.
/// @throws std::runtime_error naming the Debian package if stress-ng is not on PATH.
[[nodiscard]] std::unique_ptr<LoadGenerator> make_load(const LoadOptions& options);

/// The loopback UDP flood (net): `senders` threads send 1472-byte datagrams as fast as they can to
/// a receiver thread on 127.0.0.1, all SCHED_OTHER.
class UdpFloodLoad final : public LoadGenerator {
 public:
  explicit UdpFloodLoad(int senders);
  ~UdpFloodLoad() override;
  UdpFloodLoad(const UdpFloodLoad&) = delete;
  UdpFloodLoad& operator=(const UdpFloodLoad&) = delete;
  void start() override;
  void stop() override;
  [[nodiscard]] std::string description() const override;
  /// Datagrams sent / received so far.
  [[nodiscard]] std::uint64_t sent() const noexcept;
  [[nodiscard]] std::uint64_t received() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Both runs.
struct LoadedJitterReport {
  JitterReport idle;
  JitterReport loaded;  ///< empty stats if the idle run was refused or stopped early
  bool loaded_ran = false;
  std::string load_description;
};

/// Runs the measurement idle, then starts `load`, waits `warmup_s`, runs it again and stops the
/// load (also on an exception). The loaded run is not made if the idle run was refused or
/// stopped early. @throws what run_jitter() or load.start() throw.
[[nodiscard]] LoadedJitterReport run_jitter_under_load(const JitterOptions& options, sim::CyclePayload& payload,
                                                       LoadGenerator& load, double warmup_s);

/// Text: the set-up of each run, then one row per figure with the idle and loaded columns.
[[nodiscard]] std::string format_load_text(const LoadedJitterReport& report, const JitterOptions& options,
                                           LoadKind kind);
/// JSON: {"tool", "load": {kind, description}, "idle": <jitter JSON>, "loaded": <jitter JSON>}.
[[nodiscard]] std::string format_load_json(const LoadedJitterReport& report, const JitterOptions& options,
                                           LoadKind kind, bool with_histogram);

}  // namespace dualarm::tools

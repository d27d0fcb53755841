#pragma once
/// @file `--wire`: the simulator behind the real protocols. The rig runs the simulated robot (and
/// the F/T sensors, if any) on the simulator's own 2 ms clock in its own thread, behind hostsim's
/// HSC bridge and RDT servers on loopback; the executive talks to it only through the real drivers
/// (HscRobotLink, RdtFtPort), exactly as it would to the robot.
///
/// Threads: the simulator thread owns the plant, the world and the servers from start() to
/// stop(); the caller's thread owns the drivers. Nothing else is shared but the sockets.

#include <dualarm/control/ft_source.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/drivers/ati_can_port.hpp>
#include <dualarm/drivers/ft_port.hpp>
#include <dualarm/drivers/seqpacket_can_bus.hpp>
#include <dualarm/drivers/hsc_link.hpp>
#include <dualarm/drivers/rdt_port.hpp>
#include <dualarm/sim/faults.hpp>
#include <dualarm/hostsim/ati_can_server.hpp>
#include <dualarm/hostsim/hsc_bridge.hpp>
#include <dualarm/hostsim/periodic_thread.hpp>
#include <dualarm/hostsim/rdt_server.hpp>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace dualarm::sim {

struct WireRigOptions {
  double period_s = 0.002;            ///< the simulator's tick (the robot's period)
  std::vector<InjectedFault> faults;  ///< wire faults only (is_wire_fault)
  std::uint64_t seed = 1;             ///< fault pipes
  double connect_timeout_s = 2.0;     ///< for the link and each sensor at start-up
  /// Periods without a packet before the link declares loss, both ways (the driver's K and the
  /// robot's watchdog). 20 (40 ms) is the real robot's budget; on a host that is not real-time
  /// (this one stalls either thread for up to ~100 ms under load) tests give it more.
  std::uint32_t loss_cycles = 20;
  int simulator_priority = 79;  ///< SCHED_FIFO for the simulator thread (0: none; ignored if refused)
  /// How the F/T sensors are reached: "rdt" (ATI Net F/T over UDP) or "can" (ATI NETCANOEM, one
  /// bus per wrist, over the in-process CAN transport: this kernel has no AF_CAN).
  std::string ft_transport = "rdt";
};

/// Both ends' counters after a run.
struct WireSummary {
  drivers::HscLinkCounters link{};
  drivers::HscRoundTrip round_trip{};
  hostsim::HscBridgeCounters bridge{};
  std::array<drivers::FtPortCounters, control::kNumArms> ft{};
  std::array<hostsim::RdtServerCounters, control::kNumArms> ft_server{};
  hostsim::WirePipeCounters pipe_hsc{};
  std::array<hostsim::WirePipeCounters, control::kNumArms> pipe_rdt{};
  std::uint64_t simulator_ticks = 0, simulator_late_ticks = 0;
  bool has_ft = false;
  std::string ft_transport;
  std::array<drivers::AtiCanPortCounters, control::kNumArms> can{};  ///< with ft_transport "can"
};

class WireRig {
 public:
  /// @param plant the simulated robot; @param world_ft its F/T sensors, or nullptr for none.
  /// @param before_tick called on the simulator thread at the start of each tick with the
  /// simulated time [s] (world faults, publishing truth). Throws on socket errors.
  WireRig(control::RobotLink& plant, control::FtSource* world_ft, const WireRigOptions& options,
          std::function<void(double)> before_tick = {});
  ~WireRig();
  WireRig(const WireRig&) = delete;
  WireRig& operator=(const WireRig&) = delete;

  /// Starts the simulator thread, then both sensor streams, then connects the link. Start cycling
  /// at once afterwards: the robot's watchdog drops a session that sends nothing for
  /// loss_cycles periods. @throws std::runtime_error when one does not answer in connect_timeout_s.
  void start();
  /// Stops the simulator thread (idempotent). The plant and world are the caller's again.
  void stop();

  [[nodiscard]] control::RobotLink& link() noexcept { return *link_; }
  /// The two RDT ports behind control::FtSource. @pre world_ft was given.
  [[nodiscard]] control::FtSource& ft() noexcept { return *ft_; }
  [[nodiscard]] WireSummary summary() const;
  /// Ticks the simulator has run (its time is ticks * period). @note Real-time safe (an atomic).
  [[nodiscard]] std::uint64_t simulator_ticks() const noexcept { return thread_->ticks(); }

 private:
  void tick(std::uint64_t n);
  control::RobotLink& plant_;
  control::FtSource* world_ft_;
  WireRigOptions options_;
  std::function<void(double)> before_tick_;
  std::unique_ptr<hostsim::HscBridge> bridge_;
  std::array<std::unique_ptr<hostsim::RdtServer>, control::kNumArms> servers_{};
  std::array<drivers::SeqpacketCanPair, control::kNumArms> can_buses_{};
  std::array<std::unique_ptr<hostsim::AtiCanSensorServer>, control::kNumArms> can_servers_{};
  std::unique_ptr<drivers::HscRobotLink> link_;
  std::array<std::unique_ptr<drivers::RdtFtPort>, control::kNumArms> ports_{};
  std::array<std::unique_ptr<drivers::AtiCanFtPort>, control::kNumArms> can_ports_{};
  std::unique_ptr<drivers::DualFtSource> ft_;
  std::unique_ptr<hostsim::PeriodicThread> thread_;
  std::vector<InjectedFault> pending_;
};

/// JSON-ready text lines of a WireSummary, for the human-readable summaries.
[[nodiscard]] std::string describe(const WireSummary& w);

}  // namespace dualarm::sim

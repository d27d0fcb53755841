// `dualarm jitter --payload cycle`: the real control cycle against the built-in simulated SDA10.
#include <dualarm/firmware/executive.hpp>
#include <dualarm/sim/payload.hpp>
#include <dualarm/sim/reach_sim.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <memory>
#include <stdexcept>

namespace dualarm::sim {
using namespace dualarm::firmware;
namespace {

/// One run_once() is one ControlCycle::step() on the lockstep clock (t = n * period, nominal
/// period, no wake latency; the compute time is measured but not logged, as in lockstep), so the
/// payload does exactly the work of one `dualarm sim` cycle: read, forward kinematics at the
/// measured and commanded configurations, task-space control with limits, write, telemetry row.
/// Every kSwitchCycles cycles (2 s at 500 Hz) the target flips between default_target() and the
/// home tool poses, so the controller never settles into a trivial hold.
///
/// Telemetry: the row is pushed into a real TelemetryRing, and popped and discarded right after
/// step() returns. With no logger, a ring left to fill would after 16 s turn every push into the
/// cheap "full, drop" path and under-measure the cycle; popping keeps the push on its normal path
/// (a ~600-byte copy into the next slot) for the whole run. The pop (a copy of a row still in
/// cache) is part of the measured payload and costs a few tens of nanoseconds.
class SimulatedCyclePayload final : public CyclePayload {
 public:
  static constexpr std::uint64_t kSwitchCycles = 1000;

  SimulatedCyclePayload()
      : model_(control::sda10_params()),
        robot_(model_, plant_params(), model_.q_home()),
        ring_(std::make_unique<TelemetryRing>()),
        core_(model_, robot_, CycleOptions{}.stale_cycles_max, ring_.get()),
        cycle_(core_, cycle_options().control),
        target_away_(default_target(model_)) {
    control::KinematicsData kin;
    control::forward_kinematics(model_, model_.q_home(), kin);
    target_home_.X_BT = kin.X_BT;
    if (!core_.initialize()) throw std::runtime_error("payload cycle: the simulated robot gave no measurement");
    cycle_.start();
    cycle_.set_target(target_away_);
    clock_.period_us = robot_.params().period_s * 1e6;
  }

  void run_once() noexcept override {
    clock_.t_s = static_cast<double>(n_) * robot_.params().period_s;
    static_cast<void>(cycle_.step(clock_, false));
    ++n_;
    static_cast<void>(ring_->try_pop(discard_));
    if (n_ % kSwitchCycles == 0) {
      away_ = !away_;
      cycle_.set_target(away_ ? target_away_ : target_home_);
    }
  }

 private:
  static hostsim::PlantParams plant_params() { return hostsim::PlantParams{}; }  // `dualarm sim` defaults
  static CycleOptions cycle_options() {
    CycleOptions o;
    o.control.period_s = plant_params().period_s;
    return o;
  }

  control::DualArmModel model_;
  hostsim::SimulatedRobot robot_;
  std::unique_ptr<TelemetryRing> ring_;  // about 5 MB: on the heap, allocated here
  CycleCore core_;
  ControlCycle cycle_;
  control::TaskTarget target_away_;
  control::TaskTarget target_home_{};
  CycleClock clock_{};
  TelemetryRow discard_{};
  std::uint64_t n_ = 0;
  bool away_ = true;
};

}  // namespace

std::unique_ptr<CyclePayload> make_simulated_cycle_payload() { return std::make_unique<SimulatedCyclePayload>(); }

}  // namespace dualarm::sim

#pragma once
/// @file The simulated robot plant: a stand-in for the Motoman HSC behind the RobotLink seam.
///
/// What the HSC does (paper Sec. IV, Fig. 3): every 2 ms it takes 15 joint increments, adds them
/// to its commanded joint positions, and its internal trajectory generator executes them after a
/// dead time of 100-150 ms; the response is closely a first-order-plus-dead-time system per joint,
/// velocity limited. Joint angles are read back every 2 ms.
///
/// The model, exactly, one write() = one tick of length dt = period_s:
///  1. Td = dead_time(q_true) (evaluated once per tick, before the tick, see below).
///  2. An accepted increment vector dq is appended to a FIFO with release time t_k + Td, and
///     q_commanded += dq.
///  3. t_{k+1} = t_k + dt. Entries leave the FIFO, in order, while the front entry's release time
///     is <= t_{k+1} (within 1e-9 of a tick, so that Td = n dt releases after exactly n ticks): an
///     entry is released when its time has come AND everything before it was released, so no
///     increment is ever lost or reordered even when Td changes. Released increments add to the
///     delayed reference r.
///  4. Per joint i (exact first-order discretization, velocity limited):
///        q_i += clamp((1 - exp(-dt / tau)) (r_i - q_i), -vmax_i dt, +vmax_i dt)
///     with vmax_i the model's velocity limit. At rest q converges to r = q_commanded.
///
/// Dead time: DeadTimeMode::kConstant uses Td = dead_time_min_s. DeadTimeMode::kConfiguration
/// uses Td = Td_min + (Td_max - Td_min) s, where s in [0, 1] is the mean over both arms of the
/// shoulder-to-wrist-centre distance |p_B(chain joint 6) - p_B(chain joint 1)| (current joint
/// points from forward kinematics) divided by that arm's distance at q = 0 (arm stretched, the
/// maximum): an extended arm responds later.
///
/// Measurement noise: q_measured = q_true + noise_std_rad n, n ~ N(0, 1) drawn once per tick (and
/// once at construction) from std::mt19937_64 (seed) with our own Box-Muller transform, so the
/// measured sequence is bit-identical for a given seed on a given platform and independent of how
/// often read() is called. noise_std_rad = 0 makes read() return q_true exactly.
///
/// Not modelled: joint position limits (q is not clamped), the trapezoidal profile's behaviour at
/// segment transitions, dropped packets and HSC faults.

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

namespace dualarm::hostsim {

/// How the plant's dead time is chosen.
enum class DeadTimeMode : std::uint8_t {
  kConstant,       ///< Td = dead_time_min_s always
  kConfiguration,  ///< Td between min and max by arm extension (see the file comment)
};

/// Parameters of the simulated plant. Units in the names; checked by validate().
struct PlantParams {
  double period_s = 0.002;         ///< one write() = one HSC tick [s], in (0, 1]
  double dead_time_min_s = 0.100;  ///< [s] in [0, 1]; kConstant uses this value
  double dead_time_max_s = 0.150;  ///< [s] in [dead_time_min_s, 1]
  DeadTimeMode dead_time_mode = DeadTimeMode::kConfiguration;
  double time_constant_s = 0.05;  ///< first-order time constant tau [s], > 0
  double noise_std_rad = 0.0;     ///< measurement noise on read() [rad], Gaussian, >= 0
  std::uint64_t seed = 1;         ///< seed of the noise generator (any value)
};

/// Largest FIFO the plant will preallocate (entries); bounds dead_time_max_s / period_s.
inline constexpr std::size_t kMaxQueueCapacity = 65536;

/// Checks every field: finite numbers, period_s in (0, 1], dead times in [0, 1] with min <= max,
/// time_constant_s > 0, noise_std_rad >= 0, a known dead_time_mode, and a FIFO of
/// ceil(dead_time_max_s / period_s) + margin entries no larger than kMaxQueueCapacity.
/// @return the first error (field named as in PlantParams), or nothing when valid.
[[nodiscard]] std::optional<control::ConfigError> validate(const PlantParams& params);

/// The simulated HSC plant (model in the file comment). Not thread-safe: one cycle thread calls
/// read() and write(); the ground-truth accessors are for tests and logs on the same thread.
class SimulatedRobot final : public control::RobotLink {
 public:
  /// Builds the plant at rest at q0 (q_true = q_commanded = r = q0, time 0) and preallocates
  /// everything. The model is copied.
  /// @throws std::invalid_argument naming the field ("period_s", ..., "q0_rad") when params fail
  /// validate() or q0 is not finite.
  SimulatedRobot(const control::DualArmModel& model, const PlantParams& params, const control::Vector15d& q0_rad);

  /// This tick's measurement: q_measured [rad] (q_true plus noise), t_ns = ticks * period [ns],
  /// sequence = ticks (wraps at 2^32). Always kOk; repeated calls within one tick return the same
  /// measurement.
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] control::LinkStatus read(control::JointMeasurement& out) noexcept override;

  /// Runs one tick with joint increments dq [rad] (model steps 1-4 in the file comment).
  /// @return kOk when queued; kRejected (nothing applied; the tick still runs with zero increment)
  /// when any value is non-finite; kError (nothing applied, counted in queue_overflows(); the tick
  /// still runs) when the FIFO is full, which validated parameters make impossible.
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] control::LinkStatus write(const control::Vector15d& dq_rad) noexcept override;

  // Ground truth, for tests and logs.
  /// True joint angles [rad].
  const control::Vector15d& q_true() const noexcept { return q_true_; }
  /// q0 plus the sum of every accepted increment, in order [rad].
  const control::Vector15d& q_commanded() const noexcept { return q_commanded_; }
  /// Delayed reference r: q0 plus every released increment [rad].
  const control::Vector15d& q_reference() const noexcept { return r_; }
  /// Dead time Td(q_true) [s] that the next write() will use.
  double dead_time_s() const noexcept { return dead_time_s_; }
  /// Simulated time ticks * period_s [s].
  double time_s() const noexcept { return static_cast<double>(ticks_) * params_.period_s; }
  /// Number of completed ticks (write() calls).
  std::uint64_t ticks() const noexcept { return ticks_; }
  /// Increments waiting in the FIFO.
  std::size_t queued() const noexcept { return queue_size_; }
  /// Capacity of the preallocated FIFO (entries).
  std::size_t queue_capacity() const noexcept { return queue_.size(); }
  /// Writes refused for non-finite values.
  std::uint64_t rejected_writes() const noexcept { return rejected_writes_; }
  /// Writes refused because the FIFO was full.
  std::uint64_t queue_overflows() const noexcept { return queue_overflows_; }
  const PlantParams& params() const noexcept { return params_; }

  /// Dead time [s] this plant would use at configuration q [rad] (the mode's law above).
  /// @pre q finite. @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] double dead_time_at(const control::Vector15d& q_rad) noexcept;

 private:
  struct Entry {
    control::Vector15d dq_rad = control::Vector15d::Zero();
    double release_tick = 0.0;  // release time in ticks: k + Td / dt
  };

  void advance() noexcept;
  void draw_measurement() noexcept;
  double standard_normal() noexcept;

  control::DualArmModel model_;
  PlantParams params_;
  std::int64_t period_ns_ = 0;
  double alpha_ = 0.0;                                   // 1 - exp(-dt / tau)
  control::Vector15d step_max_rad_;                      // vmax_i * dt
  std::array<double, control::kNumArms> reach_max_m_{};  // shoulder-wrist distance at q = 0

  control::Vector15d q_true_;
  control::Vector15d q_commanded_;
  control::Vector15d r_;
  control::Vector15d q_measured_;
  double dead_time_s_ = 0.0;
  std::uint64_t ticks_ = 0;

  std::vector<Entry> queue_;  // ring buffer, sized at construction, never resized
  std::size_t queue_head_ = 0;
  std::size_t queue_size_ = 0;

  std::uint64_t rejected_writes_ = 0;
  std::uint64_t queue_overflows_ = 0;

  control::KinematicsData kin_;
  std::mt19937_64 rng_;
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
};

}  // namespace dualarm::hostsim

#include <dualarm/hostsim/simulated_robot.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace dualarm::hostsim {
namespace {

using control::ConfigError;
using control::LinkStatus;
using control::Vector15d;

// Extra FIFO entries beyond the worst case ceil(Td_max / dt) + 1 that can be waiting at once.
constexpr std::size_t kQueueMargin = 16;
// Release comparisons are made in ticks; this absorbs the rounding of Td / dt.
constexpr double kReleaseToleranceTicks = 1e-9;

// Entries needed for dead times up to Td_max at period dt; params already checked finite, > 0.
double required_entries(const PlantParams& p) {
  return std::ceil(p.dead_time_max_s / p.period_s) + 1.0 + static_cast<double>(kQueueMargin);
}

double shoulder_wrist_distance(const control::KinematicsData& kin, control::Arm arm) noexcept {
  const auto a = static_cast<std::size_t>(control::arm_index(arm));
  return (kin.p_B[a][6] - kin.p_B[a][1]).norm();
}

}  // namespace

std::optional<ConfigError> validate(const PlantParams& p) {
  if (!std::isfinite(p.period_s) || !(p.period_s > 0.0) || p.period_s > 1.0)
    return ConfigError{"period_s", "must be finite and in (0, 1] s"};
  if (!std::isfinite(p.dead_time_min_s) || p.dead_time_min_s < 0.0 || p.dead_time_min_s > 1.0)
    return ConfigError{"dead_time_min_s", "must be finite and in [0, 1] s"};
  if (!std::isfinite(p.dead_time_max_s) || p.dead_time_max_s < 0.0 || p.dead_time_max_s > 1.0)
    return ConfigError{"dead_time_max_s", "must be finite and in [0, 1] s"};
  if (p.dead_time_max_s < p.dead_time_min_s) return ConfigError{"dead_time_max_s", "must be >= dead_time_min_s"};
  if (p.dead_time_mode != DeadTimeMode::kConstant && p.dead_time_mode != DeadTimeMode::kConfiguration)
    return ConfigError{"dead_time_mode", "must be kConstant or kConfiguration"};
  if (!std::isfinite(p.time_constant_s) || !(p.time_constant_s > 0.0))
    return ConfigError{"time_constant_s", "must be finite and > 0 s"};
  if (!std::isfinite(p.noise_std_rad) || p.noise_std_rad < 0.0)
    return ConfigError{"noise_std_rad", "must be finite and >= 0 rad"};
  if (required_entries(p) > static_cast<double>(kMaxQueueCapacity))
    return ConfigError{"period_s", "dead_time_max_s / period_s needs more than " + std::to_string(kMaxQueueCapacity) +
                                       " queue entries"};
  return std::nullopt;
}

SimulatedRobot::SimulatedRobot(const control::DualArmModel& model, const PlantParams& params, const Vector15d& q0_rad)
    : model_(model), params_(params), rng_(params.seed) {
  if (auto e = validate(params)) throw std::invalid_argument(e->field + ": " + e->message);
  if (!q0_rad.allFinite()) throw std::invalid_argument("q0_rad: has a non-finite entry");

  period_ns_ = std::llround(params_.period_s * 1e9);
  alpha_ = -std::expm1(-params_.period_s / params_.time_constant_s);
  step_max_rad_ = model_.velocity_max_rad_s() * params_.period_s;

  control::forward_kinematics(model_, Vector15d::Zero(), kin_);
  for (control::Arm arm : control::kArms) {
    const double d = shoulder_wrist_distance(kin_, arm);
    if (!(d > 0.0))
      throw std::invalid_argument(std::string("model: ") + control::arm_name(arm) +
                                  " shoulder and wrist centre coincide at q = 0");
    reach_max_m_[static_cast<std::size_t>(control::arm_index(arm))] = d;
  }

  queue_.resize(static_cast<std::size_t>(required_entries(params_)));

  q_true_ = q0_rad;
  q_commanded_ = q0_rad;
  r_ = q0_rad;
  dead_time_s_ = dead_time_at(q_true_);
  draw_measurement();
}

double SimulatedRobot::dead_time_at(const Vector15d& q_rad) noexcept {
  if (params_.dead_time_mode == DeadTimeMode::kConstant) return params_.dead_time_min_s;
  control::forward_kinematics(model_, q_rad, kin_);
  double s = 0.0;
  for (control::Arm arm : control::kArms) {
    s += shoulder_wrist_distance(kin_, arm) / reach_max_m_[static_cast<std::size_t>(control::arm_index(arm))];
  }
  s = std::clamp(s / static_cast<double>(control::kNumArms), 0.0, 1.0);
  return params_.dead_time_min_s + (params_.dead_time_max_s - params_.dead_time_min_s) * s;
}

LinkStatus SimulatedRobot::read(control::JointMeasurement& out) noexcept {
  out.q_rad = q_measured_;
  out.t_ns = static_cast<std::int64_t>(ticks_) * period_ns_;
  out.sequence = static_cast<std::uint32_t>(ticks_);
  return LinkStatus::kOk;
}

LinkStatus SimulatedRobot::write(const Vector15d& dq_rad) noexcept {
  LinkStatus status = LinkStatus::kOk;
  if (!dq_rad.allFinite()) {
    ++rejected_writes_;
    status = LinkStatus::kRejected;
  } else if (queue_size_ == queue_.size()) {
    ++queue_overflows_;
    status = LinkStatus::kError;
  } else {
    Entry& e = queue_[(queue_head_ + queue_size_) % queue_.size()];
    e.dq_rad = dq_rad;
    e.release_tick = static_cast<double>(ticks_) + dead_time_s_ / params_.period_s;
    ++queue_size_;
    q_commanded_ += dq_rad;
  }
  advance();
  return status;
}

void SimulatedRobot::advance() noexcept {
  ++ticks_;
  const double now_tick = static_cast<double>(ticks_) + kReleaseToleranceTicks;
  // FIFO: stop at the first entry not yet due, even if a later one (queued under a shorter Td) is.
  while (queue_size_ > 0 && queue_[queue_head_].release_tick <= now_tick) {
    r_ += queue_[queue_head_].dq_rad;
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queue_size_;
  }
  for (int i = 0; i < control::kNumJoints; ++i) {
    const double step = std::clamp(alpha_ * (r_[i] - q_true_[i]), -step_max_rad_[i], step_max_rad_[i]);
    q_true_[i] += step;
  }
  dead_time_s_ = dead_time_at(q_true_);
  draw_measurement();
}

void SimulatedRobot::draw_measurement() noexcept {
  if (params_.noise_std_rad == 0.0) {
    q_measured_ = q_true_;
    return;
  }
  for (int i = 0; i < control::kNumJoints; ++i) q_measured_[i] = q_true_[i] + params_.noise_std_rad * standard_normal();
}

double SimulatedRobot::standard_normal() noexcept {
  // Box-Muller on 53-bit uniforms: std::normal_distribution's algorithm is unspecified across
  // standard libraries, this one is fixed.
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  constexpr double kTwoPow53Inv = 1.0 / 9007199254740992.0;
  const double u1 = static_cast<double>((rng_() >> 11) + 1) * kTwoPow53Inv;  // (0, 1]
  const double u2 = static_cast<double>(rng_() >> 11) * kTwoPow53Inv;        // [0, 1)
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_normal_ = radius * std::sin(angle);
  has_spare_normal_ = true;
  return radius * std::cos(angle);
}

}  // namespace dualarm::hostsim

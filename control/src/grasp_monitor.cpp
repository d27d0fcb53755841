#include <dualarm/control/grasp_monitor.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dualarm::control {
namespace {

constexpr std::size_t idx(GraspFault f) noexcept { return static_cast<std::size_t>(f); }
constexpr std::size_t uz(int i) noexcept { return static_cast<std::size_t>(i); }

bool unit_enough(const Vector3d& v) noexcept {
  const double n = v.norm();
  return std::isfinite(n) && n >= 0.9 && n <= 1.1;
}

// Counts consecutive cycles of `cond`; true once `needed` is reached.
bool count(bool cond, int& counter, int needed) noexcept {
  counter = cond ? counter + 1 : 0;
  return counter >= needed;
}

}  // namespace

const char* to_string(GraspFault fault) noexcept {
  switch (fault) {
    case GraspFault::kSlip: return "slip";
    case GraspFault::kCrush: return "crush";
    case GraspFault::kContactLost: return "contact_lost";
    case GraspFault::kFtSaturation: return "ft_saturation";
    case GraspFault::kFtStale: return "ft_stale";
    case GraspFault::kInvalidInput: return "invalid_input";
    case GraspFault::kForceRegulation: return "force_regulation";
    case GraspFault::kCount: break;
  }
  return "unknown";
}

const char* to_string(SlipCause cause) noexcept {
  switch (cause) {
    case SlipCause::kNone: return "none";
    case SlipCause::kSqueezeLoss: return "squeeze_loss";
    case SlipCause::kFrictionRatio: return "friction_ratio";
    case SlipCause::kSupportDeficit: return "support_deficit";
    case SlipCause::kRelativeMotion: return "relative_motion";
    case SlipCause::kInertialDeficit: return "inertial_deficit";
  }
  return "unknown";
}

const char* to_string(CrushCause cause) noexcept {
  switch (cause) {
    case CrushCause::kNone: return "none";
    case CrushCause::kForceLimit: return "force_limit";
    case CrushCause::kStiffness: return "stiffness";
  }
  return "unknown";
}

bool GraspFaults::any() const noexcept {
  for (bool a : active)
    if (a) return true;
  return false;
}

void GraspFaults::reset() noexcept {
  active.fill(false);
  t_detected_s.fill(0.0);
  slip_cause = SlipCause::kNone;
  crush_cause = CrushCause::kNone;
}

std::optional<ConfigError> validate(const GraspMonitorParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto in_open01 = [](double v) { return std::isfinite(v) && v > 0.0 && v < 1.0; };
  auto in_half_open01 = [](double v) { return std::isfinite(v) && v > 0.0 && v <= 1.0; };
  auto err = [](const char* field, const char* msg) { return ConfigError{std::string("grasp_monitor.") + field, msg}; };
  if (!positive(p.period_s)) return err("period_s", "must be positive [s]");
  if (p.filter_samples < 1 || p.filter_samples > kMaxFilterSamples)
    return err("filter_samples", "must be in 1..4 [samples]");
  if (!positive(p.mu_nominal)) return err("mu_nominal", "must be positive");
  if (!positive(p.crush_limit_n)) return err("crush_limit_n", "must be positive [N]");
  if (p.crush_cycles < 1) return err("crush_cycles", "must be >= 1 [cycles]");
  if (!std::isfinite(p.stiffness_rise_ratio) || p.stiffness_rise_ratio <= 1.0)
    return err("stiffness_rise_ratio", "must be > 1");
  if (!positive(p.stiffness_window_m)) return err("stiffness_window_m", "must be positive [m]");
  if (!positive(p.stiffness_window_max_s)) return err("stiffness_window_max_s", "must be positive [s]");
  if (!positive(p.stiffness_min_closing_speed_m_s))
    return err("stiffness_min_closing_speed_m_s", "must be positive [m/s]");
  if (!in_half_open01(p.stiffness_ref_fraction)) return err("stiffness_ref_fraction", "must be in (0, 1]");
  if (p.stiffness_segments < 1) return err("stiffness_segments", "must be >= 1 [segments]");
  if (!positive(p.contact_lost_n)) return err("contact_lost_n", "must be positive [N]");
  if (p.contact_lost_cycles < 1) return err("contact_lost_cycles", "must be >= 1 [cycles]");
  if (!in_open01(p.squeeze_loss_fraction)) return err("squeeze_loss_fraction", "must be in (0, 1)");
  if (!in_half_open01(p.slip_ratio_fraction)) return err("slip_ratio_fraction", "must be in (0, 1]");
  if (!positive(p.support_deficit_n)) return err("support_deficit_n", "must be positive [N]");
  if (p.slip_window_cycles < 2 || p.slip_window_cycles > kMaxSlipWindowCycles)
    return err("slip_window_cycles", "must be in 2..32 [cycles]");
  if (!positive(p.slip_closing_m)) return err("slip_closing_m", "must be positive [m]");
  if (!positive(p.slip_rise_min_n)) return err("slip_rise_min_n", "must be positive [N]");
  if (p.slip_cycles < 1) return err("slip_cycles", "must be >= 1 [cycles]");
  if (!positive(p.gravity_m_s2)) return err("gravity_m_s2", "must be positive [m/s^2]");
  if (!positive(p.balance_deficit_n)) return err("balance_deficit_n", "must be positive [N]");
  if (!std::isfinite(p.balance_deficit_fraction) || p.balance_deficit_fraction < 0.0 ||
      p.balance_deficit_fraction >= 1.0)
    return err("balance_deficit_fraction", "must be in [0, 1)");
  if (p.balance_accel_cycles < 1 || p.balance_accel_cycles > kMaxAccelCycles)
    return err("balance_accel_cycles", "must be in 1..16 [cycles]");
  if (!positive(p.balance_ref_time_constant_s)) return err("balance_ref_time_constant_s", "must be positive [s]");
  if (!positive(p.balance_ref_rise_time_constant_s))
    return err("balance_ref_rise_time_constant_s", "must be positive [s]");
  if (!positive(p.balance_settle_s)) return err("balance_settle_s", "must be positive [s]");
  if (!positive(p.balance_lift_speed_m_s)) return err("balance_lift_speed_m_s", "must be positive [m/s]");
  if (!positive(p.regulation_error_n)) return err("regulation_error_n", "must be positive [N]");
  if (!positive(p.regulation_s)) return err("regulation_s", "must be positive [s]");
  if (!positive(p.regulation_settle_s)) return err("regulation_settle_s", "must be positive [s]");
  if (!positive(p.ft_stale_s) || p.ft_stale_s < p.period_s)
    return err("ft_stale_s", "must be finite and >= period_s [s]");
  if (p.crush_limit_n <= p.contact_lost_n) return err("crush_limit_n", "must be greater than contact_lost_n [N]");
  return std::nullopt;
}

GraspMonitor::GraspMonitor(const GraspMonitorParams& params) : params_(params) {
  if (auto e = validate(params)) throw std::invalid_argument(e->field + ": " + e->message);
}

void GraspMonitor::latch(GraspFault fault, double t_s) noexcept {
  if (faults_.active[idx(fault)]) return;
  faults_.active[idx(fault)] = true;
  faults_.t_detected_s[idx(fault)] = t_s;
}

void GraspMonitor::reset() noexcept {
  faults_.reset();
  diag_ = GraspMonitorDiagnostics{};
  for (auto& ring : force_ring_) ring.fill(Vector3d::Zero());
  sep_ring_.fill(0.0);
  ring_next_ = ring_count_ = 0;
  crush_count_.fill(0);
  contact_lost_count_.fill(0);
  squeeze_loss_count_.fill(0);
  squeeze_peak_.fill(0.0);
  ratio_count_.fill(0);
  deficit_count_ = relative_motion_count_ = 0;
  pos_hist_.fill(Vector3d::Zero());
  pos_t_hist_.fill(0.0);
  pos_next_ = pos_count_ = 0;
  self_weight_n_ = 0.0;
  self_weight_valid_ = false;
  inertial_count_ = 0;
  balance_armed_ = false;
  balance_settle_count_ = 0;
  regulation_armed_.fill(false);
  regulation_count_.fill(0);
  regulation_settle_count_.fill(0);
  sep_hist_.fill(0.0);
  squeeze_hist_.fill(0.0);
  hist_next_ = hist_count_ = 0;
  segment_active_ = prev_segment_valid_ = false;
  segment_sep_m_ = segment_f_n_ = segment_t_s_ = prev_segment_sep_m_ = prev_segment_f_n_ = 0.0;
  k_grasp_n_m_ = 0.0;
  stiff_count_ = 0;
}

void GraspMonitor::update(const GraspMonitorInput& in) noexcept {
  const GraspMonitorParams& p = params_;
  const double t = in.t_s;

  // Sensor health first: these hold whatever the force values are.
  for (int i = 0; i < 2; ++i) {
    if (in.ft_saturated[uz(i)]) latch(GraspFault::kFtSaturation, t);
    if (std::isfinite(in.ft_sample_age_s[uz(i)]) && in.ft_sample_age_s[uz(i)] > p.ft_stale_s)
      latch(GraspFault::kFtStale, t);
  }

  // A non-finite number or a non-unit direction: latch and leave the filters untouched, so that the
  // state after a bad cycle is the state before it.
  const bool finite = std::isfinite(t) && in.F_L_B.allFinite() && in.F_R_B.allFinite() &&
                      std::isfinite(in.f_L_setpoint_n) && std::isfinite(in.f_R_setpoint_n) &&
                      std::isfinite(in.weight_estimate_n) && std::isfinite(in.pad_separation_m) &&
                      std::isfinite(in.pad_closing_speed_m_s) && std::isfinite(in.ft_sample_age_s[0]) &&
                      std::isfinite(in.ft_sample_age_s[1]) && in.p_object_B.allFinite();
  if (!finite || !unit_enough(in.n_L_B) || !unit_enough(in.n_R_B) || !unit_enough(in.h_LR_B) ||
      !unit_enough(in.h_g_B)) {
    latch(GraspFault::kInvalidInput, std::isfinite(t) ? t : 0.0);
    return;
  }
  const Vector3d h = in.h_LR_B.normalized();
  const Vector3d hg = in.h_g_B.normalized();
  const std::array<Vector3d, 2> n{in.n_L_B.normalized(), in.n_R_B.normalized()};
  const std::array<Vector3d, 2> F{in.F_L_B, in.F_R_B};
  const std::array<double, 2> sign{1.0, -1.0};  // f_L = h.F_L, f_R = -h.F_R
  const std::array<double, 2> setpoint{in.f_L_setpoint_n, in.f_R_setpoint_n};

  // Moving average of the forces.
  // Moving average of the forces, and of the separation with the same lag (the stiffness secant
  // divides one by the other: unequal lags would distort it whenever the closing speed changes).
  for (int i = 0; i < 2; ++i) force_ring_[uz(i)][uz(ring_next_)] = F[uz(i)];
  sep_ring_[uz(ring_next_)] = in.pad_separation_m;
  ring_next_ = (ring_next_ + 1) % p.filter_samples;
  if (ring_count_ < p.filter_samples) ++ring_count_;
  std::array<Vector3d, 2> Ff{Vector3d::Zero(), Vector3d::Zero()};
  double sep_f = 0.0;
  for (int k = 0; k < ring_count_; ++k) {
    for (int i = 0; i < 2; ++i) Ff[uz(i)] += force_ring_[uz(i)][uz(k)];
    sep_f += sep_ring_[uz(k)];
  }
  for (auto& v : Ff) v /= static_cast<double>(ring_count_);
  sep_f /= static_cast<double>(ring_count_);

  bool slip_squeeze = false, slip_ratio = false;
  for (int i = 0; i < 2; ++i) {
    const auto u = uz(i);
    const double f_raw = sign[u] * h.dot(F[u]);
    const double N_raw = n[u].dot(F[u]);
    const double f_filt = sign[u] * h.dot(Ff[u]);
    const double N_filt = n[u].dot(Ff[u]);
    const double t_filt = (Ff[u] - N_filt * n[u]).norm();
    const double ratio = N_filt >= p.contact_lost_n ? t_filt / N_filt : 0.0;
    diag_.squeeze_n[u] = f_raw;
    diag_.squeeze_filt_n[u] = f_filt;
    diag_.normal_n[u] = N_raw;
    diag_.slip_ratio[u] = ratio;

    // crush (a): raw squeeze over the limit.
    if (count(f_raw > p.crush_limit_n, crush_count_[u], p.crush_cycles)) {
      if (!faults_[GraspFault::kCrush]) faults_.crush_cause = CrushCause::kForceLimit;
      latch(GraspFault::kCrush, t);
    }
    // contact lost: raw normal force under the floor while squeezing.
    if (count(in.squeezing && N_raw < p.contact_lost_n, contact_lost_count_[u], p.contact_lost_cycles))
      latch(GraspFault::kContactLost, t);
    // slip (a): squeeze loss against the established squeeze: min(setpoint, peak since squeezing began),
    // so a squeeze still building up or a raised setpoint is not a loss.
    squeeze_peak_[u] = in.squeezing ? std::max(squeeze_peak_[u], f_filt) : 0.0;
    const double established = std::min(setpoint[u], squeeze_peak_[u]);
    slip_squeeze |= count(in.squeezing && established > 0.0 && f_filt < p.squeeze_loss_fraction * established,
                          squeeze_loss_count_[u], p.slip_cycles);
    // force regulation: armed once the pad's squeeze has settled within 1 N of its set-point for
    // regulation_settle_s (the first squeeze overshoots by design: "push in hard, back off slowly").
    const double err_f = f_filt - setpoint[u];
    diag_.squeeze_error_n[u] = err_f;
    if (!in.squeezing) {
      regulation_armed_[u] = false;
      regulation_settle_count_[u] = 0;
    } else if (count(std::abs(err_f) <= 1.0, regulation_settle_count_[u],
                     static_cast<int>(std::ceil(p.regulation_settle_s / p.period_s - 1e-9)))) {
      regulation_armed_[u] = true;
    }
    if (count(regulation_armed_[u] && std::abs(err_f) > p.regulation_error_n, regulation_count_[u],
              static_cast<int>(std::ceil(p.regulation_s / p.period_s - 1e-9))))
      latch(GraspFault::kForceRegulation, t);
    // slip (b): friction use near mu.
    slip_ratio |= count(in.squeezing && N_filt >= p.contact_lost_n && ratio > p.slip_ratio_fraction * p.mu_nominal,
                        ratio_count_[u], p.slip_cycles);
  }

  // slip (c): support deficit when carried.
  const double support = -hg.dot(Ff[0] + Ff[1]);
  const double deficit = in.lifted && in.weight_estimate_n > 0.0 ? in.weight_estimate_n - support : 0.0;
  diag_.support_n = support;
  diag_.support_deficit_n = deficit;
  const bool slip_deficit = count(in.lifted && in.weight_estimate_n > 0.0 && deficit > p.support_deficit_n,
                                  deficit_count_, p.slip_cycles);

  // slip (e): the support a rigidly held object of weight W_ref needs at the pads' acceleration.
  const int span = p.balance_accel_cycles;
  const int pos_len = 2 * span + 1;
  // Positions enter the ring only when their measurement is new; the second difference uses their
  // own times (uniform in lockstep, jittered on a real link).
  const double t_pos = std::isfinite(in.p_object_t_s) ? in.p_object_t_s : in.t_s;
  const int newest_prev = (pos_next_ + pos_len - 1) % pos_len;
  if (pos_count_ == 0 || t_pos > pos_t_hist_[uz(newest_prev)]) {
    pos_hist_[uz(pos_next_)] = in.p_object_B;
    pos_t_hist_[uz(pos_next_)] = t_pos;
    pos_next_ = (pos_next_ + 1) % pos_len;
    if (pos_count_ < pos_len) ++pos_count_;
  }
  const int i2 = (pos_next_ + pos_len - 1) % pos_len;  // newest
  const int i1 = (pos_next_ + pos_len - 1 - span) % pos_len;
  const int i0 = pos_next_ % pos_len;  // oldest, valid once the ring is full
  const double dt_a = std::max(pos_t_hist_[uz(i2)] - pos_t_hist_[uz(i1)], 1e-6);
  const double dt_b = std::max(pos_t_hist_[uz(i1)] - pos_t_hist_[uz(i0)], 1e-6);
  const Vector3d v_O = (pos_hist_[uz(i2)] - pos_hist_[uz(i1)]) / dt_a;
  const Vector3d a_O = 2.0 * (v_O - (pos_hist_[uz(i1)] - pos_hist_[uz(i0)]) / dt_b) / (dt_a + dt_b);
  bool slip_inertial = false;
  diag_.inertial_deficit_n = 0.0;
  const double v_up = -hg.dot(v_O);
  // Carried, or being lifted (the pads rising): from then on the support may not fall short of
  // what a rigidly held object needs.
  const bool watch = in.squeezing && pos_count_ == pos_len && (in.lifted || v_up > p.balance_lift_speed_m_s);
  if (watch) {
    const double a_up = -hg.dot(a_O);
    const double g_eff = std::max(p.gravity_m_s2 + a_up, 0.1 * p.gravity_m_s2);
    const double w_c = support * p.gravity_m_s2 / g_eff;  // weight the support implies
    diag_.accel_up_m_s2 = a_up;
    if (!self_weight_valid_) {
      self_weight_n_ = w_c;
      self_weight_valid_ = true;
    }
    const double w_ref = in.weight_estimate_n > 0.0 ? in.weight_estimate_n : self_weight_n_;
    const double threshold = p.balance_deficit_n + p.balance_deficit_fraction * std::max(w_ref, 0.0);
    const double d_e = w_ref * g_eff / p.gravity_m_s2 - support;
    diag_.reference_weight_n = w_ref;
    diag_.inertial_deficit_n = d_e;
    // Until the support has settled (|D_e| < threshold / 2 for balance_settle_s: after lift-off the
    // object rings on the pads' shear compliance) the self-made reference follows w_c with the rise
    // time constant both ways and the rule is disarmed. Armed, the reference follows the load onto
    // the pads at once and drifts down only slowly, and not while the support is short.
    if (count(std::abs(d_e) < 0.5 * threshold, balance_settle_count_,
              static_cast<int>(std::ceil(p.balance_settle_s / p.period_s - 1e-9))))
      balance_armed_ = true;
    const double rise = 1.0 - std::exp(-p.period_s / p.balance_ref_rise_time_constant_s);
    if (!balance_armed_ || w_c > self_weight_n_) self_weight_n_ += rise * (w_c - self_weight_n_);
    else if (d_e < 0.5 * threshold)
      self_weight_n_ += (1.0 - std::exp(-p.period_s / p.balance_ref_time_constant_s)) * (w_c - self_weight_n_);
    slip_inertial = count(balance_armed_ && d_e > threshold, inertial_count_, p.slip_cycles);
  } else {
    inertial_count_ = 0;
    self_weight_valid_ = false;  // the next lift makes a new reference
    balance_armed_ = false;
    balance_settle_count_ = 0;
  }

  // slip (d): closing without a squeeze rise over the window; the window restarts whenever the
  // squeeze controller is off, so the approach never counts.
  const double f_mean = 0.5 * (diag_.squeeze_filt_n[0] + diag_.squeeze_filt_n[1]);
  bool slip_motion = false;
  if (in.squeezing) {
    const int len = p.slip_window_cycles + 1;  // window of W cycles needs W + 1 samples
    sep_hist_[uz(hist_next_)] = in.pad_separation_m;
    squeeze_hist_[uz(hist_next_)] = f_mean;
    const int oldest = (hist_next_ + 1) % len;  // valid once the ring is full
    hist_next_ = (hist_next_ + 1) % len;
    if (hist_count_ < len) ++hist_count_;
    if (hist_count_ == len) {
      diag_.window_closing_m = sep_hist_[uz(oldest)] - in.pad_separation_m;
      diag_.window_rise_n = f_mean - squeeze_hist_[uz(oldest)];
      slip_motion = count(diag_.window_closing_m >= p.slip_closing_m && diag_.window_rise_n < p.slip_rise_min_n,
                          relative_motion_count_, p.slip_cycles);
    } else {
      relative_motion_count_ = 0;
    }
  } else {
    hist_next_ = hist_count_ = 0;
    relative_motion_count_ = 0;
    diag_.window_closing_m = diag_.window_rise_n = 0.0;
  }

  if (slip_squeeze || slip_ratio || slip_deficit || slip_motion || slip_inertial) {
    if (!faults_[GraspFault::kSlip]) {
      faults_.slip_cause = slip_squeeze   ? SlipCause::kSqueezeLoss
                           : slip_ratio   ? SlipCause::kFrictionRatio
                           : slip_deficit ? SlipCause::kSupportDeficit
                           : slip_motion  ? SlipCause::kRelativeMotion
                                          : SlipCause::kInertialDeficit;
    }
    latch(GraspFault::kSlip, t);
  }

  // crush (b): secant stiffness over closing segments.
  const bool in_contact = f_mean >= p.contact_lost_n;
  if (!in_contact && !in.squeezing) {
    k_grasp_n_m_ = 0.0;  // free pads: the next contact is a new grasp
    stiff_count_ = 0;
  }
  if (in_contact && in.pad_closing_speed_m_s < -p.stiffness_min_closing_speed_m_s) {
    if (!segment_active_ || t - segment_t_s_ > p.stiffness_window_max_s) {
      if (segment_active_) stiff_count_ = 0;  // too slow to count as "keep closing"
      segment_active_ = true;
      prev_segment_valid_ = false;
      segment_sep_m_ = sep_f;
      segment_f_n_ = f_mean;
      segment_t_s_ = t;
    } else if (segment_sep_m_ - sep_f >= p.stiffness_window_m) {
      const double k = (f_mean - segment_f_n_) / (segment_sep_m_ - sep_f);
      diag_.stiffness_n_m = k;
      const double setpoint_mean = 0.5 * (setpoint[0] + setpoint[1]);
      if (k_grasp_n_m_ <= 0.0) {
        // The reference spans two segments (half the noise of one).
        const double k_ref = prev_segment_valid_ ? (f_mean - prev_segment_f_n_) / (prev_segment_sep_m_ - sep_f) : 0.0;
        if (k_ref > 0.0 && setpoint_mean > 0.0 && f_mean >= p.stiffness_ref_fraction * setpoint_mean)
          k_grasp_n_m_ = k_ref;
      } else if (count(k > p.stiffness_rise_ratio * k_grasp_n_m_, stiff_count_, p.stiffness_segments)) {
        if (!faults_[GraspFault::kCrush]) faults_.crush_cause = CrushCause::kStiffness;
        latch(GraspFault::kCrush, t);
      }
      prev_segment_valid_ = true;
      prev_segment_sep_m_ = segment_sep_m_;
      prev_segment_f_n_ = segment_f_n_;
      segment_sep_m_ = sep_f;
      segment_f_n_ = f_mean;
      segment_t_s_ = t;
    }
  } else {
    segment_active_ = false;
    prev_segment_valid_ = false;
    stiff_count_ = 0;
  }
  diag_.stiffness_grasp_n_m = k_grasp_n_m_;
}

}  // namespace dualarm::control

// Grasp monitor tests (control/grasp_monitor.hpp, docs/monitors.md). Every force series comes from
// a simple physical story: a deformable object f = c x^e squeezed between two pads, carried against
// gravity with the tangential load shared by the pads (F_L + F_R = -W h_g plus any net force the story
// states), with seeded Gaussian noise of 0.06 N per axis on each sensor and 0.5 um on the separation.
//  - nominal holds (static hold, lifts, a 36 deg rotation with +-5 N internal-force spikes, a rolling
//    internal load with +-8 N impact spikes every second): no fault over 60 s, several seeds;
//  - each fault injected at a known time is detected within its bound; latencies are printed
//    ("[latency] ...") and quoted in docs/monitors.md;
//  - latching, reset, t_detected_s; one validation case per field.
#include <dualarm/control/grasp_monitor.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace dualarm::control {
namespace {

constexpr double kT = 0.002;
constexpr double kG = 9.81;
constexpr double kNoiseN = 0.06;
constexpr double kSepNoiseM = 0.5e-6;

// What the world is doing at time t (noise-free).
struct Truth {
  Vector3d F_L = Vector3d::Zero(), F_R = Vector3d::Zero();
  Vector3d n_L = Vector3d::UnitX(), n_R = -Vector3d::UnitX();
  Vector3d h = Vector3d::UnitX(), hg = -Vector3d::UnitZ();
  double fLd = 20.0, fRd = 20.0, W_est = 0.0;
  bool lifted = false, squeezing = false;
  double sep = 0.3;
  Vector3d p_O = Vector3d::Zero();  // object position from the pads' kinematics
  std::array<bool, 2> sat{};
  std::array<double, 2> age{0.0005, 0.0005};
};
using Story = std::function<Truth(double)>;

// Pad forces from squeezes and tangential vectors (f_L = h.F_L, f_R = -h.F_R).
void set_forces(Truth& w, double fL, double fR, const Vector3d& T_L, const Vector3d& T_R) {
  w.F_L = fL * w.h + T_L;
  w.F_R = -fR * w.h + T_R;
}

double min_jerk(double s) {  // 0..1 -> 0..1
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}
double min_jerk_acc(double s, double duration) {  // d2/dt2 of min_jerk(t / duration)
  if (s <= 0.0 || s >= 1.0) return 0.0;
  return (60.0 * s - 180.0 * s * s + 120.0 * s * s * s) / (duration * duration);
}
double half_sine(double t, double t0, double width) {
  return (t >= t0 && t < t0 + width) ? std::sin(std::numbers::pi * (t - t0) / width) : 0.0;
}

// An object from Table I, squeezed by pads that approach at 5 mm/s from 3 mm out, stop at the
// squeeze setpoint (the paper's approach "until a pre-specified target contact force is met"), then
// take the weight off the table in 0.3 s; the weight estimate is then the measured support + 0.1 N.
struct Grasp {
  double mass_kg = 1.34;                   // Cooler
  double width_m = 0.320;                  // distance between contacts
  double c = 20.0 / std::pow(0.002, 1.5);  // f = c x^e: 20 N at 2 mm (highly rigid)
  double e = 1.5;
  double squeeze_n = 20.0;
  double approach_m_s = 0.005;
  double gap_m = 0.003;
  double tilt_rad = 0.0;  // non-parallel surfaces: both pad normals turned about z by +-tilt

  double W() const { return mass_kg * kG; }
  double force(double x) const { return x > 0.0 ? c * std::pow(x, e) : 0.0; }
  double compression(double f) const { return f > 0.0 ? std::pow(f / c, 1.0 / e) : 0.0; }
  double t_grasp() const { return (gap_m + compression(squeeze_n)) / approach_m_s; }
  double t_lifted() const { return t_grasp() + 0.3; }

  // The base state: approach, squeeze, lift-off; afterwards held at the squeeze with the weight
  // shared equally. Stories modify the result.
  Truth base(double t) const {
    Truth w;
    w.fLd = w.fRd = squeeze_n;
    const double sep0 = width_m + gap_m;
    double x = approach_m_s * t - gap_m;
    if (t >= t_grasp()) x = compression(squeeze_n);
    w.sep = sep0 - gap_m - x;
    const double f = force(x);
    double share = 0.0;  // fraction of the weight on the pads
    if (t >= t_grasp()) {
      w.squeezing = true;
      share = std::clamp((t - t_grasp()) / 0.3, 0.0, 1.0);
    }
    if (t >= t_lifted()) {
      w.lifted = true;
      w.W_est = W() + 0.1;
    }
    const Vector3d T = -0.5 * share * W() * w.hg;  // each pad carries half, pointing up
    set_forces(w, f, f, T, T);
    w.n_L = Eigen::AngleAxisd(tilt_rad, Vector3d::UnitZ()) * w.h;
    w.n_R = Eigen::AngleAxisd(-tilt_rad, Vector3d::UnitZ()) * (-w.h);
    return w;
  }
};

struct RunResult {
  GraspFaults faults;
  GraspMonitorDiagnostics last;
  double max_ratio = 0.0, max_deficit = 0.0, min_squeeze = 1e9, max_squeeze = 0.0;
  double max_stiffness_ratio = 0.0;
  double max_inertial_margin = -1e9;  // slip (e): max D_e / threshold
};

// Runs a story at 500 Hz with sensor noise; the closing speed is a 5-cycle difference of the
// measured separation, as a kinematics-based estimator would give it.
RunResult run(const Story& story, double t_end, std::uint64_t seed, const GraspMonitorParams& params = {},
              bool stop_on_fault = false) {
  GraspMonitor mon(params);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, kNoiseN), sep_noise(0.0, kSepNoiseM);
  std::array<double, 6> sep_ring{};
  RunResult r;
  const auto n = static_cast<long>(std::llround(t_end / kT));
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * kT;
    const Truth w = story(t);
    GraspMonitorInput in;
    in.t_s = t;
    in.F_L_B = w.F_L + Vector3d(noise(rng), noise(rng), noise(rng));
    in.F_R_B = w.F_R + Vector3d(noise(rng), noise(rng), noise(rng));
    in.n_L_B = w.n_L;
    in.n_R_B = w.n_R;
    in.h_LR_B = w.h;
    in.h_g_B = w.hg;
    in.f_L_setpoint_n = w.fLd;
    in.f_R_setpoint_n = w.fRd;
    in.weight_estimate_n = w.W_est;
    in.lifted = w.lifted;
    in.pad_separation_m = w.sep + sep_noise(rng);
    in.p_object_B = w.p_O + Vector3d(sep_noise(rng), sep_noise(rng), sep_noise(rng));
    const auto slot = static_cast<std::size_t>(k % 6);
    const auto old = static_cast<std::size_t>((k + 1) % 6);
    sep_ring[slot] = in.pad_separation_m;
    in.pad_closing_speed_m_s = k >= 5 ? (sep_ring[slot] - sep_ring[old]) / (5.0 * kT) : 0.0;
    in.ft_saturated = w.sat;
    in.ft_sample_age_s = w.age;
    in.squeezing = w.squeezing;
    mon.update(in);
    const auto& d = mon.diagnostics();
    r.max_ratio = std::max({r.max_ratio, d.slip_ratio[0], d.slip_ratio[1]});
    r.max_deficit = std::max(r.max_deficit, d.support_deficit_n);
    if (d.reference_weight_n > 0.0 && d.inertial_deficit_n != 0.0)
      r.max_inertial_margin = std::max(
          r.max_inertial_margin,
          d.inertial_deficit_n / (params.balance_deficit_n + params.balance_deficit_fraction * d.reference_weight_n));
    if (w.squeezing) r.min_squeeze = std::min({r.min_squeeze, d.squeeze_filt_n[0], d.squeeze_filt_n[1]});
    r.max_squeeze = std::max({r.max_squeeze, d.squeeze_n[0], d.squeeze_n[1]});
    if (d.stiffness_grasp_n_m > 0.0)
      r.max_stiffness_ratio = std::max(r.max_stiffness_ratio, d.stiffness_n_m / d.stiffness_grasp_n_m);
    if (stop_on_fault && mon.faults().any()) break;
  }
  r.faults = mon.faults();
  r.last = mon.diagnostics();
  return r;
}

std::string fault_list(const GraspFaults& f) {
  std::string s;
  for (std::size_t i = 0; i < kNumGraspFaults; ++i)
    if (f.active[i]) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%s@%.3f ", to_string(static_cast<GraspFault>(i)), f.t_detected_s[i]);
      s += buf;
    }
  return s.empty() ? "none" : s;
}

// Latency in cycles from the onset time (the first cycle at or after t_onset).
int latency_cycles(double t_detected, double t_onset) {
  return static_cast<int>(std::llround(t_detected / kT) - static_cast<long>(std::ceil(t_onset / kT - 1e-9)));
}

void print_latency(const char* name, int cycles, int bound, const std::string& extra = "") {
  std::printf("[latency] %-28s %2d cycles = %4.1f ms (bound %d cycles = %.0f ms) %s\n", name, cycles, cycles * kT * 1e3,
              bound, bound * kT * 1e3, extra.c_str());
}

constexpr std::array<std::uint64_t, 3> kSeeds{1, 22, 333};

// ---------------------------------------------------------------------------------------------
// Nominal holds: no fault over 60 s.

void expect_no_fault(const Story& story, const char* name) {
  for (auto seed : kSeeds) {
    const RunResult r = run(story, 60.0, seed);
    EXPECT_FALSE(r.faults.any()) << name << " seed " << seed << ": " << fault_list(r.faults);
    if (seed == kSeeds[0])
      std::printf(
          "[nominal] %-16s 60 s x %zu seeds: faults none; max slip ratio %.2f (limit %.2f), max "
          "support deficit %.2f N (limit %.1f), squeeze %.1f..%.1f N (limits %.1f, %.1f), "
          "max k/k_grasp %.2f (limit %.1f), max D_e / threshold %.2f (limit 1)\n",
          name, kSeeds.size(), r.max_ratio, 0.9 * 0.8, r.max_deficit, 2.0, r.min_squeeze, r.max_squeeze, 10.0, 60.0,
          r.max_stiffness_ratio, 3.0, r.max_inertial_margin);
  }
}

TEST(GraspMonitorNominal, StaticHoldPlasticTubNonParallel) {
  Grasp g;
  g.mass_kg = 0.622;  // Plastic Tub: deformable, non-parallel surfaces
  g.width_m = 0.355;
  g.c = 20.0 / std::pow(0.010, 1.5);  // 20 N at 10 mm
  g.tilt_rad = 8.0 * std::numbers::pi / 180.0;
  expect_no_fault([g](double t) { return g.base(t); }, "static_hold");
}

TEST(GraspMonitorNominal, RepeatedLiftsCooler) {
  // Up 0.15 m in 1.5 s, hold 1.5 s, down, hold: vertical acceleration (min-jerk, peak 0.38 m/s^2)
  // changes the support by m a.
  Grasp g;
  const double t0 = g.t_lifted() + 1.0, move = 1.5, period = 6.0, d = 0.15;
  expect_no_fault(
      [g, t0, move, period, d](double t) {
        Truth w = g.base(t);
        if (t < t0) return w;
        const double tau = std::fmod(t - t0, period);
        double a = 0.0, z = 0.0;
        if (tau < move) a = d * min_jerk_acc(tau / move, move);
        else if (tau >= 0.5 * period && tau < 0.5 * period + move)
          a = -d * min_jerk_acc((tau - 0.5 * period) / move, move);
        if (tau < 0.5 * period) z = d * min_jerk(tau / move);
        else z = d * (1.0 - min_jerk((tau - 0.5 * period) / move));
        w.p_O = -z * w.hg;  // the pads' kinematics see the lift
        // Newton on the object: F_L + F_R + m g h_g = m a (up = -h_g).
        const Vector3d T = -0.5 * g.mass_kg * (kG + a) * w.hg;
        set_forces(w, g.squeeze_n, g.squeeze_n, T, T);
        return w;
      },
      "lift");
}

TEST(GraspMonitorNominal, RepeatedLiftsCoolerBeforeTheWeightIsLatched) {
  // As RepeatedLiftsCooler, with no weight estimate at all (W_est = 0: before the latch): slip (e)
  // runs on its own reference and must take the m a of the lifts for what it is.
  Grasp g;
  const double t0 = g.t_lifted() + 1.0, move = 1.5, period = 6.0, d = 0.15;
  expect_no_fault(
      [g, t0, move, period, d](double t) {
        Truth w = g.base(t);
        w.W_est = 0.0;
        if (t < t0) return w;
        const double tau = std::fmod(t - t0, period);
        double a = 0.0, z = 0.0;
        if (tau < move) a = d * min_jerk_acc(tau / move, move);
        else if (tau >= 0.5 * period && tau < 0.5 * period + move)
          a = -d * min_jerk_acc((tau - 0.5 * period) / move, move);
        if (tau < 0.5 * period) z = d * min_jerk(tau / move);
        else z = d * (1.0 - min_jerk((tau - 0.5 * period) / move));
        w.p_O = -z * w.hg;
        const Vector3d T = -0.5 * g.mass_kg * (kG + a) * w.hg;
        set_forces(w, g.squeeze_n, g.squeeze_n, T, T);
        return w;
      },
      "lift_no_latch");
}

TEST(GraspMonitorNominal, Rotation36DegWithInertialSpikes) {
  // The Cooler rotated 0 -> 36 deg -> 0 about the horizontal axis normal to h_LR (min-jerk, 2 s per
  // move, 3 s hold), the setpoints following eqs. 16-17 (delta = 0.2), and +5 N / -5 N internal-force
  // spikes (60 ms half-sines) at the start and end of every move. The separation follows the mean
  // squeeze through the object's own stiffness law.
  Grasp g;
  const double t0 = g.t_lifted() + 1.0, move = 2.0, period = 10.0, delta = 0.2;
  const double theta_max = 36.0 * std::numbers::pi / 180.0;
  expect_no_fault(
      [g, t0, move, period, delta, theta_max](double t) {
        Truth w = g.base(t);
        if (t < t0) return w;
        const double tau = std::fmod(t - t0, period);
        double theta = 0.0, spike = 0.0;
        if (tau < move) theta = theta_max * min_jerk(tau / move);
        else if (tau < 0.5 * period) theta = theta_max;
        else if (tau < 0.5 * period + move) theta = theta_max * (1.0 - min_jerk((tau - 0.5 * period) / move));
        for (double ts : {0.0, 0.5 * period})
          spike += 5.0 * (half_sine(tau, ts, 0.06) - half_sine(tau, ts + move - 0.06, 0.06));
        w.h = Vector3d(std::cos(theta), 0.0, -std::sin(theta));  // h . h_g = sin(theta): R is lower
        w.n_L = w.h;
        w.n_R = -w.h;
        const double x = w.h.dot(w.hg);
        const double alpha = x > delta ? 0.0 : (x < -delta ? 1.0 : 0.5 - x / (2.0 * delta));
        const double eta_g = g.W() * x;
        w.fLd = g.squeeze_n - alpha * eta_g;
        w.fRd = g.squeeze_n + (1.0 - alpha) * eta_g;
        const double fL = w.fLd + spike, fR = w.fRd + spike;
        const Vector3d T = -0.5 * g.W() * (w.hg - x * w.h);  // weight normal to h, shared
        set_forces(w, fL, fR, T, T);
        w.sep = g.width_m - g.compression(0.5 * (fL + fR));
        return w;
      },
      "rotation_36deg");
}

TEST(GraspMonitorNominal, MovingInternalLoadWithImpactSpikes) {
  // Plastic Bucket (1.08 kg) with a 0.9 kg ball rolling along h_LR between +-0.12 m, hitting a wall
  // every second: the pads stop the ball with a 16 N net push (30 ms half-sine; impulse 0.31 N s =
  // 0.9 kg x 0.34 m/s), +8 N on the struck side's squeeze and -8 N on the other. The tangential
  // (vertical) load shifts toward the ball's side by moments about the contacts.
  Grasp g;
  g.mass_kg = 1.08 + 0.9;
  g.width_m = 0.360;
  g.c = 20.0 / std::pow(0.008, 1.5);
  const double t0 = g.t_lifted() + 0.5, m_ball = 0.9, y_max = 0.12;
  expect_no_fault(
      [g, t0, m_ball, y_max](double t) {
        Truth w = g.base(t);
        if (t < t0) return w;
        const double tau = std::fmod(t - t0, 2.0);
        // triangle: from -y_max to +y_max in 1 s, back in 1 s; impact at tau = 1 (right) and 0/2 (left)
        const double y = tau < 1.0 ? -y_max + 2.0 * y_max * tau : y_max - 2.0 * y_max * (tau - 1.0);
        const double hit_R = half_sine(tau, 1.0, 0.03), hit_L = half_sine(tau, 0.0, 0.03);
        const double fL = g.squeeze_n - 8.0 * hit_R + 8.0 * hit_L;
        const double fR = g.squeeze_n + 8.0 * hit_R - 8.0 * hit_L;
        const double W_bucket = (g.mass_kg - m_ball) * kG, W_ball = m_ball * kG;
        const double T_L = 0.5 * W_bucket + W_ball * (0.5 - y / g.width_m);
        const double T_R = W_bucket + W_ball - T_L;
        set_forces(w, fL, fR, -T_L * w.hg, -T_R * w.hg);
        return w;
      },
      "moving_load");
}

TEST(GraspMonitorNominal, SetpointStepsOnDeformableTub) {
  // The carried Plastic Tub with the squeeze setpoint stepped 20 -> 40 -> 20 N every 5 s (the paper
  // raises the setpoint for rigid objects); the squeeze follows with a 0.3 s lag and the pads close
  // (up to ~20 mm/s) and open as the object's stiffness law dictates.
  Grasp g;
  g.mass_kg = 0.622;
  g.width_m = 0.355;
  g.c = 20.0 / std::pow(0.010, 1.5);
  const double t0 = g.t_lifted() + 1.0;
  expect_no_fault(
      [g, t0](double t) {
        Truth w = g.base(t);
        if (t < t0) return w;
        const double tau = std::fmod(t - t0, 10.0);
        const bool high = tau < 5.0;
        const double since = high ? tau : tau - 5.0;
        const double from = high ? 20.0 : 40.0, to = high ? 40.0 : 20.0;
        const bool first = t - t0 < 5.0;
        const double f = first && high ? 20.0 + 20.0 * (1.0 - std::exp(-since / 0.3))
                                       : to + (from - to) * std::exp(-since / 0.3);
        w.fLd = w.fRd = to;
        const Vector3d T = -0.5 * g.W() * w.hg;
        set_forces(w, f, f, T, T);
        w.sep = g.width_m - g.compression(f);
        return w;
      },
      "setpoint_steps");
}

// ---------------------------------------------------------------------------------------------
// Fault injection: each detected within its bound.

TEST(GraspMonitorCrush, ForceRampDetectedWithinTwoCycles) {
  Grasp g;
  const double t0 = g.t_lifted() + 0.5;
  for (double rate : {100.0, 1000.0, 10000.0}) {  // squeeze rise [N/s]
    for (auto seed : kSeeds) {
      const Story story = [g, t0, rate](double t) {
        Truth w = g.base(t);
        if (t < t0) return w;
        const double f = g.squeeze_n + rate * (t - t0);
        const Vector3d T = -0.5 * g.W() * w.hg;
        set_forces(w, f, f, T, T);
        w.sep = g.width_m - g.compression(f);
        return w;
      };
      const RunResult r = run(story, t0 + 1.0, seed, {}, true);
      const double t_cross = t0 + (60.0 - g.squeeze_n) / rate;
      ASSERT_TRUE(r.faults[GraspFault::kCrush]) << fault_list(r.faults);
      const int lat = latency_cycles(r.faults.t_detected(GraspFault::kCrush), t_cross + 1e-9);
      EXPECT_GE(lat, 0) << rate;
      EXPECT_LE(lat, 2) << "rate " << rate << " seed " << seed;
      if (seed == kSeeds[0])
        print_latency(("crush_force_limit " + std::to_string(static_cast<int>(rate)) + "N/s").c_str(), lat, 2,
                      std::string("cause ") + to_string(r.faults.crush_cause));
    }
  }
}

TEST(GraspMonitorCrush, StiffeningWhileClosingDetected) {
  // A deformable box (2000 N/m) whose contents bottom out at 12 mm (24 N, then 20000 N/m) while the
  // pads keep closing at 5 mm/s toward a 40 N setpoint. Detected long before the 60 N limit.
  const double k1 = 2000.0, k2 = 20000.0, x_kink = 0.012, v = 0.005, gap = 0.003;
  const double t_kink = (gap + x_kink) / v;
  const Story story = [=](double t) {
    Truth w;
    w.fLd = w.fRd = 40.0;
    const double x = v * t - gap;
    const double f = x <= 0.0 ? 0.0 : (x < x_kink ? k1 * x : k1 * x_kink + k2 * (x - x_kink));
    w.squeezing = f >= 2.0;
    w.sep = 0.353 - x;
    set_forces(w, f, f, Vector3d::Zero(), Vector3d::Zero());
    return w;
  };
  for (auto seed : kSeeds) {
    const RunResult r = run(story, t_kink + 1.0, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kCrush]) << fault_list(r.faults);
    EXPECT_EQ(r.faults.crush_cause, CrushCause::kStiffness);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kCrush), t_kink);
    // bound: (segments + 1) x window / v = 3 x 0.1 mm / 5 mm/s = 60 ms = 30 cycles
    EXPECT_LE(lat, 30) << seed;
    EXPECT_GT(r.last.stiffness_grasp_n_m, 0.75 * k1);
    EXPECT_LT(r.last.stiffness_grasp_n_m, 1.25 * k1);
    const double f_at = k1 * x_kink + k2 * v * lat * kT;
    if (seed == kSeeds[0])
      print_latency("crush_stiffness 5mm/s", lat, 30,
                    "k_grasp " + std::to_string(static_cast<int>(r.last.stiffness_grasp_n_m)) +
                        " N/m, squeeze at "
                        "detection ~" +
                        std::to_string(static_cast<int>(f_at)) + " N (force limit would need 60 N)");
  }
}

TEST(GraspMonitorSlip, FrictionLossWithGrowingSupportDeficit) {
  // Carried Cooler (W = 13.1 N at 20 N per pad needs mu >= 0.33). At t0 the pads' friction decays
  // mu(t) = 0.2 + 0.6 exp(-(t - t0) / 10 ms) (a contaminated surface); each pad's tangential force
  // saturates at mu(t) N and the object accelerates down at (W - 2 mu N) / m. Onset: the first instant
  // friction cannot carry the weight. The friction-use ratio saturates at 0.2 < 0.72: slip (b) cannot
  // see this; slip (c) and (e) must.
  Grasp g;
  const double t0 = g.t_lifted() + 1.0, tau = 0.010, mu_low = 0.2, N = g.squeeze_n;
  const double t_onset = t0 + tau * std::log(0.6 / (0.5 * g.W() / N - mu_low));
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t < t0) return w;
    const double mu = mu_low + 0.6 * std::exp(-(t - t0) / tau);
    const double T = std::min(0.5 * g.W(), mu * N);
    set_forces(w, N, N, -T * w.hg, -T * w.hg);
    return w;
  };
  for (auto seed : kSeeds) {
    const RunResult r = run(story, t0 + 0.5, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kSlip]) << fault_list(r.faults);
    // Both support rules see it; (e), inertia-compensated with a threshold of 0.2 N + 4 % W, first.
    EXPECT_TRUE(r.faults.slip_cause == SlipCause::kSupportDeficit ||
                r.faults.slip_cause == SlipCause::kInertialDeficit);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kSlip), t_onset);
    EXPECT_GE(lat, 0);
    EXPECT_LE(lat, 10) << seed;
    if (seed == kSeeds[0])
      print_latency("slip_friction_loss", lat, 10,
                    std::string("cause ") + to_string(r.faults.slip_cause) + ", final deficit " +
                        std::to_string(g.W() - 2.0 * mu_low * N).substr(0, 4) + " N");
  }
}

TEST(GraspMonitorSlip, FrictionUseApproachingMu) {
  // Carried Cooler pulled down by an external load growing at 20 N/s (support rises, no deficit):
  // the tangential/normal ratio passes 0.72 at a computable time.
  Grasp g;
  const double t0 = g.t_lifted() + 1.0, rate = 20.0, N = g.squeeze_n;
  const double t_cross = t0 + (2.0 * 0.72 * N - g.W()) / rate;
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t < t0) return w;
    const double T = 0.5 * (g.W() + rate * (t - t0));
    set_forces(w, N, N, -T * w.hg, -T * w.hg);
    return w;
  };
  for (auto seed : kSeeds) {
    const RunResult r = run(story, t0 + 2.0, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kSlip]);
    EXPECT_EQ(r.faults.slip_cause, SlipCause::kFrictionRatio);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kSlip), t_cross);
    EXPECT_GE(lat, -1);  // noise may cross a hair early on a slow ramp
    EXPECT_LE(lat, 5) << seed;
    if (seed == kSeeds[0]) print_latency("slip_friction_ratio", lat, 5, "cause friction_ratio");
  }
}

TEST(GraspMonitorSlip, SqueezeLossDetected) {
  // The squeeze on both pads collapses 20 -> 4 N in 10 ms while squeezing (pads backed off / the
  // object's wall buckled); the object not yet lifted so only the squeeze rule applies.
  Grasp g;
  const double t0 = g.t_grasp() + 0.1;
  const double t_cross = t0 + 0.010 * (20.0 - 10.0) / 16.0;
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t < t0) return w;
    const double f = std::max(4.0, 20.0 - 1600.0 * (t - t0));
    set_forces(w, f, f, Vector3d::Zero(), Vector3d::Zero());
    return w;
  };
  for (auto seed : kSeeds) {
    const RunResult r = run(story, t0 + 0.5, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kSlip]) << fault_list(r.faults);
    EXPECT_EQ(r.faults.slip_cause, SlipCause::kSqueezeLoss);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kSlip), t_cross);
    EXPECT_LE(lat, 5) << seed;
    if (seed == kSeeds[0]) print_latency("slip_squeeze_loss", lat, 5, "cause squeeze_loss");
  }
}

TEST(GraspMonitorSlip, RelativeMotionDetected) {
  // A round object (Large Ball) rolling out from between the pads: the squeeze controller closes the
  // pads at 10 mm/s to hold 20 N and the squeeze does not rise.
  Grasp g;
  g.mass_kg = 0.167;
  g.width_m = 0.334;
  g.c = 20.0 / std::pow(0.015, 1.5);
  const double t0 = g.t_lifted() + 1.0, v = 0.010;
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t >= t0) w.sep -= v * (t - t0);
    return w;
  };
  for (auto seed : kSeeds) {
    const RunResult r = run(story, t0 + 0.5, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kSlip]) << fault_list(r.faults);
    EXPECT_EQ(r.faults.slip_cause, SlipCause::kRelativeMotion);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kSlip), t0);
    EXPECT_LE(lat, 10) << seed;  // bound: 0.1 mm / 10 mm/s = 5 cycles + 2
    if (seed == kSeeds[0]) print_latency("slip_relative_motion 10mm/s", lat, 10, "cause relative_motion");
  }
}

// A Cardboard Box (0.506 kg, 20 N per pad) lifted at 48 mm/s (the grasp scenario's lift), not yet
// latched (W_est = 0). The pads ride up with the box; at t0 the friction drops to 0.08 (the
// scenario's slip fault: x0.1): each pad's tangential force saturates at 0.08 x 20 = 1.6 N, so the
// support falls 4.96 -> 3.2 N at once and the box drops out while the pads keep rising.
TEST(GraspMonitorSlip, SupportDropDuringLiftWithoutLatchedWeight) {
  Grasp g;
  g.mass_kg = 0.506;
  g.width_m = 0.353;
  g.c = 20.0 / std::pow(0.006, 1.5);
  const double v_lift = 0.048, t0 = g.t_lifted() + 0.4, mu_low = 0.08;
  const auto make = [=](bool slip) -> Story {
    return [=](double t) {
      Truth w = g.base(t);
      w.W_est = 0.0;
      if (t >= g.t_lifted()) w.p_O = -v_lift * (t - g.t_lifted()) * w.hg;
      if (t < t0 || !slip) return w;
      const double T = std::min(0.5 * g.W(), mu_low * g.squeeze_n);
      set_forces(w, g.squeeze_n, g.squeeze_n, -T * w.hg, -T * w.hg);
      return w;
    };
  };
  const Story story = make(true);
  for (auto seed : kSeeds) {
    const RunResult clean = run(make(false), t0 + 0.5, seed);
    EXPECT_FALSE(clean.faults.any()) << "no slip, no fault: " << fault_list(clean.faults);
    const RunResult r = run(story, t0 + 0.5, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kSlip]) << fault_list(r.faults);
    EXPECT_EQ(r.faults.slip_cause, SlipCause::kInertialDeficit);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kSlip), t0);
    EXPECT_GE(lat, 0);
    EXPECT_LE(lat, 5) << seed;  // bound (filter_samples - 1) + (slip_cycles - 1)
    if (seed == kSeeds[0])
      print_latency("slip_support_drop_lift", lat, 5,
                    std::string("cause ") + to_string(r.faults.slip_cause) + ", reference weight " +
                        std::to_string(r.last.reference_weight_n).substr(0, 4) + " N (self-made)");
  }
}

// The same box carried at 36 deg (h_LR tilted: the normal forces carry W sin 36 as a wedge) with a
// latched weight; friction drops to 0.08, so the pads' friction (0.08 x (20 + 22.9) = 3.4 N) falls
// short of the in-plane load W cos 36 = 4.0 N by 0.6 N: a vertical deficit of 0.47 N, far below
// slip (c)'s 2 N (the old rule saw it only when the box left the pads, 440 ms later).
TEST(GraspMonitorSlip, WedgedSlipWhileTiltedIsSeenBySmallDeficit) {
  Grasp g;
  g.mass_kg = 0.506;
  g.width_m = 0.353;
  g.c = 20.0 / std::pow(0.006, 1.5);
  const double theta_max = 36.0 * std::numbers::pi / 180.0, t0 = g.t_lifted() + 3.0, mu_low = 0.08;
  const auto make = [=](bool slip) -> Story {
    return [=](double t) {
      Truth w = g.base(t);
      if (t < g.t_lifted()) return w;
      const double theta = theta_max * min_jerk((t - g.t_lifted()) / 2.0);  // turned in 2 s
      w.h = Vector3d(std::cos(theta), 0.0, -std::sin(theta));
      w.n_L = w.h;
      w.n_R = -w.h;
      const double x = w.h.dot(w.hg), eta_g = g.W() * x;  // right pad below: it takes eta_g
      w.fLd = g.squeeze_n;
      w.fRd = g.squeeze_n + eta_g;
      const Vector3d t_dir = -(w.hg - x * w.h).normalized();  // in the pad plane, up
      double T = 0.5 * g.W() * std::sqrt(1.0 - x * x);
      if (slip && t >= t0) T = std::min(T, 0.5 * mu_low * (w.fLd + w.fRd));
      set_forces(w, w.fLd, w.fRd, T * t_dir, T * t_dir);
      return w;
    };
  };
  const Story story = make(true);
  for (auto seed : kSeeds) {
    const RunResult clean = run(make(false), t0 + 0.5, seed);
    EXPECT_FALSE(clean.faults.any()) << fault_list(clean.faults);
    const RunResult r = run(story, t0 + 0.5, seed, {}, true);
    ASSERT_TRUE(r.faults[GraspFault::kSlip]) << fault_list(r.faults);
    EXPECT_EQ(r.faults.slip_cause, SlipCause::kInertialDeficit);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kSlip), t0);
    EXPECT_GE(lat, 0);
    EXPECT_LE(lat, 10) << seed;  // 20 ms
    if (seed == kSeeds[0])
      print_latency("slip_wedged_tilted_36deg", lat, 10,
                    "deficit " + std::to_string(r.last.inertial_deficit_n).substr(0, 4) + " N, cause " +
                        to_string(r.faults.slip_cause));
  }
}

// Fig. 21 uncompensated: the Plastic Tub + plate (2.93 kg) at a 40 N squeeze tilted until the lower
// pad carries the load its set-point does not ask for: from t0 the right pad's error grows to +21 N
// over 2 s (the scenario's numbers) while the left stays 3.5 N low.
TEST(GraspMonitorRegulation, SustainedSqueezeErrorLatchesForceRegulation) {
  Grasp g;
  g.mass_kg = 0.622 + 2.3;
  g.width_m = 0.355;
  g.c = 40.0 / std::pow(0.012, 1.5);
  g.squeeze_n = 40.0;
  const double t0 = g.t_lifted() + 1.0, t_cross = t0 + 2.0 * 10.0 / 21.0;
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t < t0) return w;
    const double s_ = std::min(1.0, (t - t0) / 2.0);
    const Vector3d T = -0.5 * g.W() * w.hg;
    set_forces(w, g.squeeze_n - 3.5 * s_, g.squeeze_n + 21.0 * s_, T, T);
    return w;
  };
  GraspMonitorParams p;
  p.crush_limit_n = 2.0 * 40.0 + 1.5 * g.W();  // as the scenario derives it
  for (auto seed : kSeeds) {
    const RunResult r = run(story, t0 + 4.0, seed, p, true);
    ASSERT_TRUE(r.faults[GraspFault::kForceRegulation]) << fault_list(r.faults);
    EXPECT_FALSE(r.faults[GraspFault::kSlip]);
    EXPECT_FALSE(r.faults[GraspFault::kCrush]);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kForceRegulation), t_cross);
    EXPECT_GE(lat, 250 - 5);          // regulation_s = 0.5 s = 250 cycles after the error passes 10 N ...
    EXPECT_LE(lat, 250 + 3) << seed;  // ... + the filter's lag
    if (seed == kSeeds[0]) print_latency("force_regulation (+21 N)", lat, 253, "(regulation_s = 0.5 s)");
  }
}

TEST(GraspMonitorRegulation, FirstSqueezeOvershootAndShortSpikesAreNotFaults) {
  // The first squeeze overshoots +32 N and decays over 1.5 s (as the 40 N tilt scenario's does); later
  // +-20 N impact spikes of 30 ms (Fig. 22). Neither is a regulation failure.
  Grasp g;
  const double t0 = g.t_grasp();
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t < t0) return w;
    const double tau = t - t0;
    double f = g.squeeze_n + 32.0 * std::exp(-tau / 0.5) * std::min(1.0, tau / 0.2);
    if (tau > 4.0) f += 20.0 * half_sine(std::fmod(tau, 3.0), 1.0, 0.03);
    const Vector3d T = -0.5 * g.W() * std::clamp(tau / 0.3, 0.0, 1.0) * w.hg;
    set_forces(w, f, f, T, T);
    return w;
  };
  GraspMonitorParams p;
  p.crush_limit_n = 80.0;
  for (auto seed : kSeeds) {
    const RunResult r = run(story, 30.0, seed, p);
    EXPECT_FALSE(r.faults[GraspFault::kForceRegulation]) << seed;
    EXPECT_FALSE(r.faults.any()) << fault_list(r.faults);
  }
}

TEST(GraspMonitorContact, ContactLossDetectedWithinThreeCycles) {
  // The left pad slides off an edge: its force falls 20 -> 0 N in 4 ms (the object then hangs on the
  // right pad: the tangential load goes with it).
  Grasp g;
  const double t0 = g.t_lifted() + 1.0;
  const double t_cross = t0 + 0.004 * (20.0 - 2.0) / 20.0;
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t < t0) return w;
    const double s = std::clamp((t - t0) / 0.004, 0.0, 1.0);
    const double fL = 20.0 * (1.0 - s);
    set_forces(w, fL, 20.0, -0.5 * g.W() * (1.0 - s) * w.hg, -0.5 * g.W() * w.hg);
    return w;
  };
  for (auto seed : kSeeds) {
    // Not stopped at the first fault: slip (e) sees the support halve at the same time.
    const RunResult r = run(story, t0 + 0.2, seed, {}, false);
    ASSERT_TRUE(r.faults[GraspFault::kContactLost]) << fault_list(r.faults);
    const int lat = latency_cycles(r.faults.t_detected(GraspFault::kContactLost), t_cross);
    EXPECT_GE(lat, 0);
    EXPECT_LE(lat, 3) << seed;
    if (seed == kSeeds[0]) print_latency("contact_lost", lat, 3);
  }
}

TEST(GraspMonitorSensor, SaturationSameCycle) {
  Grasp g;
  const double t0 = (std::round((g.t_lifted() + 0.5) / kT) - 0.5) * kT;  // half a cycle before a cycle
  const Story story = [=](double t) {
    Truth w = g.base(t);
    w.sat[1] = t >= t0;
    return w;
  };
  const RunResult r = run(story, t0 + 0.1, 7, {}, true);
  ASSERT_TRUE(r.faults[GraspFault::kFtSaturation]);
  const int lat = latency_cycles(r.faults.t_detected(GraspFault::kFtSaturation), t0);
  EXPECT_EQ(lat, 0);
  print_latency("ft_saturation", lat, 1, "(0 = the cycle the flag is set)");
}

TEST(GraspMonitorSensor, StaleSampleDetected) {
  // The left sensor's last sample arrives at t0; afterwards its age grows by one period a cycle.
  Grasp g;
  const double t0 = g.t_lifted() + 0.5;
  const Story story = [=](double t) {
    Truth w = g.base(t);
    if (t > t0) w.age[0] = t - t0;
    return w;
  };
  const RunResult r = run(story, t0 + 0.1, 7, {}, true);
  ASSERT_TRUE(r.faults[GraspFault::kFtStale]);
  const int since_last = latency_cycles(r.faults.t_detected(GraspFault::kFtStale), t0);
  EXPECT_EQ(since_last, 6);  // first cycle with age > 10 ms: 12 ms
  print_latency("ft_stale (since last sample)", since_last, 6, "(age first > ft_stale_s = 10 ms)");
}

TEST(GraspMonitorSensor, NonFiniteInputLatchesAndLeavesFiltersAlone) {
  Grasp g;
  GraspMonitor mon{GraspMonitorParams{}};
  GraspMonitorInput in;
  const Truth w = g.base(g.t_lifted() + 1.0);
  in.F_L_B = w.F_L;
  in.F_R_B = w.F_R;
  in.squeezing = true;
  in.lifted = true;
  in.weight_estimate_n = g.W();
  in.f_L_setpoint_n = in.f_R_setpoint_n = 20.0;
  for (int k = 0; k < 10; ++k) {
    in.t_s = k * kT;
    mon.update(in);
  }
  ASSERT_FALSE(mon.faults().any()) << fault_list(mon.faults());
  GraspMonitorInput bad = in;
  bad.t_s = 10 * kT;
  bad.F_L_B.x() = std::numeric_limits<double>::quiet_NaN();
  mon.update(bad);
  EXPECT_TRUE(mon.faults()[GraspFault::kInvalidInput]);
  EXPECT_DOUBLE_EQ(mon.faults().t_detected(GraspFault::kInvalidInput), 10 * kT);
  EXPECT_NEAR(mon.diagnostics().squeeze_filt_n[0], 20.0, 1e-9);  // filter not poisoned
  bad = in;
  bad.h_g_B *= 2.0;  // not a unit vector
  mon.reset();
  mon.update(bad);
  EXPECT_TRUE(mon.faults()[GraspFault::kInvalidInput]);
  in.t_s = 11 * kT;
  mon.reset();
  mon.update(in);
  EXPECT_FALSE(mon.faults().any());
  EXPECT_TRUE(std::isfinite(mon.diagnostics().slip_ratio[0]));
}

// ---------------------------------------------------------------------------------------------
// Latching.

TEST(GraspMonitorLatch, FaultsStayUntilResetAndKeepFirstTime) {
  Grasp g;
  GraspMonitor mon{GraspMonitorParams{}};
  const double t_hold = g.t_lifted() + 1.0;
  auto input_at = [&](double t, double f, bool sat) {
    Truth w = g.base(t_hold);
    set_forces(w, f, f, -0.5 * g.W() * w.hg, -0.5 * g.W() * w.hg);
    GraspMonitorInput in;
    in.t_s = t;
    in.F_L_B = w.F_L;
    in.F_R_B = w.F_R;
    in.n_L_B = w.n_L;
    in.n_R_B = w.n_R;
    in.f_L_setpoint_n = in.f_R_setpoint_n = 20.0;
    in.weight_estimate_n = w.W_est;
    in.lifted = true;
    in.squeezing = true;
    in.pad_separation_m = w.sep;
    in.ft_saturated = {sat, false};
    return in;
  };
  double t = 0.0;
  for (int k = 0; k < 10; ++k, t += kT) mon.update(input_at(t, 20.0, false));
  ASSERT_FALSE(mon.faults().any());
  const double t_first = t + kT;  // two cycles at 70 N: detected on the second
  for (int k = 0; k < 2; ++k, t += kT) mon.update(input_at(t, 70.0, false));
  ASSERT_TRUE(mon.faults()[GraspFault::kCrush]);
  EXPECT_DOUBLE_EQ(mon.faults().t_detected(GraspFault::kCrush), t_first);
  mon.update(input_at(t, 20.0, true));
  t += kT;
  EXPECT_TRUE(mon.faults()[GraspFault::kFtSaturation]);
  for (int k = 0; k < 500; ++k, t += kT) mon.update(input_at(t, 20.0, false));
  EXPECT_TRUE(mon.faults()[GraspFault::kCrush]) << "condition cleared, fault must stay";
  EXPECT_TRUE(mon.faults()[GraspFault::kFtSaturation]);
  for (int k = 0; k < 3; ++k, t += kT) mon.update(input_at(t, 70.0, false));
  EXPECT_DOUBLE_EQ(mon.faults().t_detected(GraspFault::kCrush), t_first) << "first time kept";
  EXPECT_EQ(mon.faults().crush_cause, CrushCause::kForceLimit);
  mon.reset();
  EXPECT_FALSE(mon.faults().any());
  EXPECT_EQ(mon.faults().crush_cause, CrushCause::kNone);
  for (int k = 0; k < 100; ++k, t += kT) mon.update(input_at(t, 20.0, false));
  EXPECT_FALSE(mon.faults().any()) << fault_list(mon.faults());
}

TEST(GraspMonitorLatch, NamesAndAny) {
  EXPECT_STREQ(to_string(GraspFault::kSlip), "slip");
  EXPECT_STREQ(to_string(GraspFault::kCrush), "crush");
  EXPECT_STREQ(to_string(GraspFault::kContactLost), "contact_lost");
  EXPECT_STREQ(to_string(GraspFault::kFtSaturation), "ft_saturation");
  EXPECT_STREQ(to_string(GraspFault::kFtStale), "ft_stale");
  EXPECT_STREQ(to_string(GraspFault::kInvalidInput), "invalid_input");
  EXPECT_STREQ(to_string(GraspFault::kForceRegulation), "force_regulation");
  EXPECT_STREQ(to_string(SlipCause::kInertialDeficit), "inertial_deficit");
  GraspFaults f;
  EXPECT_FALSE(f.any());
  f.active[static_cast<std::size_t>(GraspFault::kFtStale)] = true;
  EXPECT_TRUE(f.any());
  f.reset();
  EXPECT_FALSE(f.any());
}

// ---------------------------------------------------------------------------------------------
// Validation: one case per field.

struct BadField {
  const char* field;
  std::function<void(GraspMonitorParams&)> spoil;
};

class GraspMonitorValidate : public ::testing::TestWithParam<BadField> {};

TEST_P(GraspMonitorValidate, RejectsField) {
  GraspMonitorParams p;
  ASSERT_FALSE(validate(p).has_value());
  GetParam().spoil(p);
  const auto e = validate(p);
  ASSERT_TRUE(e.has_value()) << GetParam().field;
  EXPECT_EQ(e->field, std::string("grasp_monitor.") + GetParam().field);
  EXPECT_THROW(GraspMonitor{p}, std::invalid_argument);
}

constexpr double kNaNMonitor = std::numeric_limits<double>::quiet_NaN();

INSTANTIATE_TEST_SUITE_P(
    EveryField, GraspMonitorValidate,
    ::testing::Values(
        BadField{"period_s", [](GraspMonitorParams& p) { p.period_s = 0.0; }},
        BadField{"filter_samples", [](GraspMonitorParams& p) { p.filter_samples = 5; }},
        BadField{"mu_nominal", [](GraspMonitorParams& p) { p.mu_nominal = kNaNMonitor; }},
        BadField{"crush_limit_n", [](GraspMonitorParams& p) { p.crush_limit_n = -1.0; }},
        BadField{"crush_cycles", [](GraspMonitorParams& p) { p.crush_cycles = 0; }},
        BadField{"stiffness_rise_ratio", [](GraspMonitorParams& p) { p.stiffness_rise_ratio = 1.0; }},
        BadField{"stiffness_window_m", [](GraspMonitorParams& p) { p.stiffness_window_m = 0.0; }},
        BadField{"stiffness_window_max_s", [](GraspMonitorParams& p) { p.stiffness_window_max_s = -0.1; }},
        BadField{"stiffness_min_closing_speed_m_s",
                 [](GraspMonitorParams& p) { p.stiffness_min_closing_speed_m_s = 0.0; }},
        BadField{"stiffness_ref_fraction", [](GraspMonitorParams& p) { p.stiffness_ref_fraction = 1.5; }},
        BadField{"stiffness_segments", [](GraspMonitorParams& p) { p.stiffness_segments = 0; }},
        BadField{"contact_lost_n", [](GraspMonitorParams& p) { p.contact_lost_n = 0.0; }},
        BadField{"contact_lost_cycles", [](GraspMonitorParams& p) { p.contact_lost_cycles = 0; }},
        BadField{"squeeze_loss_fraction", [](GraspMonitorParams& p) { p.squeeze_loss_fraction = 1.0; }},
        BadField{"slip_ratio_fraction", [](GraspMonitorParams& p) { p.slip_ratio_fraction = 0.0; }},
        BadField{"support_deficit_n", [](GraspMonitorParams& p) { p.support_deficit_n = kNaNMonitor; }},
        BadField{"slip_window_cycles", [](GraspMonitorParams& p) { p.slip_window_cycles = 33; }},
        BadField{"slip_closing_m", [](GraspMonitorParams& p) { p.slip_closing_m = 0.0; }},
        BadField{"slip_rise_min_n", [](GraspMonitorParams& p) { p.slip_rise_min_n = -0.1; }},
        BadField{"slip_cycles", [](GraspMonitorParams& p) { p.slip_cycles = 0; }},
        BadField{"gravity_m_s2", [](GraspMonitorParams& p) { p.gravity_m_s2 = 0.0; }},
        BadField{"balance_deficit_n", [](GraspMonitorParams& p) { p.balance_deficit_n = -0.1; }},
        BadField{"balance_deficit_fraction", [](GraspMonitorParams& p) { p.balance_deficit_fraction = 1.0; }},
        BadField{"balance_accel_cycles", [](GraspMonitorParams& p) { p.balance_accel_cycles = 17; }},
        BadField{"balance_ref_time_constant_s", [](GraspMonitorParams& p) { p.balance_ref_time_constant_s = 0.0; }},
        BadField{"balance_ref_rise_time_constant_s",
                 [](GraspMonitorParams& p) { p.balance_ref_rise_time_constant_s = kNaNMonitor; }},
        BadField{"balance_settle_s", [](GraspMonitorParams& p) { p.balance_settle_s = 0.0; }},
        BadField{"balance_lift_speed_m_s", [](GraspMonitorParams& p) { p.balance_lift_speed_m_s = -1.0; }},
        BadField{"regulation_error_n", [](GraspMonitorParams& p) { p.regulation_error_n = 0.0; }},
        BadField{"regulation_s", [](GraspMonitorParams& p) { p.regulation_s = kNaNMonitor; }},
        BadField{"regulation_settle_s", [](GraspMonitorParams& p) { p.regulation_settle_s = -0.3; }},
        BadField{"ft_stale_s", [](GraspMonitorParams& p) { p.ft_stale_s = 0.001; }},
        BadField{"crush_limit_n", [](GraspMonitorParams& p) { p.crush_limit_n = 1.5; }}),
    [](const ::testing::TestParamInfo<BadField>& pinfo) {
      return std::string(pinfo.param.field) + "_" + std::to_string(pinfo.index);
    });

}  // namespace
}  // namespace dualarm::control

// `dualarm paper [--out DIR] [--only fig8,fig20,...]`: the paper's Sec. VI experiments (and the
// Fig. 8 zeta_f sweep of Sec. V.B) rerun in the simulator, lockstep, each written as a figure plus
// a table of the key numbers beside what the paper reports (docs/paper.md).
//
// One experiment = one function `void figNN(Paper&)` in kExperiments below: it runs the scenario,
// writes its data files and figure into the output folder, and appends rows to the table.
#include "commands.hpp"

#include <dualarm/control/force_control.hpp>
#include <dualarm/sim/builtin_operator.hpp>
#include <dualarm/sim/grasp_sim.hpp>
#include <dualarm/sim/locate_sim.hpp>
#include <dualarm/sim/mission_sim.hpp>
#include <dualarm/tools/report.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>
#include <dualarm/config/tag_layout.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <numbers>
#include <string>
#include <vector>

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Row {
  std::string figure, quantity, simulator, paper;
};

struct Paper {
  const control::DualArmModel& model;
  std::string dir;
  std::FILE* progress = nullptr;
  std::vector<Row> rows;
  struct Fig {
    std::string id, name, title, note;  // name: PNG stem; empty if none
  };
  std::vector<Fig> figures;
  nlohmann::json json = nlohmann::json::object();
};

// printf-style with one number; only ever called with literal formats below.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
std::string fmt(const char* f, double v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
#pragma GCC diagnostic pop

std::string style(int color, bool dashed = false) {
  return std::string("lines lw 1.2 lc ").append(std::to_string(color)).append(dashed ? " dt 2" : "");
}

Figure figure(const std::string& name, const std::string& title, int rows, int cols) {
  Figure f;
  f.name = name;
  f.title = title;
  f.subtitle = "dualarm paper (simulator, lockstep, seed 1)";
  f.rows = rows;
  f.cols = cols;
  f.width_px = 800;
  f.height_px = 500;
  f.svg = false;
  return f;
}

void progress(const Paper& p, const std::string& line) {
  if (p.progress != nullptr) std::fprintf(p.progress, "[paper] %s\n", line.c_str());
}

// ------------------------------------------------------------------ Fig. 8

// The 1-D squeeze loop of Sec. V.B (eq. 8, Fig. 9) with the robot's 120 ms dead time and a 50 ms
// velocity lag, at 500 Hz, through the library's squeeze_velocities() (eq. 7 schedule): the same
// plant as tests/control/test_force_control.cpp (AppendixB.Fig8ZetaFTrendOnTheDelayedLoop).
struct Fig8Run {
  std::vector<double> t, e;
  double undershoot_n = 0.0, error_at_1s_n = 0.0, settle_s = 0.0;
  int sign_changes = 0;
};

Fig8Run fig8_run(double zeta_f) {
  constexpr double kDt = 0.002;
  constexpr int kDelay = 60;
  constexpr double kLag = 0.05;
  constexpr int kSub = 10;
  const double M = 2.0, w = 0.05, k = 15000.0, c = 50.0;
  control::SqueezeParams p;
  p.zeta_f = zeta_f;
  p.setpoint_n = 20.0;
  const control::Vector3d h = control::Vector3d::UnitX();
  const control::SqueezeSetpoints sp = control::squeeze_setpoints(p, h, control::Vector3d(0.0, 0.0, -1.0), 0.0);
  const double eta0 = 35.0;  // at rest squeezing 35 N; the set-point steps to 20 N at t = 0
  double xL = -w + eta0 / k, xR = w - eta0 / k, vL = 0.0, vR = 0.0, xM = 0.0, vM = 0.0;
  std::array<double, kDelay> qL{}, qR{};
  std::size_t head = 0;
  const auto contact = [&](double& eL, double& eR) {
    eL = std::max(0.0, k * (xL - xM + w) + c * (vL - vM));
    eR = std::max(0.0, -k * (xR - xM - w) - c * (vR - vM));
  };
  Fig8Run r;
  int sign = 1;
  for (int i = 0; i < static_cast<int>(12.0 / kDt); ++i) {
    const double t = i * kDt;
    double eL = 0.0, eR = 0.0;
    contact(eL, eR);
    const control::SqueezeOutput o = control::squeeze_velocities(p, sp, eL * h, -eR * h, h);
    const double e = o.e_L_n;
    r.t.push_back(t);
    r.e.push_back(e);
    if (t > 0.0) r.undershoot_n = std::max(r.undershoot_n, -e);
    if (e > p.dead_zone_n && sign < 0) ++r.sign_changes, sign = 1;
    if (e < -p.dead_zone_n && sign > 0) ++r.sign_changes, sign = -1;
    if (std::abs(t - 1.0) < 0.5 * kDt) r.error_at_1s_n = std::abs(e);
    if (std::abs(e) > 1.0) r.settle_s = t;
    const double uL = qL[head], uR = qR[head];
    qL[head] = o.v_L_B.x();
    qR[head] = o.v_R_B.x();
    head = (head + 1) % kDelay;
    const double hp = kDt / kSub;
    for (int s = 0; s < kSub; ++s) {
      vL += hp * (uL - vL) / kLag;
      vR += hp * (uR - vR) / kLag;
      xL += hp * vL;
      xR += hp * vR;
      contact(eL, eR);
      vM += hp * (eL - eR) / M;
      xM += hp * vM;
    }
  }
  return r;
}

void fig8(Paper& p) {
  const std::array<double, 3> zf{0.10, 0.15, 0.20};
  std::vector<std::vector<double>> cols;
  Figure f = figure("fig8_zeta_f", "Fig. 8: squeeze error after a 35 -> 20 N set-point step, for three zeta_f", 1, 1);
  f.subtitle =
      "1-D plant of eq. 8: M 2 kg, k 15000 N/m, c 50 N s/m\neq. 7 schedule, eta_1 - eta_d 10 N, dead zone 0.3 N";
  Panel pan{"1-D squeeze loop, 120 ms dead time, 50 ms lag, K_f = 4e-4 m/s/N, k = 15000 N/m",
            "time [s]",
            "squeeze error e_L [N]",
            {},
            false,
            {"set xrange [0:6]"},
            {}};
  nlohmann::json j = nlohmann::json::array();
  for (std::size_t i = 0; i < zf.size(); ++i) {
    const Fig8Run r = fig8_run(zf[i]);
    if (cols.empty()) cols.push_back(r.t);
    cols.push_back(r.e);
    pan.series.push_back(
        {"fig8_zeta_f.dat", 1, static_cast<int>(i) + 2, fmt("zeta_f = %.2f", zf[i]), style(static_cast<int>(i) + 1)});
    p.rows.push_back(
        {"Fig. 8", fmt("zeta_f = %.2f: undershoot / |e(1 s)| / last |e| > 1 N", zf[i]),
         fmt("%.2f N", r.undershoot_n) + " / " + fmt("%.2f N", r.error_at_1s_n) + " / " + fmt("%.2f s", r.settle_s),
         i == 1 ? "0.15 chosen: large zeta_f more oscillatory, small zeta_f larger steady-state error (Sec. V.B); no "
                  "numbers"
                : "trend only (Sec. V.B, Fig. 8); no numbers"});
    j.push_back({{"zeta_f", zf[i]},
                 {"undershoot_n", r.undershoot_n},
                 {"error_at_1s_n", r.error_at_1s_n},
                 {"last_error_above_1n_s", r.settle_s},
                 {"sign_changes", r.sign_changes}});
  }
  write_data_file(p.dir, "fig8_zeta_f.dat", "t_s e_L_n(zeta_f=0.10) e_L_n(0.15) e_L_n(0.20)", cols);
  f.panels.push_back(pan);
  render_figure(p.dir, f);
  p.figures.push_back({"fig8", f.name, f.title, ""});
  p.json["fig8"] = j;
}

// ------------------------------------------------------------------ Figs. 17, 18 (visual servoing)

void locate_figure(Paper& p, const std::string& id, const std::string& object,
                   const std::optional<control::Transform>& X_BO, const std::string& what,
                   const std::string& paper_says) {
  LocateSimOptions o;
  o.object = config::built_in_object(object);
  o.layout = config::built_in_tag_layout(object);
  o.X_BO = X_BO;
  o.seed = 1;
  std::vector<LocateTraceSample> trace;
  o.trace = &trace;
  const LocateSimSummary s = run_locate_sim(p.model, o);
  std::vector<std::vector<double>> cols(13);
  for (const auto& x : trace) {
    cols[0].push_back(x.t_s);
    for (std::size_t a = 0; a < 2; ++a)
      for (std::size_t k = 0; k < 3; ++k) {
        cols[1 + a * 6 + k].push_back(x.e_p_m[a][static_cast<Eigen::Index>(k)] * 1e3);
        cols[4 + a * 6 + k].push_back(x.e_R_rad[a][static_cast<Eigen::Index>(k)]);
      }
  }
  const std::string name = id + "_" + object;
  write_data_file(p.dir, name + ".dat",
                  "t_s left_e_p_xyz_mm left_e_R_xyz_rad right_e_p_xyz_mm right_e_R_xyz_rad (against the true object's "
                  "pre-grasp poses)",
                  cols);
  Figure f = figure(name, id == "fig17" ? "Fig. 17: visual servoing, " + what : "Fig. 18: visual servoing, " + what, 2,
                    2);
  f.subtitle = "object " + object + " | scenario locate | lockstep | seed 1\nstand-off " +
               fmt("%g m", o.servo.standoff_m) + ", joint speed limit 20 deg/s, camera 29.4 Hz with 60 ms latency";
  for (int a = 0; a < 2; ++a) {
    const std::string arm = a == 0 ? "left" : "right";
    Panel pos{arm + " tool position error", "time [s]", "error [mm]", {}, false, {}, {}};
    Panel rot{arm + " tool orientation error", "time [s]", "rotation vector [rad]", {}, false, {}, {}};
    const std::array<const char*, 3> ax{"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      pos.series.push_back({name + ".dat", 1, 2 + a * 6 + k, ax[static_cast<std::size_t>(k)], style(k + 1)});
      rot.series.push_back({name + ".dat", 1, 5 + a * 6 + k,
                            std::string("theta_").append(ax[static_cast<std::size_t>(k)]), style(k + 1)});
    }
    f.panels.push_back(pos);
    f.panels.push_back(rot);
  }
  render_figure(p.dir, f);
  const std::string fig = id == "fig17" ? "Fig. 17" : "Fig. 18";
  p.rows.push_back({fig, object + ": time to align (2 mm, 0.02 rad, both tools)",
                    s.aligned_after_s >= 0.0 ? fmt("%.2f s", s.aligned_after_s) : "not aligned (" + s.status + ")",
                    "not reported"});
  p.rows.push_back({fig, object + ": final error left / right",
                    fmt("%.2f mm", s.arms[0].pos_err_m * 1e3) + ", " + fmt("%.4f rad", s.arms[0].rot_err_rad) + " / " +
                        fmt("%.2f mm", s.arms[1].pos_err_m * 1e3) + ", " + fmt("%.4f rad", s.arms[1].rot_err_rad),
                    paper_says});
  p.figures.push_back({id, f.name, f.title, ""});
  p.json[id] = {{"object", object},
                {"status", s.status},
                {"aligned_after_s", s.aligned_after_s},
                {"left_mm", s.arms[0].pos_err_m * 1e3},
                {"right_mm", s.arms[1].pos_err_m * 1e3},
                {"left_rad", s.arms[0].rot_err_rad},
                {"right_rad", s.arms[1].rot_err_rad}};
}

void fig17(Paper& p) {
  locate_figure(p, "fig17", "cardboard_box", std::nullopt, "Cardboard Box in the middle of the workspace",
                "converge \"to almost zero\", some residual error (Sec. VI.A); no numbers");
}

void fig18(Paper& p) {
  // Slightly away from the centre with a large yaw: the edge of the range the locate scenario is
  // tested over (docs/vision.md: +-6 cm x, +-2 cm y, +-5 cm z, yaw +-15 deg).
  const config::ObjectParams obj = config::built_in_object("large_ball");
  const control::Transform X0 = default_placement(p.model, obj);
  const control::Vector3d c_B = X0 * (0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O));
  const control::Matrix3d R =
      Eigen::AngleAxisd(15.0 * std::numbers::pi / 180.0, control::Vector3d::UnitZ()).toRotationMatrix();
  control::Transform X;
  X.R = R * X0.R;
  X.p = R * (X0.p - c_B) + c_B + control::Vector3d(0.04, 0.015, 0.03);
  locate_figure(p, "fig18", "large_ball", X, "Large Ball off centre (4, 1.5, 3 cm) and turned 15 deg",
                "converge \"near zero\"; theta_Y jumps at ~12 s near a singularity (Sec. VI.A); no numbers");
}

// ------------------------------------------------------------------ grasp scenarios (Figs. 20-22)

const std::string kGraspGains =
    "lockstep | seed 1\nK_f 8e-4 m/s/N (capped by the object's stiffness), zeta_f 0.15, joint speed limit 20 deg/s";

GraspSimSummary grasp_run(Paper& p, const std::string& scenario, const std::string& object, bool compensation,
                          const std::string& log) {
  GraspSimOptions o;
  o.scenario = scenario;
  o.object = config::built_in_object(object);
  if (scenario == "tilt") o.object = config::with_plate(o.object);
  if (scenario == "sinusoid") o.object = config::with_loose_ball(o.object);
  o.compensation = compensation;
  o.cycle.squeeze.setpoint_n = scenario == "tilt" || scenario == "sinusoid" ? 40.0 : 20.0;  // as dualarm sim
  o.cycle.squeeze.gain_m_s_n = 8e-4;
  o.world.plant.seed = 1;
  for (auto& sensor : o.world.sensors) sensor.seed = 1;
  o.log_path = (fs::path(p.dir) / log).string();
  RunMetadata m;
  m.scenario = scenario;
  m.object = object;
  m.seed = 1;
  m.gains = {{"squeeze set-point eta_s", fmt("%g N", o.cycle.squeeze.setpoint_n)},
             {"K_f (before the stiffness cap)", "0.0008 m/s/N"},
             {"zeta_f", fmt("%g", o.cycle.squeeze.zeta_f)},
             {"load compensation", compensation ? "on" : "off"}};
  m.command_line = current_command_line();
  write_run_metadata(o.log_path, m);
  const auto w0 = std::chrono::steady_clock::now();
  const GraspSimSummary s = run_grasp_sim(p.model, o);
  progress(p, scenario + " " + object + (compensation ? "" : " (no compensation)") + ": " + s.status + ", " +
                  fmt("%.1f s simulated", s.simulated_time_s) + " in " +
                  fmt("%.1f s", std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count()));
  return s;
}

// Columns for plots from a run's log: t, f_L, f_R, f_L^d, f_R^d (NaN outside the grasp), e_L, e_R
// (NaN outside the report's squeeze window: from the lift start, or while carried; the contact
// transient is left out, it is in the force curves), object true z [mm] and roll [deg].
struct Trace {
  std::vector<double> t, fL, fR, sL, sR, eL, eR, z_mm, roll_deg;
  double t_window_s = kNaN;  ///< first row of the squeeze window [s]
  std::string window;        ///< its rule (squeeze_window())
};

Trace trace_of(const std::string& log) {
  const TelemetryTable tb = read_telemetry_csv(log);
  Trace tr;
  tr.t = tb.col("t_s");
  const auto& ph = tb.col("grasp_phase");
  const auto& fL = tb.col("squeeze_l_n");
  const auto& fR = tb.col("squeeze_r_n");
  const auto& sL = tb.col("squeeze_setpoint_l_n");
  const auto& sR = tb.col("squeeze_setpoint_r_n");
  const auto& z = tb.col("obj_true_z");
  const auto& qw = tb.col("obj_true_qw");
  const auto& qx = tb.col("obj_true_qx");
  const auto& qy = tb.col("obj_true_qy");
  const auto& qz = tb.col("obj_true_qz");
  const SqueezeWindow w = squeeze_window(tb);
  tr.t_window_s = w.t_start_s;
  tr.window = w.rule;
  for (std::size_t r = 0; r < tb.rows(); ++r) {
    const bool g = ph[r] == 2.0;
    tr.fL.push_back(fL[r]);
    tr.fR.push_back(fR[r]);
    tr.sL.push_back(g ? sL[r] : kNaN);
    tr.sR.push_back(g ? sR[r] : kNaN);
    tr.eL.push_back(w.in[r] ? fL[r] - sL[r] : kNaN);
    tr.eR.push_back(w.in[r] ? fR[r] - sR[r] : kNaN);
    tr.z_mm.push_back(z[r] * 1e3);
    tr.roll_deg.push_back(
        std::atan2(2.0 * (qw[r] * qx[r] + qy[r] * qz[r]), 1.0 - 2.0 * (qx[r] * qx[r] + qy[r] * qy[r])) * 180.0 /
        std::numbers::pi);
  }
  return tr;
}

void write_trace(const Paper& p, const std::string& name, const Trace& tr) {
  write_data_file(p.dir, name,
                  "t_s f_L_n f_R_n f_L_setpoint_n f_R_setpoint_n e_L_n e_R_n obj_true_z_mm obj_true_roll_deg",
                  {tr.t, tr.fL, tr.fR, tr.sL, tr.sR, tr.eL, tr.eR, tr.z_mm, tr.roll_deg});
}

// Times of squeeze-error spikes after t0: |e| above `threshold` [N], one per `gap_s` (the largest in it).
std::vector<double> spikes(const Trace& tr, double t0, double threshold, double gap_s) {
  std::vector<double> out;
  double best = 0.0, best_t = -1.0;
  for (std::size_t r = 0; r < tr.t.size(); ++r) {
    if (tr.t[r] < t0) continue;
    const double e = std::max(std::isfinite(tr.eL[r]) ? std::abs(tr.eL[r]) : 0.0,
                              std::isfinite(tr.eR[r]) ? std::abs(tr.eR[r]) : 0.0);
    if (best_t >= 0.0 && tr.t[r] - best_t > gap_s) {
      out.push_back(best_t);
      best = 0.0;
      best_t = -1.0;
    }
    if (e > threshold && e > best) {
      best = e;
      best_t = tr.t[r];
    }
  }
  if (best_t >= 0.0) out.push_back(best_t);
  return out;
}

// The largest |e_L|, |e_R| of a trace (its windowed error) [N]; 0 if none.
double peak_error(const Trace& tr) {
  double m = 0.0;
  for (const auto* v : {&tr.eL, &tr.eR})
    for (double e : *v)
      if (std::isfinite(e)) m = std::max(m, std::abs(e));
  return m;
}

double last_time(const Trace& tr) { return tr.t.empty() ? 0.0 : tr.t.back(); }

std::string squeeze_numbers(const GraspSimSummary& s) {
  return fmt("rms %.2f N", s.squeeze_error_rms_n) + ", " + fmt("peak %.2f N", s.squeeze_error_max_n);
}

std::string fault_text(const GraspSimSummary& s) {
  if (s.faults.empty()) return s.completed ? "completed" : s.status;
  return s.faults.front().code + fmt(" at %.2f s", s.faults.front().t_s);
}

void fig20(Paper& p) {
  const std::array<const char*, 5> objects{"cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"};
  Figure f = figure("fig20_setpoints", "Fig. 20: the Fig. 19 set-point sequence, every Table I object", 3, 2);
  f.subtitle = "scenario setpoints | " + kGraspGains + ", eta_s 20 N";
  f.height_px = 640;
  Panel z{"object height (true)", "time [s]", "z_B [mm]", {}, true, {}, {}};
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  nlohmann::json j = nlohmann::json::object();
  std::vector<Panel> force;
  double peak = 0.0;
  f.t_min_s = 0.0;
  f.t_max_s = 0.0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string obj = objects[i];
    const GraspSimSummary s = grasp_run(p, "setpoints", obj, true, "fig20_" + obj + ".csv");
    const Trace tr = trace_of((fs::path(p.dir) / ("fig20_" + obj + ".csv")).string());
    const std::string dat = "fig20_" + obj + ".dat";
    write_trace(p, dat, tr);
    peak = std::max(peak, peak_error(tr));
    f.t_max_s = std::max(f.t_max_s, last_time(tr));
    z.series.push_back({dat, 1, 8, obj, style(static_cast<int>(i) + 1)});
    for (double v : tr.z_mm)
      if (std::isfinite(v)) z_lo = std::min(z_lo, v), z_hi = std::max(z_hi, v);
    // The error from the lift start (the contact transient, up to -20 N, is left out: it would
    // set the scale); its detected faults on its own panel, and on the height panel with its name.
    Panel e{obj + ": squeeze error from the lift start" +
                (std::isfinite(tr.t_window_s) ? fmt(" (%.1f s)", tr.t_window_s) : std::string()),
            "time [s]",
            "f - f_d [N]",
            {},
            true,
            {},
            {}};
    e.series = {{dat, 1, 6, "e_L", style(1)}, {dat, 1, 7, "e_R", style(2)}};
    for (const auto& fl : s.faults) {
      e.markers.push_back({fl.t_s, fl.code});
      z.markers.push_back({fl.t_s, obj + " " + fl.code});
    }
    force.push_back(e);
    const std::string paper = obj == std::string("cooler")
                                  ? "\"much wilder fluctuations\" (potential-field approach) (Fig. 20d); no numbers"
                              : obj == std::string("plastic_bucket") || obj == std::string("plastic_tub")
                                  ? "force overshoot spikes at t ~ 26 s (Sec. VI.B, Fig. 20c); no numbers"
                                  : "\"much tighter force regulation\" (Sec. VI.B); no numbers";
    p.rows.push_back({"Fig. 20", obj + ": squeeze error (after the lift), outcome",
                      squeeze_numbers(s) + "; " + fault_text(s), paper});
    if (s.t_lift_s > 0.0)
      p.rows.push_back({"Fig. 20", obj + ": contact to squeeze settled (1 N, 0.3 s)",
                        fmt("%.2f s", s.t_lift_s - s.t_grasp_s), "not reported"});
    j[obj] = {{"status", s.status},
              {"completed", s.completed},
              {"squeeze_error_rms_n", s.squeeze_error_rms_n},
              {"squeeze_error_max_n", s.squeeze_error_max_n},
              {"fault", fault_text(s)},
              {"pose_error_final_mm", s.pose_error_final_m * 1e3}};
  }
  // One y range for the five error panels, fitted to the largest error after the lift (nothing
  // clipped).
  const double y = std::max(2.0, std::ceil(1.15 * peak));
  for (auto& e : force) e.extra.push_back(fmt("set yrange [-%g:", y) + fmt("%g]", y));
  // The height panel's key inside, in headroom above the curves (five entries below a panel this
  // narrow would squash it).
  if (z_hi > z_lo) {
    z.extra.push_back(fmt("set yrange [%.0f:", z_lo - 0.05 * (z_hi - z_lo)) + fmt("%.0f]", z_hi + 0.6 * (z_hi - z_lo)));
    z.extra.push_back("set key inside top center horizontal maxrows 2 samplen 2 font \",7\"");
  }
  f.panels.push_back(z);
  for (auto& e : force) f.panels.push_back(e);
  render_figure(p.dir, f);
  p.figures.push_back({"fig20", f.name, f.title, ""});
  p.json["fig20"] = j;
}

void on_off_figure(Paper& p, const std::string& id, const std::string& scenario, const std::string& object,
                   const std::string& title, const std::string& tag) {
  const GraspSimSummary on = grasp_run(p, scenario, object, true, id + "_on.csv");
  const GraspSimSummary off = grasp_run(p, scenario, object, false, id + "_off.csv");
  const Trace t_on = trace_of((fs::path(p.dir) / (id + "_on.csv")).string());
  const Trace t_off = trace_of((fs::path(p.dir) / (id + "_off.csv")).string());
  write_trace(p, id + "_on.dat", t_on);
  write_trace(p, id + "_off.dat", t_off);
  Figure f = figure(id + "_" + scenario, title, 3, 1);
  f.subtitle = "object " + object + " | scenario " + scenario + " | " + kGraspGains + ", eta_s 40 N";
  f.height_px = 680;
  // Short names in the force and error keys (one row below each panel); the roll key spells them out.
  const std::string c = tag + "-C", uc = tag + "-UC";
  Panel roll{"object roll about x_B (true)", "time [s]", "roll [deg]", {}, false, {}, {}};
  roll.series = {{id + "_on.dat", 1, 9, c + " (compensated)", style(1)},
                 {id + "_off.dat", 1, 9, uc + " (uncompensated)", style(2, true)}};
  Panel force{"squeeze force per pad", "time [s]", "force [N]", {}, false, {}, {}};
  force.series = {{id + "_on.dat", 1, 2, c + " f_L", style(1)},
                  {id + "_on.dat", 1, 3, c + " f_R", style(3)},
                  {id + "_off.dat", 1, 2, uc + " f_L", style(2, true)},
                  {id + "_off.dat", 1, 3, uc + " f_R", style(4, true)}};
  Panel err{"squeeze error f - f_d from the lift start" + fmt(" (C %.1f s, ", t_on.t_window_s) +
                fmt("UC %.1f s)", t_off.t_window_s),
            "time [s]",
            "error [N]",
            {},
            false,
            {},
            {}};
  err.series = {{id + "_on.dat", 1, 6, c + " e_L", style(1)},
                {id + "_on.dat", 1, 7, c + " e_R", style(3)},
                {id + "_off.dat", 1, 6, uc + " e_L", style(2, true)},
                {id + "_off.dat", 1, 7, uc + " e_R", style(4, true)}};
  // Fault markers of the uncompensated run.
  for (const auto& fl : off.faults) f.markers.push_back({fl.t_s, tag + "-UC " + fl.code});
  for (const auto& fl : on.faults) f.markers.push_back({fl.t_s, tag + "-C " + fl.code});
  roll.time_axis = force.time_axis = err.time_axis = true;
  f.t_min_s = 0.0;
  f.t_max_s = std::max(last_time(t_on), last_time(t_off));
  f.panels = {roll, force, err};
  render_figure(p.dir, f);
  p.figures.push_back({id, f.name, f.title, ""});
  const std::string fig = id == "fig21" ? "Fig. 21" : "Fig. 22";
  p.rows.push_back({fig, tag + "-C: squeeze error, outcome", squeeze_numbers(on) + "; " + fault_text(on),
                    id == "fig21" ? "did not fail (only PT-UC failed, Fig. 21 caption); no numbers"
                                  : "completed; impact spikes (Fig. 22b); no numbers"});
  p.rows.push_back({fig, tag + "-UC: squeeze error, outcome", squeeze_numbers(off) + "; " + fault_text(off),
                    id == "fig21" ? "failed at ~12 s due to force overshoot (Fig. 21 caption)"
                                  : "completed; impact spikes (Fig. 22b); no numbers"});
  if (id == "fig21") {
    const std::string t_fail = off.faults.empty()
                                   ? "no failure"
                                   : fmt("%.2f s", off.faults.front().t_s) +
                                         fmt(" (%.2f s after the lift started)", off.faults.front().t_s - off.t_lift_s);
    p.rows.push_back({fig, tag + "-UC: failure time without compensation", t_fail, "~12 s (Sec. VI.B, Fig. 21)"});
  } else {
    std::string sp;
    // After the lift has settled (the squeeze transient of the grasp itself is not an impact).
    for (double t : spikes(t_on, on.t_lift_s + 2.0, 5.0, 3.0)) sp.append(sp.empty() ? "" : ", ").append(fmt("%.1f", t));
    p.rows.push_back({fig, tag + "-C: squeeze-error spikes > 5 N after the lift (the ball hits a wall) [s]",
                      sp.empty() ? "none" : sp, "~5, 27 and 48 s (Fig. 22 caption)"});
  }
  p.json[id] = {{"compensated",
                 {{"status", on.status},
                  {"squeeze_error_rms_n", on.squeeze_error_rms_n},
                  {"squeeze_error_max_n", on.squeeze_error_max_n},
                  {"fault", fault_text(on)}}},
                {"uncompensated",
                 {{"status", off.status},
                  {"squeeze_error_rms_n", off.squeeze_error_rms_n},
                  {"squeeze_error_max_n", off.squeeze_error_max_n},
                  {"fault", fault_text(off)},
                  {"t_lift_s", off.t_lift_s}}}};
}

void fig21(Paper& p) {
  on_off_figure(p, "fig21", "tilt", "plastic_tub",
                "Fig. 21: Plastic Tub with a 2.3 kg plate tilted to 60 deg, with and without load compensation", "PT");
}

void fig22(Paper& p) {
  on_off_figure(p, "fig22", "sinusoid", "plastic_bucket",
                "Fig. 22: Plastic Bucket with a loose 0.9 kg ball, sinusoidal tilt, with and without compensation",
                "PB");
}

// Fig. 23: the whole scenario (locate, grasp, home, then the simulated operator's gesture
// teleoperation with the built-in script config/operators/mission.yaml) with the Plastic Tub and a
// 0.9 kg mass fixed to an interior wall; the operator's command against the object. Run at the
// project's default squeeze (20 N) and at its heavy-load set-point (40 N, as tilt and sinusoid; the
// paper gives no set-point for this run, and raised the Plastic Bucket's to 60 N).
MissionSummary mission_run(Paper& p, const config::ObjectParams& obj, double setpoint_n, const std::string& log) {
  MissionSimOptions o;
  o.object = obj;
  o.layout = config::built_in_tag_layout("plastic_tub");
  o.seed = 1;
  for (auto& sensor : o.world.sensors) sensor.seed = 1;
  o.cycle.squeeze.setpoint_n = setpoint_n;
  o.cycle.squeeze.gain_m_s_n = 8e-4;
  const hostsim::OperatorScript script = hostsim::parse_operator_script(
      kBuiltInMissionOperatorYaml, "built-in operator (config/operators/mission.yaml)");
  hostsim::SimulatedOperator op(script);
  o.operator_feed = {&op, [q = &op](std::int64_t t) { q->advance_to(t); }, op.duration_s(), "built-in"};
  o.log_path = log;
  RunMetadata m;
  m.scenario = "mission";
  m.object = obj.name;
  m.seed = 1;
  m.gains = {{"operator", "built-in (config/operators/mission.yaml)"},
             {"squeeze set-point eta_s", fmt("%g N", setpoint_n)},
             {"K_f (before the stiffness cap)", "0.0008 m/s/N"},
             {"zeta_f", "0.15"},
             {"load compensation", "on"}};
  m.command_line = current_command_line();
  write_run_metadata(log, m);
  const MissionSummary s = run_mission_sim(p.model, o);
  progress(p, "mission " + obj.name + fmt(" at %g N", setpoint_n) + ": " + s.status + ", final state " + s.final_state +
                  fmt(", %.1f s simulated", s.simulated_time_s));
  return s;
}

void fig23(Paper& p) {
  config::ObjectParams obj = config::built_in_object("plastic_tub");
  const control::Vector3d toward_left = (obj.contacts[0].p_O - obj.contacts[1].p_O).normalized();
  obj.fixed_mass = config::FixedMass{0.9, 0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O) + 0.08 * toward_left};
  obj.name = "plastic_tub_with_0.9kg";
  const std::array<double, 2> setpoints{20.0, 40.0};
  std::array<MissionSummary, 2> runs;
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string log = (fs::path(p.dir) / fmt("fig23_mission_%.0fN.csv", setpoints[i])).string();
    runs[i] = mission_run(p, obj, setpoints[i], log);
    const MissionSummary& s = runs[i];
    const std::string tag = fmt("eta_s %.0f N: ", setpoints[i]);
    p.rows.push_back(
        {"Fig. 23", tag + "outcome of the whole scenario",
         s.status + ", final state " + s.final_state + (s.cause != "none" ? ", loop break " + s.cause : "") +
             (s.faults.empty() ? std::string()
                               : " (" + s.faults.front().code +
                                     (s.faults.front().cause.empty() ? "" : ", " + s.faults.front().cause) +
                                     fmt(" at %.2f s", s.faults.front().t_s) + ")"),
         "grasp held throughout (Sec. VI.B); set-point not given"});
    p.rows.push_back(
        {"Fig. 23", tag + "true object against the operator's command (teleoperation)",
         fmt("rms %.1f mm", s.tracking_error_rms_m * 1e3) + fmt(", max %.1f mm", s.tracking_error_max_m * 1e3) +
             fmt("; rms %.3f rad", s.tracking_error_rms_rad) + fmt(", max %.3f rad", s.tracking_error_max_rad) +
             fmt(" over %.2f m commanded", s.operator_travel_m),
         "\"tries to keep up\" with the saturated (linear) convergence of Fig. 20 (Sec. VI.B); no numbers"});
    p.rows.push_back({"Fig. 23", tag + "squeeze error while carried",
                      fmt("rms %.2f N", s.squeeze_error_rms_n) + fmt(", peak %.2f N", s.squeeze_error_max_n),
                      "\"minimal force error\" (Fig. 23c); no numbers"});
    p.json["fig23"][fmt("%.0fN", setpoints[i])] = {{"status", s.status},
                                                   {"final_state", s.final_state},
                                                   {"loop_break", s.cause},
                                                   {"tracking_error_rms_m", s.tracking_error_rms_m},
                                                   {"tracking_error_max_m", s.tracking_error_max_m},
                                                   {"squeeze_error_rms_n", s.squeeze_error_rms_n},
                                                   {"squeeze_error_max_n", s.squeeze_error_max_n}};
  }
  // The figure: the 20 N run (the default), displacements from the first commanded pose.
  const std::string log = (fs::path(p.dir) / "fig23_mission_20N.csv").string();
  const TelemetryTable tb = read_telemetry_csv(log);
  auto cmd = pose_mm_deg(tb, "obj_cmd");
  auto tru = pose_mm_deg(tb, "obj_true");
  for (std::size_t k = 0; k < 3; ++k) {
    double ref = kNaN;
    for (double v : cmd[k])
      if (std::isfinite(v)) {
        ref = v;
        break;
      }
    for (double& v : cmd[k]) v -= ref;
    for (double& v : tru[k]) v -= ref;
  }
  const Trace tr = trace_of(log);
  std::vector<std::vector<double>> cols{tb.col("t_s")};
  for (const auto& v : cmd) cols.push_back(v);
  for (const auto& v : tru) cols.push_back(v);
  cols.push_back(tr.eL);
  cols.push_back(tr.eR);
  cols.push_back(tb.col("sup_state"));
  write_data_file(
      p.dir, "fig23_mission.dat",
      "t_s cmd_dx_mm cmd_dy_mm cmd_dz_mm cmd_roll_deg cmd_pitch_deg cmd_yaw_deg true_dx_mm true_dy_mm "
      "true_dz_mm true_roll_deg true_pitch_deg true_yaw_deg e_L_n e_R_n sup_state (positions from the first command)",
      cols);
  Figure f = figure("fig23_teleoperation", "Fig. 23: gesture teleoperation of the Plastic Tub with 0.9 kg inside", 3,
                    1);
  f.subtitle = "object " + obj.name + " | whole scenario, built-in operator | lockstep | seed 1\n" +
               "eta_s 20 N, K_f 8e-4 m/s/N (capped by the object's stiffness), zeta_f 0.15, joint speed limit 20 deg/s";
  f.height_px = 620;
  for (const auto& tn : runs[0].transitions)
    if (tn.to == "teleop" || tn.from == "teleop") f.markers.push_back({tn.t_s, tn.to});
  for (const auto& fl : runs[0].faults) f.markers.push_back({fl.t_s, fl.code});
  Panel pos{"object position from the first command: operator command (dashed) and true (solid)",
            "time [s]",
            "displacement in B [mm]",
            {},
            true,
            {},
            {}};
  Panel rot{"object orientation: command (dashed) and true (solid)", "time [s]", "angle [deg]", {}, true, {}, {}};
  const std::array<const char*, 6> ax{"x", "y", "z", "roll", "pitch", "yaw"};
  for (int k = 0; k < 6; ++k) {
    Panel& pan = k < 3 ? pos : rot;
    const int c = k % 3 + 1;
    pan.series.push_back({"fig23_mission.dat", 1, 8 + k, ax[static_cast<std::size_t>(k)], style(c)});
    pan.series.push_back({"fig23_mission.dat", 1, 2 + k, "", style(c, true)});
  }
  Panel err{"squeeze error f - f_d while carried (lift to release" +
                (std::isfinite(tr.t_window_s) ? fmt(", from %.1f s)", tr.t_window_s) : std::string(")")),
            "time [s]",
            "error [N]",
            {},
            true,
            {},
            {}};
  f.t_min_s = tb.col("t_s").front();
  f.t_max_s = tb.col("t_s").back();
  err.series = {{"fig23_mission.dat", 1, 14, "e_L", style(1)}, {"fig23_mission.dat", 1, 15, "e_R", style(2)}};
  f.panels = {pos, rot, err};
  render_figure(p.dir, f);
  p.figures.push_back({"fig23", f.name, f.title, ""});
}

struct Experiment {
  const char* id;
  void (*run)(Paper&);
};

constexpr std::array<Experiment, 7> kExperiments{{{"fig8", fig8},
                                                  {"fig17", fig17},
                                                  {"fig18", fig18},
                                                  {"fig20", fig20},
                                                  {"fig21", fig21},
                                                  {"fig22", fig22},
                                                  {"fig23", fig23}}};

struct PaperArgs {
  std::string out = "paper";
  std::vector<std::string> only;
  bool json = false, quiet = false;
};

std::string table_markdown(const Paper& p) {
  std::string s = "| figure | quantity | simulator | paper |\n|---|---|---|---|\n";
  const auto cell = [](const std::string& x) {
    std::string o;
    for (char c : x) {
      if (c == '|') o.push_back('\\');
      o.push_back(c);
    }
    return o;
  };
  for (const Row& r : p.rows)
    s.append("| ")
        .append(cell(r.figure))
        .append(" | ")
        .append(cell(r.quantity))
        .append(" | ")
        .append(cell(r.simulator))
        .append(" | ")
        .append(cell(r.paper))
        .append(" |\n");
  return s;
}

int run(const PaperArgs& a) {
  for (const auto& id : a.only) {
    if (std::none_of(kExperiments.begin(), kExperiments.end(), [&id](const Experiment& e) { return id == e.id; }))
      throw std::invalid_argument("--only " + id + ": one of fig8, fig17, fig18, fig20, fig21, fig22, fig23");
  }
  if (find_gnuplot().empty())
    throw std::runtime_error(
        "gnuplot not found on PATH (install the Debian package gnuplot-nox: scripts/setup.sh, or set DUALARM_GNUPLOT)");
  fs::create_directories(a.out);
  const control::DualArmModel model(control::sda10_params());
  Paper p{model, a.out, a.quiet ? nullptr : stderr, {}, {}, nlohmann::json::object()};
  const auto w0 = std::chrono::steady_clock::now();
  for (const Experiment& e : kExperiments) {
    if (!a.only.empty() && std::find(a.only.begin(), a.only.end(), e.id) == a.only.end()) continue;
    progress(p, std::string(e.id) + ": running");
    const auto t0 = std::chrono::steady_clock::now();
    e.run(p);
    progress(p, std::string(e.id) + ": done in " +
                    fmt("%.1f s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
  }
  const std::string table = table_markdown(p);
  {
    std::ofstream out(fs::path(a.out) / "table.md");
    out << table;
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const Row& r : p.rows)
    rows.push_back({{"figure", r.figure}, {"quantity", r.quantity}, {"simulator", r.simulator}, {"paper", r.paper}});
  p.json["table"] = rows;
  p.json["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  p.json["command_line"] = current_command_line();
  {
    std::ofstream out(fs::path(a.out) / "summary.json");
    out << p.json.dump(2) << "\n";
  }
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>dualarm paper</title><style>"
      "body{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em}img{max-width:100%}"
      "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px "
      "6px;text-align:left}</style></head><body>\n"
      "<h1>The paper's experiments in the simulator</h1>\n<p>Command: <code>";
  h.append(html_escape(current_command_line()))
      .append(
          "</code>. Numbers also in <a href=\"summary.json\">summary.json</a> and <a "
          "href=\"table.md\">table.md</a>.</p>\n");
  h.append("<table><tr><th>figure</th><th>quantity</th><th>simulator</th><th>paper</th></tr>\n");
  for (const Row& r : p.rows)
    h.append("<tr><td>")
        .append(html_escape(r.figure))
        .append("</td><td>")
        .append(html_escape(r.quantity))
        .append("</td><td>")
        .append(html_escape(r.simulator))
        .append("</td><td>")
        .append(html_escape(r.paper))
        .append("</td></tr>\n");
  h.append("</table>\n");
  for (const auto& f : p.figures) {
    h.append("<h2>").append(html_escape(f.title)).append("</h2>\n");
    if (f.name.empty()) {
      h.append("<p>").append(html_escape(f.note)).append("</p>\n");
    } else {
      // Embedded: the page shows its figures away from its folder; the script is a file beside it.
      h.append("<img src=\"")
          .append(png_data_uri((fs::path(a.out) / (f.name + ".png")).string()))
          .append("\" alt=\"")
          .append(html_escape(f.title))
          .append("\"><p><a href=\"")
          .append(f.name)
          .append(".gp\">gnuplot script</a></p>\n");
    }
  }
  h.append("</body></html>\n");
  {
    std::ofstream out(fs::path(a.out) / "index.html");
    out << h;
  }
  if (a.json) {
    std::printf("%s\n", p.json.dump(2).c_str());
  } else {
    std::printf("dualarm paper: %s\n\n%s", (fs::path(a.out) / "index.html").string().c_str(), table.c_str());
  }
  return 0;
}

}  // namespace

void add_paper_command(CLI::App& app, CommandContext& ctx) {
  auto a = std::make_shared<PaperArgs>();
  CLI::App* cmd = app.add_subcommand(
      "paper",
      "Rerun the paper's experiments (Figs. 8, 17, 18, 20, 21, 22, 23) in the simulator, lockstep, "
      "and write each figure plus a table of key numbers beside the paper's (docs/paper.md)");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--only", a->only, "comma-separated subset: fig8, fig17, fig18, fig20, fig21, fig22, fig23")
      ->delimiter(',');
  cmd->add_flag("--json", a->json, "print the summary (the table and the numbers) as JSON on stdout");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  cmd->callback([a, &ctx] { ctx.exit_code = run(*a); });
}

}  // namespace dualarm::tools

#include <dualarm/hostsim/simulated_operator.hpp>

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace dualarm::hostsim {

using control::LinkStatus;
using control::SkeletonFrame;
using control::SkeletonJoint;
using control::Vector3d;

const char* to_string(OperatorAction a) noexcept {
  switch (a) {
    case OperatorAction::kStand: return "stand";
    case OperatorAction::kKickLeft: return "kick_left";
    case OperatorAction::kHandsTogether: return "hands_together";
    case OperatorAction::kHandsApart: return "hands_apart";
    case OperatorAction::kMoveHands: return "move_hands";
    case OperatorAction::kHold: return "hold";
    case OperatorAction::kLost: return "lost";
    case OperatorAction::kLowConfidence: return "low_confidence";
    case OperatorAction::kWalk: return "walk";
  }
  return "unknown";
}

namespace {

// ---------------------------------------------------------------------------------------------
// Body model: fractions of the height H (Winter's segment lengths), positions from the pelvis P
// (midpoint of the hip joints). x_K to the operator's right, y_K up, forward = -z_K.
struct Body {
  double H;
  double hip_half() const { return 0.055 * H; }
  double shoulder_half() const { return 0.1295 * H; }
  double shoulder_up() const { return 0.288 * H; }  // 0.818 H - 0.530 H
  double neck_up() const { return 0.320 * H; }      // 0.850 H - 0.530 H
  double head_up() const { return 0.400 * H; }      // 0.930 H - 0.530 H
  double ankle_down() const { return 0.491 * H; }   // 0.530 H - 0.039 H
  double upper_arm() const { return 0.186 * H; }
  double forearm() const { return 0.146 * H; }
  double wrist_hand() const { return 0.045 * H; }
  double thigh() const { return 0.245 * H; }
  double shank() const { return 0.246 * H; }
  double arm_reach() const { return upper_arm() + forearm() + wrist_hand(); }
  double leg_reach() const { return thigh() + shank(); }
  double chest_up() const { return 0.200 * H; }      // the hands' height for together / holding
  double hold_forward() const { return 0.200 * H; }  // ~0.35 m in front for H = 1.75 m
  double together_forward() const { return 0.170 * H; }
  double apart_forward() const { return 0.050 * H; }
  Vector3d shoulder(bool left) const { return {left ? -shoulder_half() : shoulder_half(), shoulder_up(), 0.0}; }
  Vector3d hip(bool left) const { return {left ? -hip_half() : hip_half(), 0.0, 0.0}; }
  Vector3d ankle_rest(bool left) const { return {left ? -hip_half() : hip_half(), -ankle_down(), 0.0}; }
  Vector3d hand_down(bool left) const {
    const Vector3d dir = Vector3d(left ? -0.08 : 0.08, -1.0, 0.0).normalized();
    return shoulder(left) + 0.97 * arm_reach() * dir;
  }
};

double min_jerk(double tau) noexcept {
  const double s = std::clamp(tau, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

// Two-link placement: the middle joint of a limb from root r to end e (lengths l1, l2), bending
// toward `pole`. The end is pulled onto the reachable shell if needed (returned in `e`).
Vector3d two_link(const Vector3d& r, Vector3d& e, double l1, double l2, const Vector3d& pole) noexcept {
  Vector3d d = e - r;
  double n = d.norm();
  const double n_max = 0.999 * (l1 + l2);
  const double n_min = std::abs(l1 - l2) + 1e-3;
  if (n < 1e-9) {
    d = -Vector3d::UnitY();
    n = n_min;
  }
  const Vector3d u = d / n;
  n = std::clamp(n, n_min, n_max);
  e = r + n * u;
  const double a = (l1 * l1 - l2 * l2 + n * n) / (2.0 * n);
  const double h = std::sqrt(std::max(l1 * l1 - a * a, 0.0));
  Vector3d p = pole - pole.dot(u) * u;
  if (p.norm() < 1e-6) p = Vector3d::UnitZ() - u.z() * u;
  if (p.norm() < 1e-6) p = Vector3d::UnitX() - u.x() * u;
  return r + a * u + h * p.normalized();
}

using Posture = SimulatedOperator::Posture;

Posture lerp(const Posture& a, const Posture& b, double s) noexcept {
  Posture p;
  p.p_KP_K = a.p_KP_K + s * (b.p_KP_K - a.p_KP_K);
  p.p_PHl_K = a.p_PHl_K + s * (b.p_PHl_K - a.p_PHl_K);
  p.p_PHr_K = a.p_PHr_K + s * (b.p_PHr_K - a.p_PHr_K);
  p.d_ankle_l_K = a.d_ankle_l_K + s * (b.d_ankle_l_K - a.d_ankle_l_K);
  p.d_ankle_r_K = a.d_ankle_r_K + s * (b.d_ankle_r_K - a.d_ankle_r_K);
  return p;
}

// All 16 joints of a posture, noise-free.
void joints_of(const Body& body, const Posture& q, SkeletonFrame& f) noexcept {
  const Vector3d& P = q.p_KP_K;
  auto set = [&f](SkeletonJoint j, const Vector3d& v) { f.p_KJ_K[static_cast<std::size_t>(j)] = v; };
  set(SkeletonJoint::kHead, P + Vector3d(0.0, body.head_up(), 0.0));
  set(SkeletonJoint::kNeck, P + Vector3d(0.0, body.neck_up(), 0.0));
  for (const bool left : {true, false}) {
    const double side = left ? -1.0 : 1.0;
    const Vector3d S = P + body.shoulder(left);
    Vector3d Hd = P + (left ? q.p_PHl_K : q.p_PHr_K);
    // Elbows hang down, a little outward and behind the shoulder-hand line.
    const Vector3d E = two_link(S, Hd, body.upper_arm(), body.forearm() + body.wrist_hand(),
                                Vector3d(0.4 * side, -1.0, 0.3));
    const Vector3d W = E + body.forearm() * (Hd - E).normalized();
    set(left ? SkeletonJoint::kShoulderLeft : SkeletonJoint::kShoulderRight, S);
    set(left ? SkeletonJoint::kElbowLeft : SkeletonJoint::kElbowRight, E);
    set(left ? SkeletonJoint::kWristLeft : SkeletonJoint::kWristRight, W);
    set(left ? SkeletonJoint::kHandLeft : SkeletonJoint::kHandRight, Hd);
    const Vector3d Hp = P + body.hip(left);
    Vector3d A = P + body.ankle_rest(left) + (left ? q.d_ankle_l_K : q.d_ankle_r_K);
    const Vector3d Kn = two_link(Hp, A, body.thigh(), body.shank(), -Vector3d::UnitZ());  // knees bend forward
    set(left ? SkeletonJoint::kHipLeft : SkeletonJoint::kHipRight, Hp);
    set(left ? SkeletonJoint::kKneeLeft : SkeletonJoint::kKneeRight, Kn);
    set(left ? SkeletonJoint::kAnkleLeft : SkeletonJoint::kAnkleRight, A);
  }
}

Eigen::Matrix3d rotation_of(const Vector3d& rotation_deg, double s) noexcept {
  const Vector3d w = rotation_deg * (std::numbers::pi / 180.0) * s;
  const double th = w.norm();
  if (th < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

}  // namespace

namespace {

using HoldState = SimulatedOperator::HoldPose;

struct Evaluator {
  const OperatorScript& s;
  Body body;

  HoldState default_hold(double width) const {
    HoldState h;
    h.holding = true;
    h.m_P = Vector3d(0.0, body.chest_up(), -body.hold_forward());
    h.width = width;
    return h;
  }
  HoldState hold_start(const OperatorStep& st, const HoldState& prev) const {
    HoldState h = prev.holding ? prev : default_hold(st.hold_width_m);
    return h;
  }
  HoldState hold_at(const OperatorStep& st, const HoldState& h0, double tau) const {
    const double sj = min_jerk(tau);
    HoldState h = h0;
    h.m_P = h0.m_P + sj * st.translation_m;
    h.R = rotation_of(st.rotation_deg, sj) * h0.R;
    h.width = h0.width + sj * (st.hold_width_m - h0.width);
    return h;
  }
  static void hands_of(const HoldState& h, Posture& p) {
    const Vector3d a = h.R * Vector3d::UnitX();
    p.p_PHl_K = h.m_P - 0.5 * h.width * a;
    p.p_PHr_K = h.m_P + 0.5 * h.width * a;
  }

  // The step's own posture at tau in [0, 1], starting from `from` (and the holding pose h0).
  Posture target(const OperatorStep& st, const Posture& from, const HoldState& h0, double tau) const {
    Posture p = from;
    switch (st.action) {
      case OperatorAction::kStand:
        p.p_PHl_K = body.hand_down(true);
        p.p_PHr_K = body.hand_down(false);
        p.d_ankle_l_K = p.d_ankle_r_K = Vector3d::Zero();
        break;
      case OperatorAction::kKickLeft: {
        const double b = std::sin(std::numbers::pi * std::clamp(tau, 0.0, 1.0));
        p.d_ankle_l_K = b * b * Vector3d(0.0, st.amplitude_m, -1.2 * st.amplitude_m);
        p.d_ankle_r_K = Vector3d::Zero();
        break;
      }
      case OperatorAction::kHandsTogether:
        p.p_PHl_K = Vector3d(-0.5 * st.gap_m, body.chest_up(), -body.together_forward());
        p.p_PHr_K = Vector3d(0.5 * st.gap_m, body.chest_up(), -body.together_forward());
        p.d_ankle_l_K = p.d_ankle_r_K = Vector3d::Zero();
        break;
      case OperatorAction::kHandsApart:
        p.p_PHl_K = Vector3d(-0.5 * st.width_m, body.shoulder_up(), -body.apart_forward());
        p.p_PHr_K = Vector3d(0.5 * st.width_m, body.shoulder_up(), -body.apart_forward());
        p.d_ankle_l_K = p.d_ankle_r_K = Vector3d::Zero();
        break;
      case OperatorAction::kMoveHands:
        hands_of(hold_at(st, h0, tau), p);
        p.d_ankle_l_K = p.d_ankle_r_K = Vector3d::Zero();
        break;
      case OperatorAction::kWalk: p.p_KP_K = from.p_KP_K + min_jerk(tau) * st.translation_m; break;
      case OperatorAction::kHold:
      case OperatorAction::kLost:
      case OperatorAction::kLowConfidence: break;
    }
    return p;
  }

  Posture initial() const {
    Posture p;
    p.p_KP_K = s.p_KP_K;
    p.p_PHl_K = body.hand_down(true);
    p.p_PHr_K = body.hand_down(false);
    return p;
  }
};

std::string step_field(std::size_t i, std::string_view key) {
  std::string f = "steps[";
  f.append(std::to_string(i)).append("]");
  if (!key.empty()) f.append(".").append(key);
  return f;
}

[[noreturn]] void invalid(const std::string& field, const std::string& why) {
  std::string w = field;
  w.append(": ").append(why);
  throw std::invalid_argument(w);
}

void check_range(const std::string& field, double v, double lo, double hi, bool lo_open) {
  if (!std::isfinite(v) || (lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
    std::ostringstream os;
    os << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (is " << v << ")";
    invalid(field, os.str());
  }
}

void validate(const OperatorScript& s) {
  check_range("rate_hz", s.rate_hz, 0.0, 1000.0, true);
  check_range("noise_m", s.noise_m, 0.0, 0.1, false);
  check_range("dropout.probability", s.dropout_probability, 0.0, 0.99, false);
  if (s.dropout_max_frames < 1 || s.dropout_max_frames > 1000) invalid("dropout.max_frames", "must be in [1, 1000]");
  check_range("latency_s", s.latency_s, 0.0, 1.0, false);
  check_range("stance.height_m", s.height_m, 1.2, 2.2, false);
  if (!s.p_KP_K.allFinite()) invalid("stance.p_KP_K", "must be finite");
  if (s.steps.empty()) invalid("steps", "at least one step is required");
  const Body body{s.height_m};
  for (std::size_t i = 0; i < s.steps.size(); ++i) {
    const OperatorStep& st = s.steps[i];
    check_range(step_field(i, "duration_s"), st.duration_s, 0.0, 3600.0, true);
    check_range(step_field(i, "transition_s"), st.transition_s, 0.0, 3600.0, false);  // used up to the duration
    if (!st.translation_m.allFinite()) invalid(step_field(i, "translation_m"), "must be finite");
    if (!st.rotation_deg.allFinite()) invalid(step_field(i, "rotation_deg"), "must be finite");
    switch (st.action) {
      case OperatorAction::kKickLeft:
        check_range(step_field(i, "amplitude_m"), st.amplitude_m, 0.0, 0.8 * body.ankle_down(), true);
        break;
      case OperatorAction::kHandsTogether: check_range(step_field(i, "gap_m"), st.gap_m, 0.0, 0.6, false); break;
      case OperatorAction::kHandsApart: {
        // The widest the hands reach at shoulder height, apart_forward() in front.
        const double max_w = 2.0 * (body.shoulder_half() + std::sqrt(std::pow(0.98 * body.arm_reach(), 2) -
                                                                     std::pow(body.apart_forward(), 2)));
        check_range(step_field(i, "width_m"), st.width_m, 0.0, max_w, true);
        break;
      }
      case OperatorAction::kMoveHands:
        check_range(step_field(i, "width_m"), st.hold_width_m, 0.05, 1.2, false);
        if (st.rotation_deg.norm() > 180.0) invalid(step_field(i, "rotation_deg"), "the rotation must be <= 180 deg");
        break;
      case OperatorAction::kLowConfidence:
        check_range(step_field(i, "confidence"), st.confidence, 0.0, 1.0, false);
        break;
      default: break;
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// SimulatedOperator

SimulatedOperator::SimulatedOperator(OperatorScript script, std::optional<std::uint64_t> seed, std::int64_t t0_ns,
                                     std::int64_t timeout_ns)
    : script_(std::move(script)),
      seed_(seed.value_or(script_.seed)),
      t0_ns_(t0_ns),
      timeout_ns_(timeout_ns),
      now_ns_(t0_ns) {
  validate(script_);
  if (timeout_ns_ <= 0) invalid("timeout_ns", "must be > 0");
  latency_ns_ = static_cast<std::int64_t>(std::llround(script_.latency_s * 1e9));
  const Evaluator ev{script_, Body{script_.height_m}};
  const std::size_t n = script_.steps.size();
  step_start_s_.resize(n + 1);
  step_from_.resize(n);
  step_end_.resize(n);
  step_body_.resize(n);
  step_hold_.resize(n);
  Posture cur = ev.initial();
  HoldState hold{};
  std::uint32_t body = 0;
  double t = 0.0;
  const double reach = 0.98 * ev.body.arm_reach();
  for (std::size_t i = 0; i < n; ++i) {
    const OperatorStep& st = script_.steps[i];
    step_start_s_[i] = t;
    step_from_[i] = cur;
    step_body_[i] = body;
    const HoldState h0 = ev.hold_start(st, hold);
    step_hold_[i] = h0;
    if (st.action == OperatorAction::kMoveHands) {
      // The hands must stay within reach along the whole move.
      for (int k = 0; k <= 16; ++k) {
        Posture p;
        Evaluator::hands_of(ev.hold_at(st, h0, k / 16.0), p);
        for (const bool left : {true, false}) {
          const double d = ((left ? p.p_PHl_K : p.p_PHr_K) - ev.body.shoulder(left)).norm();
          if (d > reach) {
            std::ostringstream os;
            os << "the " << (left ? "left" : "right") << " hand leaves the operator's reach (" << d << " m from the "
               << "shoulder > " << reach << " m)";
            invalid(step_field(i, "translation_m"), os.str());
          }
        }
      }
    }
    cur = ev.target(st, cur, h0, 1.0);
    step_end_[i] = cur;
    switch (st.action) {
      case OperatorAction::kMoveHands: hold = ev.hold_at(st, h0, 1.0); break;
      case OperatorAction::kStand:
      case OperatorAction::kHandsTogether:
      case OperatorAction::kHandsApart: hold.holding = false; break;
      default: break;  // hold, lost, low_confidence, walk, kick: the arms keep what they had
    }
    if (st.action == OperatorAction::kLost && st.new_body) ++body;
    t += st.duration_s;
  }
  step_start_s_[n] = t;
  duration_s_ = t;
  const double frames = std::ceil(duration_s_ * script_.rate_hz - 1e-9);
  if (frames > 1e8) invalid("steps", "the script is too long (more than 1e8 frames)");
  num_frames_ = static_cast<std::uint32_t>(std::max(frames, 0.0));

  // Dropouts: a run of 1..max frames starts with the given probability (seeded, sequential).
  dropped_.assign(num_frames_, 0);
  std::mt19937_64 rng(splitmix64(seed_ ^ 0xD509D509ULL));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<int> run_len(1, script_.dropout_max_frames);
  for (std::uint32_t k = 0; k < num_frames_;) {
    if (script_.dropout_probability > 0.0 && u01(rng) < script_.dropout_probability) {
      const int len = run_len(rng);
      for (int j = 0; j < len && k < num_frames_; ++j) dropped_[k++] = 1;
    } else {
      ++k;
    }
  }
  last_present_.assign(num_frames_, -1);
  std::int64_t last = -1;
  std::size_t step = 0;
  for (std::uint32_t k = 0; k < num_frames_; ++k) {
    const double t_s = static_cast<double>(k) / script_.rate_hz;  // as frame_at_index() computes it
    while (step + 1 < n && step_start_s_[step + 1] <= t_s) ++step;
    const bool visible = script_.steps[step].action != OperatorAction::kLost;
    if (visible && dropped_[k] == 0) last = k;
    last_present_[k] = last;
  }
}

double SimulatedOperator::step_start_s(std::size_t i) const noexcept {
  return i < step_start_s_.size() ? step_start_s_[i] : duration_s_;
}

std::int64_t SimulatedOperator::capture_time_ns(std::uint32_t k) const noexcept {
  return t0_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / script_.rate_hz));
}

SimulatedOperator::Posture SimulatedOperator::posture_at(double t_s, double& confidence, bool& visible,
                                                         std::uint32_t& body_offset) const noexcept {
  const std::size_t n = script_.steps.size();
  // Last step whose start <= t (steps are few: a linear scan is cheap and bounded).
  std::size_t i = 0;
  while (i + 1 < n && step_start_s_[i + 1] <= t_s) ++i;
  const OperatorStep& st = script_.steps[i];
  confidence = st.action == OperatorAction::kLowConfidence ? st.confidence : 1.0;
  visible = st.action != OperatorAction::kLost;
  body_offset = step_body_[i];
  if (t_s >= duration_s_) return step_end_[n - 1];
  const double local = std::max(t_s - step_start_s_[i], 0.0);
  const double tau = local / st.duration_s;
  const Evaluator ev{script_, Body{script_.height_m}};
  const Posture tgt = ev.target(st, step_from_[i], step_hold_[i], tau);
  const double tr = std::min(st.transition_s, st.duration_s);
  const double b = tr > 0.0 ? min_jerk(local / tr) : 1.0;
  return lerp(step_from_[i], tgt, b);
}

void SimulatedOperator::ground_truth_frame(std::int64_t t_ns, SkeletonFrame& out) const noexcept {
  const double t_s = static_cast<double>(t_ns - t0_ns_) * 1e-9;
  double conf = 1.0;
  bool visible = true;
  std::uint32_t body = 0;
  const Posture q = posture_at(t_s, conf, visible, body);
  joints_of(Body{script_.height_m}, q, out);
  out.confidence.fill(conf);
  out.t_capture_ns = t_ns;
  out.body_id = script_.body_id + body;
}

HandsTruth SimulatedOperator::ground_truth_hands(std::int64_t t_ns) const noexcept {
  SkeletonFrame f;
  ground_truth_frame(t_ns, f);
  HandsTruth h;
  h.p_KHl_K = f.p(SkeletonJoint::kHandLeft);
  h.p_KHr_K = f.p(SkeletonJoint::kHandRight);
  h.p_KM_K = 0.5 * (h.p_KHl_K + h.p_KHr_K);
  const Vector3d d = h.p_KHr_K - h.p_KHl_K;
  h.width_m = d.norm();
  h.axis_K = h.width_m > 1e-12 ? Vector3d(d / h.width_m) : Vector3d(Vector3d::UnitX());
  return h;
}

bool SimulatedOperator::frame_at_index(std::uint32_t k, SkeletonFrame& out, bool& dropped) const noexcept {
  const std::int64_t t = capture_time_ns(k);
  const double t_s = static_cast<double>(k) / script_.rate_hz;
  double conf = 1.0;
  bool visible = true;
  std::uint32_t body = 0;
  const Posture q = posture_at(t_s, conf, visible, body);
  SkeletonFrame f;
  joints_of(Body{script_.height_m}, q, f);
  if (script_.noise_m > 0.0) {
    std::mt19937_64 rng(splitmix64(seed_ * 0x100000001B3ULL + k));
    std::normal_distribution<double> noise(0.0, script_.noise_m);
    for (Vector3d& p : f.p_KJ_K) {
      const double nx = noise(rng);
      const double ny = noise(rng);
      const double nz = noise(rng);
      p += Vector3d(nx, ny, nz);
    }
  }
  f.confidence.fill(conf);
  f.t_capture_ns = t;
  f.sequence = k;
  f.body_id = script_.body_id + body;
  out = f;
  dropped = !visible || (k < num_frames_ && dropped_[k] != 0);
  return k < num_frames_;
}

void SimulatedOperator::advance_to(std::int64_t t_ns) noexcept { now_ns_ = std::max(now_ns_, t_ns); }

LinkStatus SimulatedOperator::read(SkeletonFrame& out) noexcept {
  // Newest frame index whose capture + latency <= now.
  std::int64_t latest = -1;
  const std::int64_t since = now_ns_ - t0_ns_ - latency_ns_;
  if (since >= 0) {
    const double kd = std::floor(static_cast<double>(since) * 1e-9 * script_.rate_hz);
    std::int64_t k = static_cast<std::int64_t>(std::min(kd, 4.0e9));
    while (k > 0 && capture_time_ns(static_cast<std::uint32_t>(k)) + latency_ns_ > now_ns_) --k;
    while (k + 1 < 4'000'000'000LL && capture_time_ns(static_cast<std::uint32_t>(k + 1)) + latency_ns_ <= now_ns_) ++k;
    if (k < static_cast<std::int64_t>(num_frames_)) {
      latest = last_present_[static_cast<std::size_t>(k)];
    } else if (script_.steps.back().action == OperatorAction::kLost) {
      latest = num_frames_ > 0 ? last_present_[num_frames_ - 1] : -1;
    } else {
      latest = k;
    }
  }
  if (latest > last_returned_) {
    bool dropped = false;
    (void)frame_at_index(static_cast<std::uint32_t>(latest), out, dropped);
    last_returned_ = latest;
    return LinkStatus::kOk;
  }
  const std::int64_t t_last = latest >= 0 ? capture_time_ns(static_cast<std::uint32_t>(latest)) + latency_ns_ : t0_ns_;
  return now_ns_ - t_last > timeout_ns_ ? LinkStatus::kLost : LinkStatus::kNoData;
}

SkeletonRecording SimulatedOperator::record() const {
  SkeletonRecording r;
  r.start_ns = t0_ns_;
  r.timeout_ns = timeout_ns_;
  for (std::uint32_t k = 0; k < num_frames_; ++k) {
    SkeletonFrame f;
    bool dropped = false;
    (void)frame_at_index(k, f, dropped);
    if (dropped) continue;
    r.t_available_ns.push_back(f.t_capture_ns + latency_ns_);
    r.frames.push_back(f);
  }
  return r;
}

}  // namespace dualarm::hostsim

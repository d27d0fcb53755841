// Operator scripts (YAML), skeleton recordings (CSV) and their replay.
#include <dualarm/hostsim/simulated_operator.hpp>

#include <dualarm/config/yaml_fields.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace dualarm::hostsim {

using control::LinkStatus;
using control::SkeletonFrame;
using control::Vector3d;

namespace {

// The YAML field reader of every dualarm file format (config/yaml_fields.hpp).
using config::yaml::child;
using config::yaml::element;
using config::yaml::Keys;
using config::yaml::parse_double;
using config::yaml::parse_int;
using config::yaml::Parser;

struct ActionInfo {
  std::string_view name;
  OperatorAction action;
  Keys keys;  // the keys a step of this action may have besides action and duration_s
};

const std::initializer_list<ActionInfo>& actions() {
  static const std::initializer_list<ActionInfo> kActions = {
      {"stand", OperatorAction::kStand, {"transition_s"}},
      {"kick_left", OperatorAction::kKickLeft, {"transition_s", "amplitude_m"}},
      {"hands_together", OperatorAction::kHandsTogether, {"transition_s", "gap_m"}},
      {"hands_apart", OperatorAction::kHandsApart, {"transition_s", "width_m"}},
      {"move_hands", OperatorAction::kMoveHands, {"transition_s", "translation_m", "rotation_deg", "width_m"}},
      {"hold", OperatorAction::kHold, {}},
      {"lost", OperatorAction::kLost, {"new_body"}},
      {"low_confidence", OperatorAction::kLowConfidence, {"confidence"}},
      {"walk", OperatorAction::kWalk, {"transition_s", "translation_m"}},
  };
  return kActions;
}

}  // namespace

OperatorScript parse_operator_script(const std::string& yaml_text, const std::string& name) {
  Parser ps(name);
  const YAML::Node root = ps.load(yaml_text);
  if (!root.IsMap()) ps.fail("", "the top level must be a mapping");
  ps.expect_map(root, "", {"rate_hz", "seed", "noise_m", "dropout", "latency_s", "stance", "body_id", "steps"});
  OperatorScript s;
  s.name = name;
  if (root["rate_hz"]) s.rate_hz = ps.number(root["rate_hz"], "rate_hz");
  if (root["seed"]) s.seed = ps.integer<std::uint64_t>(root["seed"], "seed");
  if (root["noise_m"]) s.noise_m = ps.number(root["noise_m"], "noise_m");
  if (root["latency_s"]) s.latency_s = ps.number(root["latency_s"], "latency_s");
  if (root["body_id"]) s.body_id = ps.integer<std::uint32_t>(root["body_id"], "body_id");
  if (const YAML::Node d = root["dropout"]) {
    ps.expect_map(d, "dropout", {"probability", "max_frames"});
    if (d["probability"]) s.dropout_probability = ps.number(d["probability"], "dropout.probability");
    if (d["max_frames"]) s.dropout_max_frames = ps.integer<int>(d["max_frames"], "dropout.max_frames");
  }
  if (const YAML::Node st = root["stance"]) {
    ps.expect_map(st, "stance", {"p_KP_K", "height_m"});
    if (st["p_KP_K"]) s.p_KP_K = ps.vector3(st["p_KP_K"], "stance.p_KP_K");
    if (st["height_m"]) s.height_m = ps.number(st["height_m"], "stance.height_m");
  }
  const YAML::Node steps = ps.require(root, "", "steps");
  if (!steps.IsSequence() || steps.size() == 0) ps.fail("steps", "expected a non-empty list of steps", steps.Mark());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const YAML::Node n = steps[i];
    const std::string path = element("steps", i);
    if (!n.IsMap()) ps.fail(path, "expected a mapping", n.Mark());
    const std::string act = ps.text(ps.require(n, path, "action"), child(path, "action"));
    const ActionInfo* info = nullptr;
    for (const ActionInfo& a : actions())
      if (a.name == act) info = &a;
    if (info == nullptr)
      ps.fail(child(path, "action"),
              "unknown action \"" + act +
                  "\" (stand, kick_left, hands_together, hands_apart, move_hands, hold, lost, low_confidence, walk)",
              n["action"].Mark());
    std::vector<std::string_view> allowed = {"action", "duration_s"};
    allowed.insert(allowed.end(), info->keys.begin(), info->keys.end());
    for (const auto& kv : n) {
      const std::string key = kv.first.Scalar();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        ps.fail(child(path, key), "not a field of action " + act, kv.first.Mark());
    }
    OperatorStep step;
    step.action = info->action;
    step.duration_s = ps.number(ps.require(n, path, "duration_s"), child(path, "duration_s"));
    if (n["transition_s"]) step.transition_s = ps.number(n["transition_s"], child(path, "transition_s"));
    step.transition_s = std::min(step.transition_s, step.duration_s);
    if (n["amplitude_m"]) step.amplitude_m = ps.number(n["amplitude_m"], child(path, "amplitude_m"));
    if (n["gap_m"]) step.gap_m = ps.number(n["gap_m"], child(path, "gap_m"));
    if (n["width_m"]) {
      const double w = ps.number(n["width_m"], child(path, "width_m"));
      (info->action == OperatorAction::kMoveHands ? step.hold_width_m : step.width_m) = w;
    }
    if (n["translation_m"]) step.translation_m = ps.vector3(n["translation_m"], child(path, "translation_m"));
    if (n["rotation_deg"]) step.rotation_deg = ps.vector3(n["rotation_deg"], child(path, "rotation_deg"));
    if (n["confidence"]) step.confidence = ps.number(n["confidence"], child(path, "confidence"));
    if (const YAML::Node b = n["new_body"]) {
      if (!b.IsScalar() || (b.Scalar() != "true" && b.Scalar() != "false"))
        ps.fail(child(path, "new_body"), "expected true or false", b.Mark());
      step.new_body = b.Scalar() == "true";
    }
    s.steps.push_back(step);
  }
  // The operator's own checks (ranges, reach) name the field; prefix the file.
  try {
    const SimulatedOperator check(s);
  } catch (const std::invalid_argument& e) {
    ps.fail("", e.what());
  }
  return s;
}

OperatorScript load_operator_script(const std::string& path) {
  return parse_operator_script(config::yaml::read_file(path), path);
}

// ---------------------------------------------------------------------------------------------
// Recordings

namespace {

constexpr std::string_view kRecordingMagic = "# dualarm skeleton recording v1";

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { (void)std::fclose(f); }
};

}  // namespace

void write_skeleton_recording(const std::string& path, const SkeletonRecording& rec) {
  if (rec.frames.size() != rec.t_available_ns.size())
    throw std::invalid_argument(path + ": recording has " + std::to_string(rec.frames.size()) + " frames but " +
                                std::to_string(rec.t_available_ns.size()) + " times");
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "w"));
  if (!f)
    throw std::runtime_error(path + ": cannot write the file (" +
                             std::error_code(errno, std::generic_category()).message() + ")");
  std::FILE* fp = f.get();
  std::fprintf(fp, "%s\n# start_ns=%lld\n# timeout_ns=%lld\n", kRecordingMagic.data(),
               static_cast<long long>(rec.start_ns), static_cast<long long>(rec.timeout_ns));
  std::fprintf(fp, "t_available_ns,t_capture_ns,sequence,body_id");
  for (int j = 0; j < control::kNumSkeletonJoints; ++j) {
    const std::string_view nm = control::skeleton_joint_name(static_cast<control::SkeletonJoint>(j));
    const int len = static_cast<int>(nm.size());
    std::fprintf(fp, ",%.*s_x,%.*s_y,%.*s_z,%.*s_c", len, nm.data(), len, nm.data(), len, nm.data(), len, nm.data());
  }
  std::fprintf(fp, "\n");
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    const SkeletonFrame& fr = rec.frames[i];
    std::fprintf(fp, "%lld,%lld,%u,%u", static_cast<long long>(rec.t_available_ns[i]),
                 static_cast<long long>(fr.t_capture_ns), fr.sequence, fr.body_id);
    for (std::size_t j = 0; j < fr.p_KJ_K.size(); ++j)
      std::fprintf(fp, ",%.17g,%.17g,%.17g,%.17g", fr.p_KJ_K[j].x(), fr.p_KJ_K[j].y(), fr.p_KJ_K[j].z(),
                   fr.confidence[j]);
    std::fprintf(fp, "\n");
  }
  if (std::ferror(fp) != 0) throw std::runtime_error(path + ": write error");
}

SkeletonRecording load_skeleton_recording(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the file");
  auto fail = [&path](std::size_t line, const std::string& why) -> void {
    std::string w = path;
    w.append(":").append(std::to_string(line)).append(": ").append(why);
    throw std::runtime_error(w);
  };
  SkeletonRecording rec;
  std::string line;
  std::size_t line_no = 0;
  bool header = false;
  bool columns = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1) {
      if (line != kRecordingMagic)
        fail(1, "not a dualarm skeleton recording (expected \"# dualarm skeleton recording v1\")");
      header = true;
      continue;
    }
    if (line.empty()) continue;
    if (line.front() == '#') {
      const std::string_view v(line);
      auto value = [&](std::string_view key, std::int64_t& out) {
        if (v.substr(0, key.size()) != key) return false;
        if (!parse_int(v.substr(key.size()), out)) fail(line_no, "bad value of " + std::string(key));
        return true;
      };
      if (!value("# start_ns=", rec.start_ns)) (void)value("# timeout_ns=", rec.timeout_ns);
      continue;
    }
    if (!columns) {
      if (line.rfind("t_available_ns,", 0) != 0) fail(line_no, "expected the column line");
      columns = true;
      continue;
    }
    std::vector<std::string_view> cells;
    std::string_view rest(line);
    while (true) {
      const std::size_t c = rest.find(',');
      cells.push_back(rest.substr(0, c));
      if (c == std::string_view::npos) break;
      rest.remove_prefix(c + 1);
    }
    constexpr std::size_t kCols = 4 + 4 * control::kNumSkeletonJoints;
    if (cells.size() != kCols)
      fail(line_no, "expected " + std::to_string(kCols) + " columns, got " + std::to_string(cells.size()));
    std::int64_t t_av = 0;
    SkeletonFrame f;
    if (!parse_int(cells[0], t_av)) fail(line_no, "column 1 (t_available_ns): not an integer");
    if (!parse_int(cells[1], f.t_capture_ns)) fail(line_no, "column 2 (t_capture_ns): not an integer");
    if (!parse_int(cells[2], f.sequence)) fail(line_no, "column 3 (sequence): not an unsigned integer");
    if (!parse_int(cells[3], f.body_id)) fail(line_no, "column 4 (body_id): not an unsigned integer");
    for (std::size_t j = 0; j < static_cast<std::size_t>(control::kNumSkeletonJoints); ++j) {
      double v[4] = {};
      for (std::size_t c = 0; c < 4; ++c) {
        const std::size_t col = 4 + 4 * j + c;
        if (!parse_double(cells[col], v[c]) || !std::isfinite(v[c]))
          fail(line_no, "column " + std::to_string(col + 1) + ": not a finite number");
      }
      f.p_KJ_K[j] = Vector3d(v[0], v[1], v[2]);
      f.confidence[j] = v[3];
    }
    if (!rec.t_available_ns.empty() && t_av < rec.t_available_ns.back())
      fail(line_no, "t_available_ns goes back in time");
    rec.t_available_ns.push_back(t_av);
    rec.frames.push_back(f);
  }
  if (!header) fail(1, "empty file");
  if (!columns) fail(line_no, "no column line");
  return rec;
}

// ---------------------------------------------------------------------------------------------
// ReplayedOperator

ReplayedOperator::ReplayedOperator(SkeletonRecording recording) : rec_(std::move(recording)), now_ns_(rec_.start_ns) {
  if (rec_.frames.size() != rec_.t_available_ns.size())
    throw std::invalid_argument("ReplayedOperator: frames and times differ in number");
  if (!std::is_sorted(rec_.t_available_ns.begin(), rec_.t_available_ns.end()))
    throw std::invalid_argument("ReplayedOperator: t_available_ns must be non-decreasing");
  if (rec_.timeout_ns <= 0) throw std::invalid_argument("ReplayedOperator: timeout_ns must be > 0");
}

void ReplayedOperator::advance_to(std::int64_t t_ns) noexcept {
  now_ns_ = std::max(now_ns_, t_ns);
  const auto n = static_cast<std::int64_t>(rec_.frames.size());
  while (next_ < n && rec_.t_available_ns[static_cast<std::size_t>(next_)] <= now_ns_) ++next_;
}

LinkStatus ReplayedOperator::read(SkeletonFrame& out) noexcept {
  const std::int64_t latest = next_ - 1;
  if (latest > last_returned_) {
    out = rec_.frames[static_cast<std::size_t>(latest)];
    last_returned_ = latest;
    return LinkStatus::kOk;
  }
  const std::int64_t t_last = latest >= 0 ? rec_.t_available_ns[static_cast<std::size_t>(latest)] : rec_.start_ns;
  return now_ns_ - t_last > rec_.timeout_ns ? LinkStatus::kLost : LinkStatus::kNoData;
}

}  // namespace dualarm::hostsim

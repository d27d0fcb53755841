#pragma once
/// @file The simulated operator (paper Sec. V.D): a scripted person in front of a body tracker,
/// producing canonical skeleton frames (control::SkeletonFrame) as a control::SkeletonSource, in
/// lockstep with the simulation clock. Scripts are YAML (config/operators/*.yaml, format in
/// docs/skeleton-stream.md, section "Operator scripts"); recordings are CSV.
///
/// Frames. K is the tracker's frame (Kinect v2 camera space): right-handed, y up, z from the
/// camera into the scene, so x points to the camera's left, which is the operator's RIGHT (the
/// operator faces the camera, looking along -z). The operator's forward is -z_K. The pelvis P
/// (midpoint of the hip joints) starts at stance.p_KP_K; the floor is at y_K = p_KP.y - 0.530 H.
///
/// Body proportions are fractions of the height H (Winter, "Biomechanics and Motor Control of
/// Human Movement", segment lengths): hip joint height 0.530 H, shoulder height 0.818 H,
/// shoulder width 0.259 H, hip joint spacing 0.110 H, upper arm 0.186 H, forearm 0.146 H, wrist
/// -> hand (palm centre) 0.045 H, thigh 0.245 H, shank 0.246 H, ankle height 0.039 H, neck
/// 0.850 H, head centre 0.930 H.
///
/// Timing. Frame k is captured at t0 + k / rate_hz and becomes available (is "received") at its
/// capture time + latency_s. Every frame has sequence k (dropped frames leave gaps). The body id
/// starts at `body_id` and increases by one after every `lost` step with new_body (the tracker
/// re-acquires the operator as a new body, as Kinect does; `new_body: false` for a brief occlusion). After the last step the operator keeps the final posture and
/// frames keep coming (if the last step is `lost`, none do).
///
/// Start-up (construction, loading) allocates and throws; advance_to(), read(),
/// frame_at_index() and ground_truth_hands() do not allocate.

#include <dualarm/control/skeleton.hpp>
#include <dualarm/control/types.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::hostsim {

enum class OperatorAction : std::uint8_t {
  kStand = 0,      ///< arms down at the sides, feet together
  kKickLeft,       ///< the left ankle swings forward/up by amplitude_m and back (start gesture)
  kHandsTogether,  ///< both hands meet gap_m apart in front of the chest (pause gesture)
  kHandsApart,     ///< hands width_m apart at shoulder height (home / release gesture)
  kMoveHands,      ///< the holding posture moves rigidly by translation_m / rotation_deg
  kHold,           ///< keep the current posture
  kLost,           ///< no frames at all (walked out of view)
  kLowConfidence,  ///< the current posture, all confidences = `confidence`
  kWalk,           ///< the whole body translates by translation_m
};

/// @return the script name of `a` ("kick_left", ...).
[[nodiscard]] const char* to_string(OperatorAction a) noexcept;

/// One step of a script. Fields not used by the action keep their defaults.
struct OperatorStep {
  OperatorAction action = OperatorAction::kStand;
  double duration_s = 1.0;  ///< > 0
  /// min-jerk blend from the previous posture [s], clamped to the duration. 0.5 s keeps the hands'
  /// peak speed under ~3 m/s for the largest change (hands far apart -> together).
  double transition_s = 0.5;
  double amplitude_m = 0.35;  ///< kick_left: rise of the left ankle at the top of the kick
  double width_m = 1.5;       ///< hands_apart: hand-to-hand distance [m]
  double hold_width_m = 0.4;  ///< move_hands: hand-to-hand distance while holding (YAML width_m)
  double gap_m = 0.05;        ///< hands_together: hand-to-hand distance
  control::Vector3d translation_m = control::Vector3d::Zero();  ///< move_hands / walk, in K
  control::Vector3d rotation_deg = control::Vector3d::Zero();   ///< move_hands: rotation vector in K
  double confidence = 0.1;                                      ///< low_confidence: every joint's confidence
  bool new_body = true;  ///< lost: the tracker gives the operator a new body id afterwards
};

struct OperatorScript {
  std::string name;       ///< file name (for messages)
  double rate_hz = 30.0;  ///< tracker frame rate, (0, 1000]
  std::uint64_t seed = 7;
  double noise_m = 0.004;                   ///< gaussian std of each joint coordinate [m], >= 0
  double dropout_probability = 0.0;         ///< chance a dropout run starts at a frame, [0, 1)
  int dropout_max_frames = 1;               ///< a run drops 1..max frames, >= 1
  double latency_s = 0.04;                  ///< capture -> available [s], >= 0
  control::Vector3d p_KP_K{0.0, 0.0, 2.4};  ///< the pelvis at t0 [m]
  double height_m = 1.75;                   ///< in [1.2, 2.2]
  std::uint32_t body_id = 1;
  std::vector<OperatorStep> steps;  ///< at least one
};

/// Parses a script. @param name used in error messages (a file name). @throws std::runtime_error
/// "name: steps[3].amplitude_m: must be > 0 (line 9)" style messages naming the field.
[[nodiscard]] OperatorScript parse_operator_script(const std::string& yaml_text, const std::string& name);
/// Reads and parses a file. @throws std::runtime_error naming the file (and field, step index).
[[nodiscard]] OperatorScript load_operator_script(const std::string& path);

/// The noise-free hands at a time: what teleoperation should follow.
struct HandsTruth {
  control::Vector3d p_KHl_K = control::Vector3d::Zero();  ///< left hand [m]
  control::Vector3d p_KHr_K = control::Vector3d::Zero();  ///< right hand [m]
  control::Vector3d p_KM_K = control::Vector3d::Zero();   ///< midpoint of the hands [m]
  control::Vector3d axis_K = control::Vector3d::UnitX();  ///< unit vector left hand -> right hand
  double width_m = 0.0;                                   ///< hand-to-hand distance [m]
};

/// A recorded stream: every delivered frame with the time it became available.
struct SkeletonRecording {
  std::int64_t start_ns = 0;  ///< t0 of the source (kLost timing before the first frame)
  std::int64_t timeout_ns = 500'000'000;
  std::vector<std::int64_t> t_available_ns;  ///< non-decreasing, one per frame
  std::vector<control::SkeletonFrame> frames;
};

class SimulatedOperator final : public control::SkeletonSource {
 public:
  /// @param seed overrides script.seed. @param t0_ns capture time of frame 0 (the simulation
  /// clock). @throws std::invalid_argument for an invalid script (e.g. an unreachable hand pose).
  explicit SimulatedOperator(OperatorScript script, std::optional<std::uint64_t> seed = std::nullopt,
                             std::int64_t t0_ns = 0, std::int64_t timeout_ns = 500'000'000);

  /// Sets the simulation time [ns] (lockstep; may only move forward: an earlier time is ignored).
  /// @note Real-time safe: no allocation, no locks, no throw.
  void advance_to(std::int64_t t_ns) noexcept;
  /// The newest frame available at the current time and newer than the last one returned: kOk;
  /// kNoData if none; kLost while no frame became available for timeout_ns (measured from t0
  /// before the first frame). @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] control::LinkStatus read(control::SkeletonFrame& out) noexcept override;

  /// Frame k as the tracker produced it (noise included), for any k (past the end of the script:
  /// the final posture). `dropped` is true when it is not delivered (a dropout or a `lost` step);
  /// `out` is still filled then. @return whether k < num_frames() (within the script).
  /// @note Real-time safe.
  bool frame_at_index(std::uint32_t k, control::SkeletonFrame& out, bool& dropped) const noexcept;
  /// Capture time of frame k [ns]; available at capture + latency_ns().
  [[nodiscard]] std::int64_t capture_time_ns(std::uint32_t k) const noexcept;
  /// Frames whose capture time lies in [t0, t0 + duration).
  [[nodiscard]] std::uint32_t num_frames() const noexcept { return num_frames_; }
  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }
  [[nodiscard]] std::int64_t latency_ns() const noexcept { return latency_ns_; }
  [[nodiscard]] std::int64_t t0_ns() const noexcept { return t0_ns_; }
  [[nodiscard]] std::int64_t now_ns() const noexcept { return now_ns_; }
  /// Start time of step i [s from t0] (i == steps.size(): the end).
  [[nodiscard]] double step_start_s(std::size_t i) const noexcept;
  /// The noise-free hands at capture time t_ns (clamped to the script). @note Real-time safe.
  [[nodiscard]] HandsTruth ground_truth_hands(std::int64_t t_ns) const noexcept;
  /// The noise-free frame at capture time t_ns (all 16 joints, confidences as delivered).
  void ground_truth_frame(std::int64_t t_ns, control::SkeletonFrame& out) const noexcept;
  /// Every delivered frame of the script, for write_skeleton_recording(). Allocates.
  [[nodiscard]] SkeletonRecording record() const;

  [[nodiscard]] const OperatorScript& script() const noexcept { return script_; }
  [[nodiscard]] std::uint64_t seed() const noexcept { return seed_; }

  /// Internal: a posture's key points (public so the implementation's helpers can use it).
  struct Posture {
    control::Vector3d p_KP_K = control::Vector3d::Zero();       ///< pelvis
    control::Vector3d p_PHl_K = control::Vector3d::Zero();      ///< left hand, from the pelvis
    control::Vector3d p_PHr_K = control::Vector3d::Zero();      ///< right hand, from the pelvis
    control::Vector3d d_ankle_l_K = control::Vector3d::Zero();  ///< left ankle off its rest
    control::Vector3d d_ankle_r_K = control::Vector3d::Zero();  ///< right ankle off its rest
  };
  /// Internal: the holding pose carried from step to step (the hands' midpoint from the pelvis,
  /// the rotation of the hand-to-hand axis from x_K, the width) and whether the arms are in it.
  struct HoldPose {
    bool holding = false;
    control::Vector3d m_P = control::Vector3d::Zero();
    control::Matrix3d R = control::Matrix3d::Identity();
    double width = 0.4;
  };

 private:
  [[nodiscard]] Posture posture_at(double t_s, double& confidence, bool& visible,
                                   std::uint32_t& body_offset) const noexcept;
  OperatorScript script_;
  std::uint64_t seed_ = 0;
  std::int64_t t0_ns_ = 0;
  std::int64_t timeout_ns_ = 0;
  std::int64_t latency_ns_ = 0;
  std::int64_t now_ns_ = 0;
  double duration_s_ = 0.0;
  std::uint32_t num_frames_ = 0;
  std::vector<double> step_start_s_;        // size steps + 1
  std::vector<Posture> step_from_;          // the posture each step starts from
  std::vector<Posture> step_end_;           // the posture each step ends in
  std::vector<std::uint32_t> step_body_;    // body id offset per step
  std::vector<HoldPose> step_hold_;         // the holding pose each step starts from
  std::vector<std::uint8_t> dropped_;       // per frame in [0, num_frames)
  std::vector<std::int64_t> last_present_;  // newest delivered frame <= k, -1 none
  std::int64_t last_returned_ = -1;
};

/// Writes a recording as CSV (docs/skeleton-stream.md, "Recordings"): comment header lines
/// "# dualarm skeleton recording v1", "# start_ns=...", "# timeout_ns=...", a column line, then
/// one line per frame: t_available_ns,t_capture_ns,sequence,body_id, then 16 x (x,y,z,c) in the
/// canonical order, numbers as %.17g (exact round trip). @throws std::runtime_error.
void write_skeleton_recording(const std::string& path, const SkeletonRecording& recording);
/// Reads one. @throws std::runtime_error naming the file, line and column.
[[nodiscard]] SkeletonRecording load_skeleton_recording(const std::string& path);

/// Plays a recording back with SimulatedOperator's advance_to()/read() semantics: a recording of
/// a SimulatedOperator replayed in the same lockstep gives bit-identical frames.
class ReplayedOperator final : public control::SkeletonSource {
 public:
  /// @throws std::invalid_argument if the times are not non-decreasing or sizes differ.
  explicit ReplayedOperator(SkeletonRecording recording);
  /// @note Real-time safe: no allocation, no locks, no throw.
  void advance_to(std::int64_t t_ns) noexcept;
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] control::LinkStatus read(control::SkeletonFrame& out) noexcept override;
  [[nodiscard]] const SkeletonRecording& recording() const noexcept { return rec_; }

 private:
  SkeletonRecording rec_;
  std::int64_t now_ns_ = 0;
  std::int64_t next_ = 0;  // frames [0, next_) are available
  std::int64_t last_returned_ = -1;
};

}  // namespace dualarm::hostsim

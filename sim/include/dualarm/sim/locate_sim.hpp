#pragma once
/// @file `dualarm sim --scenario locate`: both arms servo to the pre-grasp alignment by vision
/// (paper Sec. V.A, Figs. 17-18). Per wrist a SimulatedCamera renders the object's tags at the true
/// poses, a CameraPipeline thread detects them and estimates the planes; the 500 Hz LocateCycle
/// reads the results through ResultReader (age rule), places the object in B with the flange pose
/// of each frame's capture time, filters the estimate and servos both tools to the desired poses of
/// control/visual_servo.hpp with its three potentials. docs/vision.md, "Visual servoing".
///
/// Lockstep and determinism: the pipeline threads run for real, but the lockstep runner makes
/// simulated time wait for them: a frame is published every `frame_cycles` cycles, the runner
/// waits (on the wall clock, outside the cycle) until both pipelines have delivered that frame's
/// result, and hands the result to the cycle `latency_s` of simulated time after its capture. Each
/// frame is rendered from one published scene, with the noise seeded by its sequence, so a run
/// is bit-identical whatever the threads' timing.
#include <dualarm/firmware/locate_cycle.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>

#include <array>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::sim {

/// The arms' start: home with each pad moved `back_m` further out along its contact normal (the
/// observation pose, from which the wrist cameras see the tag planes), by kinematic iteration.
[[nodiscard]] control::Vector15d observation_pose(const control::DualArmModel& model, double back_m);

/// A random placement in the documented reachable range around the default: +-6 cm along x_B,
/// +-2 cm along y_B, +-5 cm along z_B, yaw +-15 deg about z_B (upright on a table).
[[nodiscard]] control::Transform random_placement(const control::DualArmModel& model,
                                                  const config::ObjectParams& object, std::uint64_t seed);

/// One sample of both tools' pose errors against the desired poses from the TRUE object (plots).
struct LocateTraceSample {
  double t_s = 0.0;
  std::array<control::Vector3d, control::kNumArms> e_p_m{};    ///< p_BT - p_BT_desired [m]
  std::array<control::Vector3d, control::kNumArms> e_R_rad{};  ///< rotation vector of R_BT R_desired^T [rad]
};

struct LocateSimOptions {
  config::ObjectParams object{};
  control::TagLayout layout{};
  std::optional<control::Transform> X_BO;  ///< placement; default_placement() if unset
  double back_m = 0.12;                    ///< observation pose: pads this far out of home [m]
  control::VisualServoParams servo{};
  firmware::LocateGate gate{};
  hostsim::CameraEffects effects{};  ///< rendering (supersample 2 by default, see below)
  double noise_std_rad = 1e-5;       ///< joint measurement noise of the simulated robot
  std::uint64_t seed = 1;            ///< robot noise and camera noise seeds
  int frame_cycles = 17;             ///< a frame every 17 cycles = 34 ms (29.4 Hz)
  double latency_s = 0.060;          ///< capture to delivery to the cycle (simulated) [s]
  double max_time_s = 12.0;          ///< give up after this much simulated time [s]
  double settle_s = 0.2;             ///< aligned = within tolerance for this long [s]
  double tol_pos_m = 0.002;
  double tol_rot_rad = 0.02;
  std::FILE* progress = nullptr;
  std::vector<LocateTraceSample>* trace = nullptr;  ///< if set: a sample every trace_every cycles
  int trace_every = 5;
  LocateSimOptions() { effects.supersample = 2; }
};

struct LocateArmSummary {
  double pos_err_m = 0.0, rot_err_rad = 0.0;  ///< final tool pose against the desired pose from the TRUE object pose
  control::Vector3d p_BT = control::Vector3d::Zero();  ///< final tool position [m]
};

struct LocateSimSummary {
  std::string status = "not_aligned";  ///< aligned | not_aligned | fault
  std::string object;
  control::Transform X_BO_true;
  double aligned_after_s = -1.0;  ///< start of the settled streak, simulated [s]
  std::array<LocateArmSummary, control::kNumArms> arms{};
  double estimate_err_m = 0.0, estimate_err_rad = 0.0;                           ///< final object estimate vs truth
  std::array<control::CameraIntrinsics, control::kNumArms> camera_intrinsics{};  ///< what the cameras rendered with
  double vision_rate_hz = 0.0;      ///< results used by the cycle per second of simulated time, per camera
  double vision_latency_ms = 0.0;   ///< capture to delivery (simulated)
  double processing_ms_mean = 0.0;  ///< wall time per published frame until both pipelines delivered
  std::uint64_t frames = 0, measurements = 0;
  std::uint32_t search_legs = 0;  ///< firmware::LocateSearch offsets reached before the first plane
  std::uint64_t fov_active_cycles = 0, object_active_cycles = 0, body_active_cycles = 0;
  double simulated_time_s = 0.0, wall_time_s = 0.0;
  std::uint64_t cycles = 0;
  std::string fault;
};

/// Runs the locate scenario in lockstep. @throws std::invalid_argument / std::runtime_error at
/// start-up or if a pipeline stops delivering (10 s on the wall clock per frame).
[[nodiscard]] LocateSimSummary run_locate_sim(const control::DualArmModel& model, const LocateSimOptions& options);

}  // namespace dualarm::sim

#pragma once
/// @file A simulated wrist camera: renders an object's tag planes (control/tag_layout.hpp) into
/// 8-bit grayscale frames through the exact plane-to-image homography, the tags drawn from
/// libapriltag's own family bitmaps, antialiased by supersampling, then optional blur, vignetting,
/// gain, gamma and noise. Implements control::CameraSource, so a vision pipeline cannot tell it
/// from the V4L2 driver. docs/vision.md.
///
/// Pixel convention of control/camera.hpp: subsample (i, j) of pixel (u, v) is at
/// (u - 0.5 + (i + 0.5) / S, v - 0.5 + (j + 0.5) / S). Lens distortion is rendered exactly at
/// pixel corners (iterative undistortion) and interpolated bilinearly inside each pixel.
///
/// Deterministic: a frame depends only on the scene, the effects, the seed and the frame's
/// sequence number (the noise generator is seeded with both), not on timing or threads.

#include <dualarm/control/camera.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace dualarm::hostsim {

/// Image formation. Radiance is in [0, 1] (1 = white paper under the nominal light).
struct CameraEffects {
  int supersample = 4;         ///< S x S samples per pixel, >= 1
  double background = 0.35;    ///< radiance where no plane is seen
  double ink = 0.04;           ///< reflectance of the black ink (times the sheet's light)
  double blur_sigma_px = 0.0;  ///< Gaussian blur (optics, defocus) [px], 0: none
  double vignetting = 0.0;     ///< radiance falls by this fraction at the image corner (r^2 law)
  double gain = 1.0;           ///< exposure gain on radiance
  double gamma = 1.0;          ///< output = (gain L)^(1 / gamma)
  double noise_sigma = 0.0;    ///< additive Gaussian read noise [grey levels]
};

/// What the renderer knows of one tag in one frame (for tests; never seen by the pipeline).
struct TagTruth {
  int id = -1;
  int plane_index = -1;
  int layout_index = -1;                        ///< 0 target, 1.. supports
  control::Transform X_CG;                      ///< true tag pose in C
  std::array<Eigen::Vector2d, 4> corners_px{};  ///< true corners (order of tag_layout.hpp) [px]
  bool facing = false;                          ///< the printed side faces the camera
  bool in_image = false;                        ///< facing, in front, all corners inside the image
};

class SimulatedCamera final : public control::CameraSource {
 public:
  /// @throws std::invalid_argument for an unknown family or bad effects (start-up).
  SimulatedCamera(const control::CameraIntrinsics& intrinsics, const control::TagLayout& layout,
                  const CameraEffects& effects = {}, std::uint64_t seed = 1, double rate_hz = 30.0);
  ~SimulatedCamera() override;
  SimulatedCamera(const SimulatedCamera&) = delete;
  SimulatedCamera& operator=(const SimulatedCamera&) = delete;

  [[nodiscard]] const control::CameraIntrinsics& intrinsics() const noexcept override { return K_; }
  [[nodiscard]] const control::TagLayout& layout() const noexcept { return layout_; }
  [[nodiscard]] const CameraEffects& effects() const noexcept { return effects_; }
  void set_effects(const CameraEffects& effects);

  /// Renders the object seen from the camera, X_CO = object in camera frame, into `out`
  /// (allocated to the camera's size by the caller, else nothing is done and false is returned).
  /// `sequence` seeds the noise. Allocation-free after the first call; not real-time (tens of ms).
  bool render(const control::Transform& X_CO, std::uint32_t sequence, control::GrayFrame& out);

  /// With supersampling, a pixel whose samples provably share one value (its footprint on the
  /// plane inside one bit cell, on clear paper, or off the sheet) is not sampled one by one; the
  /// frame is bit-identical either way. false evaluates every sample (for the test that shows it).
  void set_whole_pixel_shortcut(bool on) noexcept { whole_pixel_shortcut_ = on; }

  /// Ground truth for X_CO: every tag of the layout.
  [[nodiscard]] std::vector<TagTruth> truth(const control::Transform& X_CO) const;

  /// Scene for grab(): the object pose in the camera frame and the capture time. Callable from
  /// another thread than grab() (a seqlock on atomics: no lock, no allocation).
  /// @note Real-time safe.
  void set_scene(const control::Transform& X_CO, std::int64_t t_ns) noexcept;

  /// Renders the latest scene (set_scene) as the next frame, sequence counting from 1. kNoFrame
  /// before the first set_scene() or when the scene's time has not advanced by one frame period
  /// (1 / rate_hz) since the last frame. Does not sleep.
  [[nodiscard]] control::CameraStatus grab(control::GrayFrame& out, std::int64_t timeout_ns) noexcept override;

 private:
  struct Impl;
  control::CameraIntrinsics K_;
  control::TagLayout layout_;
  CameraEffects effects_;
  std::uint64_t seed_;
  std::int64_t period_ns_;
  std::unique_ptr<Impl> impl_;
  // Seqlock-published scene: 12 numbers of X_CO and the time.
  std::atomic<std::uint64_t> scene_seq_{0};
  std::array<std::atomic<double>, 12> scene_X_{};
  std::atomic<std::int64_t> scene_t_ns_{0};
  std::int64_t last_frame_t_ns_ = 0;
  std::uint32_t next_sequence_ = 1;
  bool have_frame_ = false;
  bool whole_pixel_shortcut_ = true;
};

}  // namespace dualarm::hostsim

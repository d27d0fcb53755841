#pragma once
/// @file The camera seam: what a vision pipeline sees of a camera. The simulated wrist cameras
/// (hostsim/) and the V4L2 driver (drivers/) implement CameraSource, so a pipeline cannot tell them
/// apart. Plain data and an abstract port: no OpenCV, no I/O here.
///
/// Pixel coordinates (the OpenCV convention, used everywhere in dualarm): the centre of the pixel
/// in column u, row v is at (u, v); the image covers [-0.5, width - 0.5] x [-0.5, height - 0.5];
/// u grows to the right, v downwards. The principal point (cx, cy) is in this convention, as an
/// OpenCV calibration gives it. libapriltag reports corners with pixel centres at (u + 0.5, v + 0.5);
/// vision/ converts (docs/vision.md).
///
/// Camera frame C (optical): origin at the centre of projection, z_C along the optical axis
/// (forward), x_C to the right in the image, y_C down. A point p_C = (x, y, z), z > 0, projects to
/// (u, v) = (fx x' + cx, fy y' + cy) with (x', y') = distort(x / z, y / z) (Brown-Conrady: k1, k2,
/// k3 radial, p1, p2 tangential, OpenCV's order and formula).

#include <dualarm/control/types.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dualarm::control {

/// Pinhole intrinsics and lens distortion (OpenCV model and pixel convention). Units: pixels.
struct CameraIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 600.0;
  double fy_px = 600.0;
  double cx_px = 319.5;  ///< principal point; (W - 1) / 2 is the image centre in this convention
  double cy_px = 239.5;
  /// k1, k2, p1, p2, k3 (OpenCV's order). All zero: no distortion.
  std::array<double, 5> distortion{};
};

/// The built-in SDA10's wrist camera (the robot model's default, docs/robot-model.md): 640 x 480,
/// f = 550 px (60.4 x 47.1 deg field of view), principal point at the image centre, no distortion.
[[nodiscard]] inline CameraIntrinsics default_wrist_camera() noexcept {
  CameraIntrinsics K;
  K.width_px = 640;
  K.height_px = 480;
  K.fx_px = 550.0;
  K.fy_px = 550.0;
  K.cx_px = 319.5;
  K.cy_px = 239.5;
  return K;
}

/// Where a camera sits: its optical frame C in the flange frame F of one arm.
struct CameraMount {
  Arm arm = Arm::kLeft;
  Transform X_FC;
};

/// Applies the distortion model to normalised coordinates (x / z, y / z). @note Real-time safe.
[[nodiscard]] inline Eigen::Vector2d distort_normalized(const CameraIntrinsics& K, const Eigen::Vector2d& xy) noexcept {
  const double x = xy.x();
  const double y = xy.y();
  const double r2 = x * x + y * y;
  const auto& d = K.distortion;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x),
          y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y};
}

/// Projects a point given in C to pixels (convention above). @pre p_CQ_C.z() > 0.
/// @note Real-time safe.
[[nodiscard]] inline Eigen::Vector2d project_to_pixels(const CameraIntrinsics& K, const Vector3d& p_CQ_C) noexcept {
  const Eigen::Vector2d xd = distort_normalized(K, {p_CQ_C.x() / p_CQ_C.z(), p_CQ_C.y() / p_CQ_C.z()});
  return {K.fx_px * xd.x() + K.cx_px, K.fy_px * xd.y() + K.cy_px};
}

/// An 8-bit grayscale frame with its own buffer, sized once (allocate()) and then refilled by
/// CameraSource::grab() without allocating. Row r starts at pixels.data() + r * stride.
struct GrayFrame {
  int width = 0;
  int height = 0;
  int stride = 0;                    ///< bytes per row, >= width
  std::vector<std::uint8_t> pixels;  ///< height * stride bytes
  std::int64_t t_ns = 0;             ///< capture time (mid-exposure) on the robot clock [ns]
  std::uint32_t sequence = 0;        ///< camera frame counter (gaps = dropped frames)

  /// Sizes the buffer (start-up; allocates). Pixels are zeroed.
  void allocate(int w, int h) {
    width = w;
    height = h;
    stride = w;
    pixels.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  }
  [[nodiscard]] std::uint8_t* row(int r) noexcept { return pixels.data() + static_cast<std::ptrdiff_t>(r) * stride; }
  [[nodiscard]] const std::uint8_t* row(int r) const noexcept {
    return pixels.data() + static_cast<std::ptrdiff_t>(r) * stride;
  }
  [[nodiscard]] std::uint8_t at(int u, int v) const noexcept {
    return pixels[static_cast<std::size_t>(v) * static_cast<std::size_t>(stride) + static_cast<std::size_t>(u)];
  }
};

/// Result of CameraSource::grab(). Never thrown.
enum class CameraStatus : std::uint8_t {
  kOk = 0,     ///< a new frame is in `out`
  kNoFrame,    ///< no new frame within the wait bound (`out` unchanged)
  kWrongSize,  ///< `out` was not allocated to the camera's size (nothing written)
  kClosed,     ///< the camera was closed or never opened
  kError,      ///< a device error
};

constexpr const char* to_string(CameraStatus s) noexcept {
  switch (s) {
    case CameraStatus::kOk: return "ok";
    case CameraStatus::kNoFrame: return "no_frame";
    case CameraStatus::kWrongSize: return "wrong_size";
    case CameraStatus::kClosed: return "closed";
    case CameraStatus::kError: return "error";
  }
  return "unknown";
}

/// A camera as a vision pipeline sees it. Called from the pipeline's own (non-real-time) thread,
/// never from the 500 Hz cycle.
class CameraSource {
 public:
  virtual ~CameraSource() = default;
  /// Calibration of the frames grab() delivers (their size is width_px x height_px).
  [[nodiscard]] virtual const CameraIntrinsics& intrinsics() const noexcept = 0;
  /// Copies the next frame into `out` (which must be allocated to the camera's size), with its
  /// capture time and sequence. Waits at most `timeout_ns` for one (0: do not wait).
  /// No allocation once `out` is sized.
  [[nodiscard]] virtual CameraStatus grab(GrayFrame& out, std::int64_t timeout_ns) noexcept = 0;
};

}  // namespace dualarm::control

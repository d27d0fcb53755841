#pragma once
/// @file A real camera behind the control::CameraSource seam: OpenCV VideoCapture on the V4L2
/// backend, frames converted to 8-bit grayscale and stamped with the V4L2 buffer time.
///
/// Lives in vision/ rather than drivers/ so that OpenCV stays inside one library: drivers/ is
/// codec-only, heap-free and fuzzed, and this is a thin wrapper around OpenCV's own driver.
///
/// Clock: V4L2 stamps buffers with CLOCK_MONOTONIC (UVC and most drivers), the clock of the
/// real-time runner, so t_ns is comparable with the cycle's time. When the backend gives no stamp
/// the time of the grab's return on CLOCK_MONOTONIC is used. Not tested against hardware here.

#include <dualarm/control/camera.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace dualarm::vision {

struct V4l2CameraParams {
  std::string device = "/dev/video0";  ///< device path (or a number "0", "1", ...)
  int width_px = 640;                  ///< requested size; the camera must deliver exactly this
  int height_px = 480;
  double rate_hz = 30.0;                 ///< requested frame rate
  control::CameraIntrinsics intrinsics;  ///< its calibration (calibration.hpp); size must match
};

class V4l2Camera final : public control::CameraSource {
 public:
  /// Opens the device and checks the delivered size against the calibration.
  /// @throws std::runtime_error "<device>: <reason>" (no such device, not a capture device, size).
  explicit V4l2Camera(const V4l2CameraParams& params);
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  [[nodiscard]] const control::CameraIntrinsics& intrinsics() const noexcept override { return params_.intrinsics; }
  /// Waits up to timeout_ns for the next frame (VideoCapture::waitAny, V4L2's select()), then
  /// converts it into `out`. kNoFrame on timeout, kError on a device error.
  [[nodiscard]] control::CameraStatus grab(control::GrayFrame& out, std::int64_t timeout_ns) noexcept override;

 private:
  struct Impl;
  V4l2CameraParams params_;
  std::unique_ptr<Impl> impl_;
  std::uint32_t sequence_ = 0;
};

}  // namespace dualarm::vision

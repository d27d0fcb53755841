#include <dualarm/vision/v4l2_camera.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <sys/stat.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <vector>

namespace dualarm::vision {

struct V4l2Camera::Impl {
  std::vector<cv::VideoCapture> streams;  // one: waitAny() takes a vector
  std::vector<int> ready;
  cv::Mat raw;
  cv::Mat gray;
};

namespace {
[[noreturn]] void fail(const std::string& device, const std::string& why) {
  throw std::runtime_error(device + ": " + why);
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

V4l2Camera::V4l2Camera(const V4l2CameraParams& params) : params_(params), impl_(std::make_unique<Impl>()) {
  if (params.intrinsics.width_px != params.width_px || params.intrinsics.height_px != params.height_px)
    fail(params.device, "the calibration is for " + std::to_string(params.intrinsics.width_px) + "x" +
                            std::to_string(params.intrinsics.height_px) + ", the requested size " +
                            std::to_string(params.width_px) + "x" + std::to_string(params.height_px));
  const bool is_index = !params.device.empty() && params.device.find_first_not_of("0123456789") == std::string::npos;
  if (!is_index) {
    struct stat st {};
    if (::stat(params.device.c_str(), &st) != 0)
      fail(params.device, std::string("cannot open (") + std::strerror(errno) + ")");
    if (!S_ISCHR(st.st_mode)) fail(params.device, "not a video device (not a character device)");
  }
  cv::VideoCapture cap;
  bool opened = false;
  try {
    opened = is_index ? cap.open(std::stoi(params.device), cv::CAP_V4L2) : cap.open(params.device, cv::CAP_V4L2);
  } catch (const cv::Exception& e) {
    fail(params.device, std::string("cannot open (") + e.what() + ")");
  }
  if (!opened || !cap.isOpened()) fail(params.device, "cannot open as a V4L2 capture device");
  (void)cap.set(cv::CAP_PROP_FRAME_WIDTH, params.width_px);
  (void)cap.set(cv::CAP_PROP_FRAME_HEIGHT, params.height_px);
  (void)cap.set(cv::CAP_PROP_FPS, params.rate_hz);
  const int w = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
  const int h = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
  if (w != params.width_px || h != params.height_px)
    fail(params.device, "delivers " + std::to_string(w) + "x" + std::to_string(h) + ", not the requested " +
                            std::to_string(params.width_px) + "x" + std::to_string(params.height_px));
  impl_->streams.push_back(std::move(cap));
  impl_->ready.reserve(1);
}

V4l2Camera::~V4l2Camera() = default;

control::CameraStatus V4l2Camera::grab(control::GrayFrame& out, std::int64_t timeout_ns) noexcept {
  if (out.width != params_.width_px || out.height != params_.height_px) return control::CameraStatus::kWrongSize;
  if (impl_->streams.empty() || !impl_->streams[0].isOpened()) return control::CameraStatus::kClosed;
  try {
    if (!cv::VideoCapture::waitAny(impl_->streams, impl_->ready, timeout_ns)) return control::CameraStatus::kNoFrame;
    cv::VideoCapture& cap = impl_->streams[0];
    if (!cap.retrieve(impl_->raw) || impl_->raw.empty()) return control::CameraStatus::kError;
    const double stamp_ms = cap.get(cv::CAP_PROP_POS_MSEC);
    if (impl_->raw.channels() == 3) {
      cv::cvtColor(impl_->raw, impl_->gray, cv::COLOR_BGR2GRAY);
    } else if (impl_->raw.channels() == 1) {
      impl_->gray = impl_->raw;
    } else {
      return control::CameraStatus::kError;
    }
    if (impl_->gray.cols != out.width || impl_->gray.rows != out.height || impl_->gray.depth() != CV_8U)
      return control::CameraStatus::kError;
    for (int r = 0; r < out.height; ++r)
      std::memcpy(out.row(r), impl_->gray.ptr<std::uint8_t>(r), static_cast<std::size_t>(out.width));
    out.t_ns = stamp_ms > 0.0 ? static_cast<std::int64_t>(stamp_ms * 1e6) : monotonic_ns();
    out.sequence = ++sequence_;
    return control::CameraStatus::kOk;
  } catch (...) {
    return control::CameraStatus::kError;
  }
}

}  // namespace dualarm::vision

#include <dualarm/vision/pipeline.hpp>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>

namespace dualarm::vision {

FrameProcessor::FrameProcessor(const control::CameraIntrinsics& K, const control::TagLayout& layout,
                               const PipelineParams& params)
    : K_(K), layout_(layout), params_(params), detector_(params.detector) {
  if (layout_.planes.size() > kMaxPlanes) throw std::invalid_argument("FrameProcessor: more than 2 tag planes");
  detections_.reserve(64);
}

void FrameProcessor::process(const control::GrayFrame& frame, VisionResult& out) {
  out = VisionResult{};
  out.arm = params_.arm;
  out.t_capture_ns = frame.t_ns;
  out.sequence = frame.sequence;
  detector_.detect(ImageView(frame), params_.rejection, detections_);
  out.num_detections = static_cast<int>(detections_.size());
  for (const auto& d : detections_) out.num_rejected += d.accepted() ? 0 : 1;
  out.num_planes = layout_.planes.size();
  for (std::size_t i = 0; i < out.num_planes; ++i) {
    const PlaneEstimate est = estimate_plane(layout_.planes[i], static_cast<int>(i), detections_, K_, params_.vote);
    PlaneResult& p = out.planes[i];
    p.valid = est.valid;
    if (!est.valid) continue;
    p.X_CP = est.X_CP;
    p.X_CG_target = est.X_CG_target;
    p.num_accepted = est.num_accepted;
    p.num_votes = est.num_votes;
    for (std::size_t k = 0; k < est.num_tags; ++k)
      if (est.tags[k].voted && est.tags[k].layout_index < 32) p.voter_mask |= 1U << est.tags[k].layout_index;
    p.rms_px = est.rms_px;
    p.confidence = est.confidence;
  }
}

CameraPipeline::CameraPipeline(control::CameraSource& camera, const control::TagLayout& layout,
                               const PipelineParams& params)
    : camera_(camera), params_(params), processor_(camera.intrinsics(), layout, params) {
  frame_.allocate(camera.intrinsics().width_px, camera.intrinsics().height_px);
}

CameraPipeline::~CameraPipeline() { stop(); }

void CameraPipeline::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
}

void CameraPipeline::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

PipelineStats CameraPipeline::stats() const noexcept {
  return {frames_.load(), pushed_.load(), queue_full_.load(), grab_errors_.load()};
}

void CameraPipeline::run() {
  // Below the process's priority (best effort: an unprivileged process may only raise niceness).
  if (params_.nice_increment > 0) {
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    const int base = ::getpriority(PRIO_PROCESS, tid);
    (void)::setpriority(PRIO_PROCESS, tid, base + params_.nice_increment);
  }
  VisionResult result;
  while (!stop_.load(std::memory_order_relaxed)) {
    const control::CameraStatus s = camera_.grab(frame_, params_.grab_timeout_ns);
    if (s == control::CameraStatus::kNoFrame) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(params_.idle_sleep_ns));
      continue;
    }
    if (s != control::CameraStatus::kOk) {
      grab_errors_.fetch_add(1, std::memory_order_relaxed);
      std::this_thread::sleep_for(std::chrono::nanoseconds(params_.grab_timeout_ns));
      continue;
    }
    processor_.process(frame_, result);
    frames_.fetch_add(1, std::memory_order_relaxed);
    if (queue_.try_push(result)) {
      pushed_.fetch_add(1, std::memory_order_relaxed);
    } else {
      queue_full_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

}  // namespace dualarm::vision

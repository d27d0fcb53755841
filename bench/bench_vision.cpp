/// @file The vision pipeline per 640x480 frame against its anchor, the bare libapriltag call
/// (apriltag_detector_detect on the same frames, same detector parameters, detections freed), and
/// two cameras' pipelines sharing one core. Figures: docs/performance.md.
///
/// The frames are rendered once by the simulated wrist camera (cardboard box, left plane, seeded
/// random views at 0.35-0.8 m and up to 45 deg, blur 0.6 px, noise 2 grey levels). Before timing,
/// main() checks that every frame gives a valid plane estimate; it aborts if not.

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/vision/detector.hpp>
#include <dualarm/vision/pipeline.hpp>

#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <thread>
#include <vector>

namespace {

namespace dc = dualarm::control;
namespace dv = dualarm::vision;
namespace dh = dualarm::hostsim;

constexpr std::size_t kNumFrames = 16;

struct Frames {
  dc::TagLayout layout = dualarm::config::built_in_tag_layout("cardboard_box");
  dc::CameraIntrinsics K = dc::default_wrist_camera();
  std::vector<dc::GrayFrame> frames;
  std::vector<dc::Transform> X_CO;  // the views, for BM_Render

  Frames() {
    dh::CameraEffects fx;
    fx.blur_sigma_px = 0.6;
    fx.noise_sigma = 2.0;
    dh::SimulatedCamera camera(K, layout, fx, 5);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (std::size_t i = 0; i < kNumFrames; ++i) {
      dc::Matrix3d R0;
      R0 << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      const double a = M_PI * uni(rng);
      const double d = 0.575 + 0.225 * uni(rng);
      dc::Transform X_CP;
      X_CP.R =
          R0 *
          Eigen::AngleAxisd(0.785 * std::abs(uni(rng)), dc::Vector3d(std::cos(a), std::sin(a), 0.0)).toRotationMatrix();
      X_CP.p = dc::Vector3d(0.08 * d * uni(rng), 0.08 * d * uni(rng), d);
      dc::GrayFrame f;
      f.allocate(K.width_px, K.height_px);
      X_CO.push_back(X_CP * layout.planes[0].X_OP.inverse());
      (void)camera.render(X_CO.back(), static_cast<std::uint32_t>(i + 1), f);
      f.sequence = static_cast<std::uint32_t>(i + 1);
      frames.push_back(std::move(f));
    }
  }
};

const Frames& frames() {
  static const Frames f;
  return f;
}

void BM_Detect_bare_apriltag(benchmark::State& state) {
  const Frames& F = frames();
  dv::TagDetector detector;  // tag36h11, decimate 2, one thread: the pipeline's defaults
  std::size_t i = 0;
  for (auto _ : state) {
    const dc::GrayFrame& f = F.frames[i++ % kNumFrames];
    benchmark::DoNotOptimize(detector.detect_bare(dv::ImageView(f)));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_Detect_bare_apriltag)->Unit(benchmark::kMillisecond);

void BM_Pipeline_frame(benchmark::State& state) {
  const Frames& F = frames();
  dv::FrameProcessor proc(F.K, F.layout, dv::PipelineParams{});
  dv::VisionResult r;
  std::size_t i = 0;
  for (auto _ : state) {
    proc.process(F.frames[i++ % kNumFrames], r);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_Pipeline_frame)->Unit(benchmark::kMillisecond);

// The simulated camera's renderer on the same 16 views, without blur or noise (as the locate and
// whole-scenario simulations render), with S x S samples per pixel (range(0)); range(1) = 1 with
// the whole-pixel shortcut, 0 with every sample evaluated (its anchor: the frames are
// bit-identical, tests/vision/test_synthetic.cpp).
void BM_Render(benchmark::State& state) {
  const Frames& F = frames();
  dh::CameraEffects fx;
  fx.supersample = static_cast<int>(state.range(0));
  dh::SimulatedCamera camera(F.K, F.layout, fx, 5);
  camera.set_whole_pixel_shortcut(state.range(1) != 0);
  dc::GrayFrame f;
  f.allocate(F.K.width_px, F.K.height_px);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(camera.render(F.X_CO[i % kNumFrames], static_cast<std::uint32_t>(i + 1), f));
    ++i;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_Render)
    ->ArgNames({"S", "shortcut"})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Args({4, 0})
    ->Args({4, 1})
    ->Unit(benchmark::kMillisecond);

// The pose part alone (both planes: IPPE per tag, vote, refinement) on each frame's detections.
void BM_PlaneEstimate_only(benchmark::State& state) {
  const Frames& F = frames();
  dv::TagDetector detector;
  std::vector<std::vector<dv::TagDetection>> dets(kNumFrames);
  for (std::size_t i = 0; i < kNumFrames; ++i)
    detector.detect(dv::ImageView(F.frames[i]), dv::RejectionParams{}, dets[i]);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& d = dets[i++ % kNumFrames];
    for (std::size_t p = 0; p < F.layout.planes.size(); ++p)
      benchmark::DoNotOptimize(dv::estimate_plane(F.layout.planes[p], static_cast<int>(p), d, F.K));
  }
}
BENCHMARK(BM_PlaneEstimate_only)->Unit(benchmark::kMicrosecond);

// Two pipeline threads (one per camera) pinned to the same core, each processing frames as fast
// as it can for the iteration; items = frames of both cameras, so items/s is the total rate.
void BM_TwoCameras_one_core(benchmark::State& state) {
  const Frames& F = frames();
  cpu_set_t mine;
  CPU_ZERO(&mine);
  (void)sched_getaffinity(0, sizeof mine, &mine);
  int core = 0;
  while (core < CPU_SETSIZE && !CPU_ISSET(core, &mine)) ++core;
  constexpr int kFramesPerCamera = 30;
  std::int64_t total = 0;
  for (auto _ : state) {
    std::vector<std::thread> threads;
    for (int cam = 0; cam < 2; ++cam) {
      threads.emplace_back([&F, core, cam] {
        cpu_set_t one;
        CPU_ZERO(&one);
        CPU_SET(core, &one);
        (void)pthread_setaffinity_np(pthread_self(), sizeof one, &one);
        dv::FrameProcessor proc(F.K, F.layout, dv::PipelineParams{});
        dv::VisionResult r;
        for (int k = 0; k < kFramesPerCamera; ++k) {
          proc.process(F.frames[static_cast<std::size_t>(k + 7 * cam) % kNumFrames], r);
          benchmark::DoNotOptimize(r);
        }
      });
    }
    for (auto& t : threads) t.join();
    total += 2 * kFramesPerCamera;
  }
  state.SetItemsProcessed(total);
}
BENCHMARK(BM_TwoCameras_one_core)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

}  // namespace

int main(int argc, char** argv) {
  const Frames& F = frames();
  dv::FrameProcessor proc(F.K, F.layout, dv::PipelineParams{});
  for (std::size_t i = 0; i < kNumFrames; ++i) {
    dv::VisionResult r;
    proc.process(F.frames[i], r);
    if (!r.planes[0].valid || r.planes[0].num_votes < 3) {
      std::fprintf(stderr, "bench_vision: setup check failed: frame %zu gives no valid plane (%d votes)\n", i,
                   r.planes[0].num_votes);
      return 1;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

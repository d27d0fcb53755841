#pragma once
/// @file The simulated wrist cameras of a lockstep scenario (locate, pick, the whole scenario) and
/// the vision pipeline thread of each. Start-up only.

#include <dualarm/control/camera.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/vision/pipeline.hpp>

#include <array>
#include <cstdint>
#include <memory>

namespace dualarm::sim {

struct WristCameras {
  std::array<std::unique_ptr<hostsim::SimulatedCamera>, control::kNumArms> cameras;
  /// One pipeline thread per camera (not started); null without pipelines (ground-truth vision).
  std::array<std::unique_ptr<vision::CameraPipeline>, control::kNumArms> pipelines;
};

/// Camera a of the arm a renders `layout` with intrinsics K[a], `effects` and the noise seed
/// seed * 2 + a, at publish_hz * 1.01 (a frame period never longer than the publishing period:
/// one frame per published scene); its pipeline polls every 0.2 ms.
[[nodiscard]] WristCameras make_wrist_cameras(const std::array<control::CameraIntrinsics, control::kNumArms>& K,
                                              const control::TagLayout& layout, const hostsim::CameraEffects& effects,
                                              std::uint64_t seed, double publish_hz, bool with_pipelines);

}  // namespace dualarm::sim

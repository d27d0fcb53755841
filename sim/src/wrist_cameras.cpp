#include <dualarm/sim/wrist_cameras.hpp>

namespace dualarm::sim {

WristCameras make_wrist_cameras(const std::array<control::CameraIntrinsics, control::kNumArms>& K,
                                const control::TagLayout& layout, const hostsim::CameraEffects& effects,
                                std::uint64_t seed, double publish_hz, bool with_pipelines) {
  WristCameras w;
  for (control::Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    w.cameras[a] = std::make_unique<hostsim::SimulatedCamera>(K[a], layout, effects, seed * 2 + a, publish_hz * 1.01);
    if (!with_pipelines) continue;
    vision::PipelineParams pp;
    pp.arm = arm;
    pp.idle_sleep_ns = 200'000;
    w.pipelines[a] = std::make_unique<vision::CameraPipeline>(*w.cameras[a], layout, pp);
  }
  return w;
}

}  // namespace dualarm::sim

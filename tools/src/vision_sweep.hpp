#pragma once
// `dualarm vision --sweep`: the synthetic accuracy sweep of docs/vision.md.
#include <string>

namespace dualarm::tools {

struct VisionSweepArgs {
  int trials = 8;  ///< random views per (distance, tilt, noise) cell
  unsigned seed = 1;
  float decimate = 2.0F;
  std::string object = "cardboard_box";
  bool json = false;
};

/// Renders, detects and estimates over distance 0.3-1.0 m, tilt 0-60 deg and three noise levels;
/// prints the table (markdown, or JSON). @return 0.
int run_vision_sweep(const VisionSweepArgs& args);

}  // namespace dualarm::tools

#pragma once
/// @file Image files (start-up and tools only; allocates and throws).

#include <dualarm/control/camera.hpp>

#include <string>

namespace dualarm::vision {

/// Reads an image file (any format OpenCV decodes: PNG, JPEG, PGM, ...) as 8-bit grayscale; for a
/// JPEG the luma as coded. t_ns = 0, sequence = 0.
/// @throws std::runtime_error "<path>: cannot read image (<reason>)".
[[nodiscard]] control::GrayFrame load_gray_image(const std::string& path);

/// Writes `frame` (PNG or PGM by extension). @throws std::runtime_error on failure.
void save_gray_image(const std::string& path, const control::GrayFrame& frame);

}  // namespace dualarm::vision

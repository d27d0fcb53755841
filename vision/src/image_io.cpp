#include <dualarm/vision/image_io.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace dualarm::vision {

control::GrayFrame load_gray_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + ": cannot read image (no such file)");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot read image (" + e.what() + ")");
  }
  if (m.empty() || m.type() != CV_8UC1)
    throw std::runtime_error(path + ": cannot read image (not a format OpenCV decodes, or corrupt)");
  control::GrayFrame f;
  f.allocate(m.cols, m.rows);
  for (int r = 0; r < m.rows; ++r) std::memcpy(f.row(r), m.ptr<std::uint8_t>(r), static_cast<std::size_t>(m.cols));
  return f;
}

void save_gray_image(const std::string& path, const control::GrayFrame& frame) {
  const cv::Mat m(frame.height, frame.width, CV_8UC1, const_cast<std::uint8_t*>(frame.pixels.data()),
                  static_cast<std::size_t>(frame.stride));
  bool ok = false;
  try {
    ok = cv::imwrite(path, m);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write image (" + e.what() + ")");
  }
  if (!ok) throw std::runtime_error(path + ": cannot write image");
}

}  // namespace dualarm::vision

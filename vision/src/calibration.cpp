#include <dualarm/vision/calibration.hpp>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace dualarm::vision {
namespace {

[[noreturn]] void fail(const std::string& file, const std::string& field, const std::string& why) {
  throw std::runtime_error(file + ": " + (field.empty() ? "" : field + ": ") + why);
}

// Fills K from a 3x3 row-major camera matrix and a distortion vector; checks everything.
control::CameraIntrinsics make_intrinsics(const std::string& file, int width, int height, const std::vector<double>& k,
                                          const std::vector<double>& d) {
  if (width <= 0) fail(file, "image_width", "must be > 0");
  if (height <= 0) fail(file, "image_height", "must be > 0");
  if (k.size() != 9) fail(file, "camera_matrix", "must be 3x3 (9 numbers), got " + std::to_string(k.size()));
  for (double v : k)
    if (!std::isfinite(v)) fail(file, "camera_matrix", "non-finite number");
  if (!(k[0] > 0.0) || !(k[4] > 0.0)) fail(file, "camera_matrix", "fx and fy must be > 0");
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0)
    fail(file, "camera_matrix", "must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  if (d.size() != 4 && d.size() != 5)
    fail(file, "distortion_coefficients",
         "must have 4 or 5 numbers (k1 k2 p1 p2 [k3]), got " + std::to_string(d.size()));
  for (double v : d)
    if (!std::isfinite(v)) fail(file, "distortion_coefficients", "non-finite number");
  control::CameraIntrinsics K;
  K.width_px = width;
  K.height_px = height;
  K.fx_px = k[0];
  K.cx_px = k[2];
  K.fy_px = k[4];
  K.cy_px = k[5];
  K.distortion = {};
  for (std::size_t i = 0; i < d.size(); ++i) K.distortion[i] = d[i];
  return K;
}

std::vector<double> mat_values(const cv::Mat& m) {
  cv::Mat m64;
  m.convertTo(m64, CV_64F);
  std::vector<double> v;
  for (int r = 0; r < m64.rows; ++r)
    for (int c = 0; c < m64.cols; ++c) v.push_back(m64.at<double>(r, c));
  return v;
}

control::CameraIntrinsics load_opencv(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) fail(path, "", "cannot open as OpenCV FileStorage");
  } catch (const cv::Exception& e) {
    fail(path, "", std::string("not valid OpenCV FileStorage YAML (") + e.what() + ")");
  }
  auto need = [&](const char* key) {
    const cv::FileNode n = fs[key];
    if (n.empty()) fail(path, key, "missing");
    return n;
  };
  const cv::FileNode nw = need("image_width");
  const cv::FileNode nh = need("image_height");
  if (!nw.isInt()) fail(path, "image_width", "must be an integer");
  if (!nh.isInt()) fail(path, "image_height", "must be an integer");
  cv::Mat k;
  cv::Mat d;
  try {
    need("camera_matrix") >> k;
    need("distortion_coefficients") >> d;
  } catch (const cv::Exception& e) {
    fail(path, "camera_matrix", std::string("not an opencv-matrix (") + e.what() + ")");
  }
  if (k.empty()) fail(path, "camera_matrix", "not an opencv-matrix");
  if (k.rows != 3 || k.cols != 3) fail(path, "camera_matrix", "must be 3x3");
  if (d.rows != 1 && d.cols != 1) fail(path, "distortion_coefficients", "must be a row or column vector");
  return make_intrinsics(path, static_cast<int>(nw), static_cast<int>(nh), mat_values(k), mat_values(d));
}

std::vector<double> ros_matrix(const std::string& path, const YAML::Node& root, const char* key, int rows, int cols_min,
                               int cols_max) {
  const YAML::Node n = root[key];
  if (!n) fail(path, key, "missing");
  if (!n.IsMap() || !n["rows"] || !n["cols"] || !n["data"] || !n["data"].IsSequence())
    fail(path, key, "must be a map {rows, cols, data: [...]}");
  const int r = n["rows"].as<int>();
  const int c = n["cols"].as<int>();
  if (key == std::string("distortion_coefficients")) {
    if (!((r == 1 && c >= cols_min && c <= cols_max) || (c == 1 && r >= cols_min && r <= cols_max)))
      fail(path, key, "must be 1x4 or 1x5");
  } else if (r != rows || c != cols_max) {
    fail(path, key, "must be " + std::to_string(rows) + "x" + std::to_string(cols_max));
  }
  std::vector<double> v;
  for (const auto& x : n["data"]) v.push_back(x.as<double>());
  if (static_cast<int>(v.size()) != r * c)
    fail(path, std::string(key) + ".data",
         "has " + std::to_string(v.size()) + " numbers, rows x cols = " + std::to_string(r * c));
  return v;
}

control::CameraIntrinsics load_ros(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, "", std::string("not valid YAML (") + e.what() + ")");
  }
  if (!root.IsMap()) fail(path, "", "not a calibration file (expected a map)");
  try {
    if (!root["image_width"]) fail(path, "image_width", "missing");
    if (!root["image_height"]) fail(path, "image_height", "missing");
    if (root["distortion_model"]) {
      const auto model = root["distortion_model"].as<std::string>();
      if (model != "plumb_bob" && model != "rational_polynomial")
        fail(path, "distortion_model", "'" + model + "' is not supported (plumb_bob)");
    }
    const std::vector<double> k = ros_matrix(path, root, "camera_matrix", 3, 3, 3);
    const std::vector<double> d = ros_matrix(path, root, "distortion_coefficients", 1, 4, 5);
    return make_intrinsics(path, root["image_width"].as<int>(), root["image_height"].as<int>(), k, d);
  } catch (const YAML::Exception& e) {
    fail(path, "", std::string("bad value (") + e.what() + ")");
  }
}

}  // namespace

control::CameraIntrinsics load_calibration_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "", "cannot open");
  std::string first;
  std::getline(in, first);
  if (first.rfind("%YAML:1.0", 0) == 0 || first.rfind("%YAML 1.0", 0) == 0) return load_opencv(path);
  return load_ros(path);
}

void save_calibration_opencv(const std::string& path, const control::CameraIntrinsics& K) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!fs.isOpened()) fail(path, "", "cannot write");
  fs << "image_width" << K.width_px << "image_height" << K.height_px;
  const cv::Mat k = (cv::Mat_<double>(3, 3) << K.fx_px, 0.0, K.cx_px, 0.0, K.fy_px, K.cy_px, 0.0, 0.0, 1.0);
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(0, i) = K.distortion[static_cast<std::size_t>(i)];
  fs << "camera_matrix" << k << "distortion_coefficients" << d;
}

}  // namespace dualarm::vision

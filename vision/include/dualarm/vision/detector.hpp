#pragma once
/// @file AprilTag detection: a RAII wrapper of one libapriltag detector with its own family
/// instance (libapriltag keeps per-family decoding tables in the family, so a family must not be
/// shared between detectors), the conversion of corners to dualarm's pixel convention and the
/// rejection of weak detections.
///
/// Pixel convention (control/camera.hpp): pixel centres at integers. libapriltag puts them at
/// +0.5, so every corner it reports is shifted by (-0.5, -0.5) here. Corner order is libapriltag's:
/// k = 0..3 are the bottom-left, bottom-right, top-right and top-left corners of the upright tag,
/// i.e. the tag-frame points s/2 (-1,-1), (1,-1), (1,1), (-1,1) of control/tag_layout.hpp.
///
/// Not real-time: detection allocates (inside libapriltag). One TagDetector per thread.

#include <dualarm/control/camera.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dualarm::vision {

/// A non-owning view of an 8-bit grayscale image.
struct ImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int stride = 0;  ///< bytes per row

  ImageView() = default;
  ImageView(const std::uint8_t* d, int w, int h, int s) : data(d), width(w), height(h), stride(s) {}
  explicit ImageView(const control::GrayFrame& f)
      : data(f.pixels.data()), width(f.width), height(f.height), stride(f.stride) {}
};

/// libapriltag's parameters (apriltag.h documents each) and the family.
struct DetectorParams {
  std::string family = "tag36h11";  ///< tag36h11, tag25h9, tag16h5, tagStandard41h12, ...
  int max_bits_corrected = 2;       ///< bits the decoder may correct (libapriltag allows <= 3)
  float quad_decimate = 2.0F;       ///< quad search on a 1/D image (1 = full resolution)
  float quad_sigma = 0.0F;          ///< Gaussian blur before segmentation [px]
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int nthreads = 1;  ///< libapriltag's internal worker threads
};

/// Which detections count as good enough for pose estimation.
struct RejectionParams {
  float min_decision_margin = 30.0F;  ///< below: kWeakDecode
  int max_hamming = 1;                ///< corrected bits above: kHamming
  double border_margin_px = 3.0;      ///< a corner closer to the image edge: kAtBorder (cut tag)
};

enum class RejectReason : std::uint8_t {
  kNone = 0,
  kWeakDecode,  ///< decision margin below the minimum
  kHamming,     ///< too many corrected bits
  kAtBorder,    ///< a corner within border_margin_px of the image edge: the tag may be cut
};

constexpr const char* to_string(RejectReason r) noexcept {
  switch (r) {
    case RejectReason::kNone: return "none";
    case RejectReason::kWeakDecode: return "weak_decode";
    case RejectReason::kHamming: return "hamming";
    case RejectReason::kAtBorder: return "at_border";
  }
  return "unknown";
}

/// One detected tag, corners in dualarm's pixel convention.
struct TagDetection {
  int id = -1;
  int hamming = 0;                              ///< bits corrected
  float decision_margin = 0.0F;                 ///< libapriltag's decode quality (mean |bit - threshold|)
  std::array<Eigen::Vector2d, 4> corners_px{};  ///< order in the file comment [px]
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  RejectReason reject = RejectReason::kNone;

  [[nodiscard]] bool accepted() const noexcept { return reject == RejectReason::kNone; }
};

/// Marks weak or cut detections (sets `reject`) for an image of width x height.
/// @note Real-time safe.
void apply_rejection(const RejectionParams& params, int width, int height, TagDetection& det) noexcept;

/// One libapriltag detector and one family instance. Not copyable, not shared between threads.
class TagDetector {
 public:
  /// @throws std::invalid_argument for an unknown family or out-of-range parameters.
  explicit TagDetector(const DetectorParams& params = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  /// Detects every tag in `image` into `out` (cleared first; reuses its capacity). Rejection is
  /// not applied here. @pre image.data valid, width, height >= 16.
  void detect(const ImageView& image, std::vector<TagDetection>& out);

  /// As detect(), then apply_rejection() on each.
  void detect(const ImageView& image, const RejectionParams& rejection, std::vector<TagDetection>& out);

  /// The bare libapriltag call on `image`, its detections freed and only their number returned
  /// (the anchor of the benchmark).
  int detect_bare(const ImageView& image);

  [[nodiscard]] const DetectorParams& params() const noexcept { return params_; }
  /// The family's tag count and name (e.g. 587, "tag36h11").
  [[nodiscard]] int family_size() const noexcept;

 private:
  struct Impl;
  DetectorParams params_;
  std::unique_ptr<Impl> impl_;
};

/// Names accepted by DetectorParams::family.
[[nodiscard]] const std::vector<std::string>& known_families();

}  // namespace dualarm::vision

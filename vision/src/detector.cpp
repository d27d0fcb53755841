// libapriltag behind a RAII wrapper. libapriltag's headers are C: their macros and implicit casts
// stay in this file (included as SYSTEM headers, so they do not trip the project's warnings).
#include <dualarm/vision/detector.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}

#include <stdexcept>

namespace dualarm::vision {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr std::array<FamilyEntry, 9> kFamilies{{
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
}};

// libapriltag's zarray accessors, wrapped so the C idioms stay here.
int detection_count(const zarray_t* detections) { return zarray_size(detections); }
const apriltag_detection_t* detection_at(const zarray_t* detections, int i) {
  apriltag_detection_t* det = nullptr;
  zarray_get(detections, i, &det);
  return det;
}

image_u8_t as_apriltag_image(const ImageView& image) {
  // libapriltag takes a non-const buffer but only reads the input image.
  return image_u8_t{image.width, image.height, image.stride, const_cast<std::uint8_t*>(image.data)};
}

}  // namespace

struct TagDetector::Impl {
  const FamilyEntry* entry = nullptr;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
};

const std::vector<std::string>& known_families() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& f : kFamilies) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

TagDetector::TagDetector(const DetectorParams& params) : params_(params) {
  const FamilyEntry* entry = nullptr;
  for (const auto& f : kFamilies)
    if (params.family == f.name) entry = &f;
  if (entry == nullptr) throw std::invalid_argument("unknown tag family '" + params.family + "'");
  if (params.max_bits_corrected < 0 || params.max_bits_corrected > 3)
    throw std::invalid_argument("max_bits_corrected must be in [0, 3]");
  if (!(params.quad_decimate >= 1.0F)) throw std::invalid_argument("quad_decimate must be >= 1");
  if (!(params.quad_sigma >= 0.0F)) throw std::invalid_argument("quad_sigma must be >= 0");
  if (params.nthreads < 1) throw std::invalid_argument("nthreads must be >= 1");
  impl_ = std::make_unique<Impl>();
  impl_->entry = entry;
  impl_->family = entry->create();
  impl_->detector = apriltag_detector_create();
  if (impl_->family == nullptr || impl_->detector == nullptr) {
    if (impl_->detector != nullptr) apriltag_detector_destroy(impl_->detector);
    if (impl_->family != nullptr) entry->destroy(impl_->family);
    throw std::runtime_error("libapriltag: could not create the detector");
  }
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, params.max_bits_corrected);
  impl_->detector->quad_decimate = params.quad_decimate;
  impl_->detector->quad_sigma = params.quad_sigma;
  impl_->detector->refine_edges = params.refine_edges;
  impl_->detector->decode_sharpening = params.decode_sharpening;
  impl_->detector->nthreads = params.nthreads;
  impl_->detector->debug = false;
}

TagDetector::~TagDetector() {
  if (impl_ == nullptr) return;
  apriltag_detector_destroy(impl_->detector);
  impl_->entry->destroy(impl_->family);
}

int TagDetector::family_size() const noexcept { return static_cast<int>(impl_->family->ncodes); }

void TagDetector::detect(const ImageView& image, std::vector<TagDetection>& out) {
  out.clear();
  image_u8_t im = as_apriltag_image(image);
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &im);
  const int n = detection_count(detections);
  for (int i = 0; i < n; ++i) {
    const apriltag_detection_t* d = detection_at(detections, i);
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    // libapriltag: pixel centres at +0.5; dualarm (OpenCV): at integers.
    for (std::size_t k = 0; k < 4; ++k) t.corners_px[k] = {d->p[k][0] - 0.5, d->p[k][1] - 0.5};
    t.center_px = {d->c[0] - 0.5, d->c[1] - 0.5};
    out.push_back(t);
  }
  apriltag_detections_destroy(detections);
}

void TagDetector::detect(const ImageView& image, const RejectionParams& rejection, std::vector<TagDetection>& out) {
  detect(image, out);
  for (auto& d : out) apply_rejection(rejection, image.width, image.height, d);
}

int TagDetector::detect_bare(const ImageView& image) {
  image_u8_t im = as_apriltag_image(image);
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &im);
  const int n = detection_count(detections);
  apriltag_detections_destroy(detections);
  return n;
}

void apply_rejection(const RejectionParams& params, int width, int height, TagDetection& det) noexcept {
  det.reject = RejectReason::kNone;
  // The image spans [-0.5, W - 0.5]; a corner this close to an edge may belong to a cut tag.
  const double lo = -0.5 + params.border_margin_px;
  const double hi_u = static_cast<double>(width) - 0.5 - params.border_margin_px;
  const double hi_v = static_cast<double>(height) - 0.5 - params.border_margin_px;
  for (const auto& c : det.corners_px) {
    if (!(c.x() >= lo && c.x() <= hi_u && c.y() >= lo && c.y() <= hi_v)) {
      det.reject = RejectReason::kAtBorder;
      return;
    }
  }
  if (det.hamming > params.max_hamming) {
    det.reject = RejectReason::kHamming;
    return;
  }
  if (det.decision_margin < params.min_decision_margin) det.reject = RejectReason::kWeakDecode;
}

}  // namespace dualarm::vision

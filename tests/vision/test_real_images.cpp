// Real images: the AprilTag project's own test photographs and the corners its detector reports
// (tests/data/apriltag/SOURCE.md). With the detector set as in the project's test every expected
// detection must be found, with the same id and every corner within 0.5 px.
#include <dualarm/vision/detector.hpp>
#include <dualarm/vision/image_io.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace dualarm::vision {
namespace {

struct Expected {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners_px{};  // converted to dualarm's convention
};

std::vector<Expected> read_expected(const std::string& path) {
  std::ifstream in(path);
  std::vector<Expected> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    Expected e;
    double x[4];
    double y[4];
    const int n = std::sscanf(line.c_str(), "%d, (%lf %lf), (%lf %lf), (%lf %lf), (%lf %lf)", &e.id, &x[0], &y[0],
                              &x[1], &y[1], &x[2], &y[2], &x[3], &y[3]);
    if (n != 9) {
      ADD_FAILURE() << path << ": bad line '" << line << "'";
      continue;
    }
    // The file is in libapriltag's convention (pixel centres at +0.5); ours has them at integers.
    for (std::size_t k = 0; k < 4; ++k) e.corners_px[k] = {x[k] - 0.5, y[k] - 0.5};
    out.push_back(e);
  }
  return out;
}

struct RealImageStats {
  int num_expected = 0;
  int num_found = 0;
  int num_corners = 0;
  int num_corners_within_half_px = 0;
  double worst_px = 0.0;              // the worst matched tag's largest corner distance
  double worst_non_grazing_px = 0.0;  // the same over tags whose smallest interior angle is >= 30 deg
};

// Detects the three test photographs with `params` and matches every expected tag (same id,
// nearest corners, corner k to corner k).
RealImageStats match_real_images(const DetectorParams& params) {
  RealImageStats s;
  for (const char* name : {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c", "34139872896_defdb2f8d9_c"}) {
    const std::string base = std::string(DUALARM_SOURCE_DIR) + "/tests/data/apriltag/" + name;
    const control::GrayFrame image = load_gray_image(base + ".jpg");
    const std::vector<Expected> expected = read_expected(base + ".txt");
    EXPECT_FALSE(expected.empty()) << name;

    TagDetector detector(params);
    std::vector<TagDetection> found;
    detector.detect(ImageView(image), found);

    for (const auto& e : expected) {
      ++s.num_expected;
      double best = std::numeric_limits<double>::infinity();
      const TagDetection* match = nullptr;
      for (const auto& f : found) {
        if (f.id != e.id) continue;
        double d = 0.0;
        for (std::size_t k = 0; k < 4; ++k) d = std::max(d, (f.corners_px[k] - e.corners_px[k]).norm());
        if (d < best) {
          best = d;
          match = &f;
        }
      }
      if (match == nullptr || best > 5.0) {
        std::printf("  %s: expected tag %d at (%.1f, %.1f) not found\n", name, e.id, e.corners_px[0].x(),
                    e.corners_px[0].y());
        continue;
      }
      ++s.num_found;
      // Smallest interior angle of the expected quad: below 30 deg the tag is seen at a grazing angle.
      double min_angle_deg = 180.0;
      for (std::size_t k = 0; k < 4; ++k) {
        const Eigen::Vector2d a = e.corners_px[(k + 3) % 4] - e.corners_px[k];
        const Eigen::Vector2d b = e.corners_px[(k + 1) % 4] - e.corners_px[k];
        min_angle_deg = std::min(min_angle_deg, std::acos(a.normalized().dot(b.normalized())) * 180.0 / M_PI);
        ++s.num_corners;
        if ((match->corners_px[k] - e.corners_px[k]).norm() <= 0.5) ++s.num_corners_within_half_px;
      }
      s.worst_px = std::max(s.worst_px, best);
      if (min_angle_deg >= 30.0) s.worst_non_grazing_px = std::max(s.worst_non_grazing_px, best);
    }
  }
  std::printf(
      "  found %d of %d expected tags; %d of %d corners within 0.5 px; worst tag %.3f px, worst with "
      "angles >= 30 deg %.3f px\n",
      s.num_found, s.num_expected, s.num_corners_within_half_px, s.num_corners, s.worst_px, s.worst_non_grazing_px);
  return s;
}

// The expected corners are what the AprilTag project's own test (test/test_detection.c) gets with
// its detector at full resolution and edge refinement off (quad_decimate = 1, refine_edges = false,
// the other parameters at libapriltag's defaults). With the same settings through our wrapper
// every expected tag is found with every corner within 0.5 px (measured: the worst 0.14 px).
TEST(RealImages, AprilTagProjectImagesMatchTheExpectedCorners) {
  DetectorParams p;
  p.quad_decimate = 1.0F;
  p.refine_edges = false;
  const RealImageStats s = match_real_images(p);
  EXPECT_EQ(s.num_found, s.num_expected);
  EXPECT_EQ(s.num_corners_within_half_px, s.num_corners);
  EXPECT_EQ(s.num_expected, 47);
}

// dualarm's own default has edge refinement on: it moves the corners off the project's unrefined
// quad fit (no ground truth says which is closer to the true corner). Measured at full resolution:
// 46 of the 47 tags (the 47th decodes only from the unrefined quad), 78 % of the corners within
// 0.5 px of the unrefined ones, every tag within 0.82 px except one seen at a grazing angle (a
// 20 deg rhombus, 2.35 px). The bounds hold that with a small margin.
TEST(RealImages, EdgeRefinementStaysNearTheUnrefinedCorners) {
  DetectorParams p;
  p.quad_decimate = 1.0F;
  ASSERT_TRUE(p.refine_edges);
  const RealImageStats s = match_real_images(p);
  EXPECT_GE(s.num_found, 45);
  EXPECT_GE(static_cast<double>(s.num_corners_within_half_px) / s.num_corners, 0.75);
  EXPECT_LE(s.worst_non_grazing_px, 1.0);
}

TEST(ImageIo, UnreadableFileGivesAClearError) {
  try {
    (void)load_gray_image("/nonexistent/dir/none.png");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read image"), std::string::npos) << e.what();
  }
  // A file that exists but is not an image.
  const std::string not_image = std::string(DUALARM_SOURCE_DIR) + "/tests/data/apriltag/SOURCE.md";
  EXPECT_THROW((void)load_gray_image(not_image), std::runtime_error);
}

TEST(Detector, UnknownFamilyAndBadParametersThrow) {
  DetectorParams p;
  p.family = "tag99h99";
  EXPECT_THROW(TagDetector{p}, std::invalid_argument);
  p = DetectorParams{};
  p.quad_decimate = 0.5F;
  EXPECT_THROW(TagDetector{p}, std::invalid_argument);
  p = DetectorParams{};
  p.max_bits_corrected = 4;
  EXPECT_THROW(TagDetector{p}, std::invalid_argument);
}

TEST(Detector, EveryKnownFamilyConstructs) {
  for (const auto& name : known_families()) {
    DetectorParams p;
    p.family = name;
    p.max_bits_corrected = 0;  // the big families' decoding tables for 2 bits take seconds
    TagDetector d(p);
    EXPECT_GT(d.family_size(), 0) << name;
  }
}

}  // namespace
}  // namespace dualarm::vision

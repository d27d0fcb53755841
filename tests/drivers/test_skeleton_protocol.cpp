// The skeleton stream codec (docs/skeleton-stream.md): hand-built byte vectors, one test per
// decode error code, round trips in every joint set, and the layout tables to and from the
// canonical set (direct and derived joints).
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace dualarm::drivers {
namespace {

using control::SkeletonFrame;
using control::SkeletonJoint;
using control::Vector3d;

constexpr std::array<SkeletonJointSet, 5> kSets = {SkeletonJointSet::kCanonical, SkeletonJointSet::kKinectV2,
                                                   SkeletonJointSet::kAzureKinect, SkeletonJointSet::kMediaPipePose,
                                                   SkeletonJointSet::kOpenNiNite};

void put16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putf(std::vector<std::uint8_t>& b, float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, 4);
  put32(b, u);
}
void seal(std::vector<std::uint8_t>& b) { put32(b, crc32_iso_hdlc(b)); }

// A canonical datagram written byte by byte from the spec, independent of the encoder.
std::vector<std::uint8_t> hand_built(float x0 = 0.25F, float c0 = 0.75F) {
  std::vector<std::uint8_t> b;
  b.reserve(kSkeletonMaxDatagramSize);
  for (const char c : {'D', 'A', 'S', 'K'}) b.push_back(static_cast<std::uint8_t>(c));
  put16(b, 1);   // version
  put16(b, 0);   // canonical
  put16(b, 16);  // joints
  put16(b, 0);   // flags
  put32(b, 0x01020304U);
  put32(b, 7);                               // body
  put64(b, static_cast<std::uint64_t>(-5));  // capture_ns = -5 (any i64)
  put64(b, 123456789ULL);
  for (int j = 0; j < 16; ++j) {
    putf(b, j == 0 ? x0 : static_cast<float>(j));
    putf(b, -static_cast<float>(j));
    putf(b, 2.5F);
    putf(b, j == 0 ? c0 : 1.0F);
  }
  seal(b);
  return b;
}

TEST(SkeletonProtocol, HandBuiltDatagramDecodes) {
  const std::vector<std::uint8_t> b = hand_built();
  ASSERT_EQ(b.size(), 296U);
  ASSERT_EQ(b.size(), skeleton_datagram_size(16));
  SkeletonDatagram d;
  ASSERT_EQ(decode_skeleton(b, d), SkeletonStatus::kOk);
  EXPECT_EQ(d.joint_set, SkeletonJointSet::kCanonical);
  EXPECT_EQ(d.joint_count, 16);
  EXPECT_EQ(d.sequence, 0x01020304U);
  EXPECT_EQ(d.body_id, 7U);
  EXPECT_EQ(d.capture_ns, -5);
  EXPECT_EQ(d.send_ns, 123456789);
  EXPECT_EQ(d.joints[0].x, 0.25F);
  EXPECT_EQ(d.joints[0].confidence, 0.75F);
  EXPECT_EQ(d.joints[15].x, 15.0F);
  EXPECT_EQ(d.joints[15].y, -15.0F);
  EXPECT_EQ(d.joints[15].z, 2.5F);
  // The encoder writes exactly the same bytes.
  std::array<std::uint8_t, kSkeletonMaxDatagramSize> out{};
  std::size_t n = 0;
  ASSERT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kOk);
  ASSERT_EQ(n, b.size());
  EXPECT_TRUE(std::equal(b.begin(), b.end(), out.begin()));
  // The magic is "DASK" on the wire.
  EXPECT_EQ(std::memcmp(out.data(), "DASK", 4), 0);
}

TEST(SkeletonProtocol, EveryDecodeErrorHasItsCode) {
  SkeletonDatagram d;
  const std::vector<std::uint8_t> good = hand_built();
  auto decode = [&d](const std::vector<std::uint8_t>& b) { return decode_skeleton(b, d); };

  EXPECT_EQ(decode(std::vector<std::uint8_t>(good.begin(), good.begin() + 35)), SkeletonStatus::kTooShort);
  EXPECT_EQ(decode({}), SkeletonStatus::kTooShort);

  auto bad_magic = good;
  bad_magic[3] = 'X';
  EXPECT_EQ(decode(bad_magic), SkeletonStatus::kBadMagic);

  auto resealed = [](std::vector<std::uint8_t> b, std::size_t at, std::uint8_t v) {
    b[at] = v;
    if (b.size() >= 4) b.erase(b.end() - 4, b.end());  // drop the old CRC (the guard keeps GCC's range analysis quiet)
    seal(b);
    return b;
  };
  EXPECT_EQ(decode(resealed(good, 4, 2)), SkeletonStatus::kBadVersion);
  EXPECT_EQ(decode(resealed(good, 6, 5)), SkeletonStatus::kUnknownJointSet);
  EXPECT_EQ(decode(resealed(good, 6, 1)), SkeletonStatus::kCountMismatch);  // kinect_v2 with 16 joints
  EXPECT_EQ(decode(resealed(good, 8, 17)), SkeletonStatus::kCountMismatch);

  auto longer = good;
  longer.push_back(0);
  EXPECT_EQ(decode(longer), SkeletonStatus::kSizeMismatch);
  EXPECT_EQ(decode(std::vector<std::uint8_t>(good.begin(), good.end() - 1)), SkeletonStatus::kSizeMismatch);

  auto flipped = good;
  flipped[100] ^= 0x01;
  EXPECT_EQ(decode(flipped), SkeletonStatus::kBadChecksum);
  auto crc_flipped = good;
  crc_flipped.back() ^= 0x80;
  EXPECT_EQ(decode(crc_flipped), SkeletonStatus::kBadChecksum);

  EXPECT_EQ(decode(resealed(good, 10, 1)), SkeletonStatus::kReservedFlags);
  EXPECT_EQ(decode(hand_built(std::numeric_limits<float>::quiet_NaN())), SkeletonStatus::kNonFinite);
  EXPECT_EQ(decode(hand_built(std::numeric_limits<float>::infinity())), SkeletonStatus::kNonFinite);
  EXPECT_EQ(decode(hand_built(0.0F, std::numeric_limits<float>::quiet_NaN())), SkeletonStatus::kNonFinite);
  EXPECT_EQ(decode(hand_built(0.0F, 1.01F)), SkeletonStatus::kBadConfidence);
  EXPECT_EQ(decode(hand_built(0.0F, -0.01F)), SkeletonStatus::kBadConfidence);
  EXPECT_EQ(decode(hand_built(0.0F, 1.0F)), SkeletonStatus::kOk);
  EXPECT_EQ(decode(hand_built(0.0F, 0.0F)), SkeletonStatus::kOk);

  // `out` is untouched by a failed decode.
  SkeletonDatagram keep;
  keep.sequence = 99;
  EXPECT_EQ(decode_skeleton(flipped, keep), SkeletonStatus::kBadChecksum);
  EXPECT_EQ(keep.sequence, 99U);
  // Every code has a distinct name.
  for (int a = 0; a < kNumSkeletonStatus; ++a)
    for (int b = a + 1; b < kNumSkeletonStatus; ++b)
      EXPECT_STRNE(to_string(static_cast<SkeletonStatus>(a)), to_string(static_cast<SkeletonStatus>(b)));
}

TEST(SkeletonProtocol, EncodeRejectsInvalidContent) {
  std::array<std::uint8_t, kSkeletonMaxDatagramSize> out{};
  std::size_t n = 7;
  SkeletonDatagram d;
  d.joint_count = 15;
  EXPECT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kCountMismatch);
  EXPECT_EQ(n, 0U);
  d.joint_count = 16;
  d.joints[3].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kNonFinite);
  d.joints[3].y = 0.0F;
  d.joints[3].confidence = 2.0F;
  EXPECT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kBadConfidence);
  d.joints[3].confidence = 1.0F;
  d.flags = 4;
  EXPECT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kReservedFlags);
  d.flags = 0;
  d.joint_set = static_cast<SkeletonJointSet>(9);
  EXPECT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kUnknownJointSet);
  d.joint_set = SkeletonJointSet::kCanonical;
  std::array<std::uint8_t, 100> small{};
  EXPECT_EQ(encode_skeleton(d, small, n), SkeletonStatus::kTooShort);
  EXPECT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kOk);
  EXPECT_EQ(n, 296U);
}

TEST(SkeletonProtocol, RoundTripInEveryJointSet) {
  for (const SkeletonJointSet set : kSets) {
    SCOPED_TRACE(to_string(set));
    SkeletonDatagram d;
    d.joint_set = set;
    d.joint_count = static_cast<std::uint16_t>(skeleton_joint_count(set));
    d.sequence = 0xFFFFFFFFU;
    d.body_id = 3;
    d.capture_ns = 1'000'000'007;
    d.send_ns = 1'040'000'011;
    for (std::size_t i = 0; i < d.joint_count; ++i)
      d.joints[i] = {0.1F * static_cast<float>(i), -0.5F, 2.0F + 0.01F * static_cast<float>(i),
                     static_cast<float>(i % 5) / 4.0F};
    std::array<std::uint8_t, kSkeletonMaxDatagramSize> out{};
    std::size_t n = 0;
    ASSERT_EQ(encode_skeleton(d, out, n), SkeletonStatus::kOk);
    EXPECT_EQ(n, 40U + 16U * d.joint_count);
    SkeletonDatagram e;
    ASSERT_EQ(decode_skeleton(std::span<const std::uint8_t>(out.data(), n), e), SkeletonStatus::kOk);
    EXPECT_EQ(e.joint_set, set);
    EXPECT_EQ(e.joint_count, d.joint_count);
    EXPECT_EQ(e.sequence, d.sequence);
    EXPECT_EQ(e.capture_ns, d.capture_ns);
    EXPECT_EQ(e.send_ns, d.send_ns);
    for (std::size_t i = 0; i < d.joint_count; ++i) {
      EXPECT_EQ(e.joints[i].x, d.joints[i].x);
      EXPECT_EQ(e.joints[i].z, d.joints[i].z);
      EXPECT_EQ(e.joints[i].confidence, d.joints[i].confidence);
    }
  }
  EXPECT_EQ(kSkeletonMaxDatagramSize, 568U);
}

// A plausible canonical frame with distinct joints (each on f32's grid, so mappings are exact).
SkeletonFrame canonical_frame() {
  SkeletonFrame f;
  for (int j = 0; j < control::kNumSkeletonJoints; ++j) {
    const double v = j;
    f.p_KJ_K[static_cast<std::size_t>(j)] = Vector3d(0.125 * v, 1.0 - 0.0625 * v, 2.0 + 0.25 * v);
    f.confidence[static_cast<std::size_t>(j)] = 1.0 - 0.03125 * v;
  }
  f.sequence = 11;
  f.body_id = 4;
  f.t_capture_ns = 777;
  return f;
}

TEST(SkeletonLayouts, TablesAreConsistentAndNamed) {
  for (const SkeletonJointSet set : kSets) {
    SCOPED_TRACE(to_string(set));
    const std::size_t n = skeleton_joint_count(set);
    for (const CanonicalSource& s : canonical_map(set)) {
      EXPECT_LT(s.a, n);
      EXPECT_LT(s.b, n);
    }
    for (std::size_t i = 0; i < n; ++i) EXPECT_FALSE(layout_joint_name(set, i).empty()) << i;
    EXPECT_TRUE(layout_joint_name(set, n).empty());
  }
  // Spot checks against the SDKs' enumerations (docs/skeleton-stream.md cites them).
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kKinectV2, 3), "Head");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kKinectV2, 20), "SpineShoulder");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kAzureKinect, 26), "K4ABT_JOINT_HEAD");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kAzureKinect, 8), "K4ABT_JOINT_HAND_LEFT");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kMediaPipePose, 19), "left_index");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kMediaPipePose, 32), "right_foot_index");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kOpenNiNite, 8), "JOINT_TORSO");
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kCanonical, 9), "hand_right");
  // The direct joints go to the layout joint of the same name.
  const CanonicalMap& k2 = canonical_map(SkeletonJointSet::kKinectV2);
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kKinectV2, k2[static_cast<std::size_t>(SkeletonJoint::kAnkleRight)].a),
            "AnkleRight");
  const CanonicalMap& az = canonical_map(SkeletonJointSet::kAzureKinect);
  EXPECT_EQ(layout_joint_name(SkeletonJointSet::kAzureKinect, az[static_cast<std::size_t>(SkeletonJoint::kKneeLeft)].a),
            "K4ABT_JOINT_KNEE_LEFT");
}

TEST(SkeletonLayouts, MediaPipeDerivedJoints) {
  // Landmarks at known positions: neck = shoulder midpoint, hand = mean of index and pinky with
  // the smaller confidence, head = mean of the ears.
  SkeletonDatagram d;
  d.joint_set = SkeletonJointSet::kMediaPipePose;
  d.joint_count = 33;
  for (std::size_t i = 0; i < 33; ++i) d.joints[i] = {100.0F + static_cast<float>(i), 0.0F, 0.0F, 0.9F};
  d.joints[7] = {-0.1F, 1.6F, 2.0F, 0.8F};      // left_ear
  d.joints[8] = {0.1F, 1.6F, 2.0F, 0.6F};       // right_ear
  d.joints[11] = {-0.2F, 1.4F, 2.0F, 1.0F};     // left_shoulder
  d.joints[12] = {0.2F, 1.5F, 2.5F, 0.5F};      // right_shoulder
  d.joints[17] = {-0.5F, 1.0F, 1.5F, 0.25F};    // left_pinky
  d.joints[19] = {-0.4F, 1.25F, 1.75F, 0.75F};  // left_index
  d.joints[27] = {-0.1F, 0.05F, 2.0F, 1.0F};    // left_ankle
  d.joints[31] = {-0.1F, 0.0F, 1.8F, 1.0F};     // left_foot_index (not used)
  SkeletonFrame f;
  ASSERT_TRUE(skeleton_to_canonical(d, f));
  const auto P = [&f](SkeletonJoint j) { return f.p(j); };
  const double eps = 1e-6;
  EXPECT_NEAR((P(SkeletonJoint::kNeck) - Vector3d(0.0, 1.45, 2.25)).norm(), 0.0, eps);
  EXPECT_DOUBLE_EQ(f.c(SkeletonJoint::kNeck), 0.5);
  EXPECT_NEAR((P(SkeletonJoint::kHead) - Vector3d(0.0, 1.6, 2.0)).norm(), 0.0, eps);
  EXPECT_NEAR(f.c(SkeletonJoint::kHead), 0.6, 1e-7);
  EXPECT_NEAR((P(SkeletonJoint::kHandLeft) - Vector3d(-0.45, 1.125, 1.625)).norm(), 0.0, eps);
  EXPECT_DOUBLE_EQ(f.c(SkeletonJoint::kHandLeft), 0.25);
  EXPECT_NEAR((P(SkeletonJoint::kShoulderRight) - Vector3d(0.2, 1.5, 2.5)).norm(), 0.0, eps);
  EXPECT_NEAR((P(SkeletonJoint::kAnkleLeft) - Vector3d(-0.1, 0.05, 2.0)).norm(), 0.0, eps);
  EXPECT_DOUBLE_EQ(P(SkeletonJoint::kWristRight).x(), 116.0);  // right_wrist = landmark 16
}

TEST(SkeletonLayouts, OpenNiWristIsTheHandAndKinectIsDirect) {
  SkeletonDatagram d;
  d.joint_set = SkeletonJointSet::kOpenNiNite;
  d.joint_count = 15;
  for (std::size_t i = 0; i < 15; ++i) d.joints[i] = {static_cast<float>(i), 0.0F, 2.0F, 1.0F};
  SkeletonFrame f;
  ASSERT_TRUE(skeleton_to_canonical(d, f));
  EXPECT_EQ(f.p(SkeletonJoint::kWristLeft), f.p(SkeletonJoint::kHandLeft));
  EXPECT_DOUBLE_EQ(f.p(SkeletonJoint::kHandLeft).x(), 6.0);     // JOINT_LEFT_HAND
  EXPECT_DOUBLE_EQ(f.p(SkeletonJoint::kWristRight).x(), 7.0);   // JOINT_RIGHT_HAND
  EXPECT_DOUBLE_EQ(f.p(SkeletonJoint::kAnkleRight).x(), 14.0);  // JOINT_RIGHT_FOOT
  EXPECT_DOUBLE_EQ(f.p(SkeletonJoint::kHipLeft).x(), 9.0);

  d.joint_set = SkeletonJointSet::kKinectV2;
  d.joint_count = 25;
  for (std::size_t i = 0; i < 25; ++i) d.joints[i] = {static_cast<float>(i), 0.0F, 2.0F, 1.0F};
  ASSERT_TRUE(skeleton_to_canonical(d, f));
  const std::array<int, 16> expected = {3, 2, 4, 8, 5, 9, 6, 10, 7, 11, 12, 16, 13, 17, 14, 18};
  for (std::size_t j = 0; j < 16; ++j) EXPECT_DOUBLE_EQ(f.p_KJ_K[j].x(), expected[j]) << j;

  d.joint_count = 16;  // a count that does not match the set
  EXPECT_FALSE(skeleton_to_canonical(d, f));
}

TEST(SkeletonLayouts, CanonicalThroughEveryLayoutAndBack) {
  const SkeletonFrame f = canonical_frame();
  for (const SkeletonJointSet set : kSets) {
    SCOPED_TRACE(to_string(set));
    SkeletonDatagram d;
    ASSERT_TRUE(canonical_to_skeleton(f, set, d));
    EXPECT_EQ(d.joint_count, skeleton_joint_count(set));
    EXPECT_EQ(d.sequence, 11U);
    EXPECT_EQ(d.capture_ns, 777);
    // Through the wire too.
    std::array<std::uint8_t, kSkeletonMaxDatagramSize> buf{};
    std::size_t n = 0;
    ASSERT_EQ(encode_skeleton(d, buf, n), SkeletonStatus::kOk);
    SkeletonDatagram e;
    ASSERT_EQ(decode_skeleton(std::span<const std::uint8_t>(buf.data(), n), e), SkeletonStatus::kOk);
    SkeletonFrame g;
    ASSERT_TRUE(skeleton_to_canonical(e, g));
    EXPECT_EQ(g.body_id, 4U);
    for (std::size_t j = 0; j < 16; ++j) {
      const auto joint = static_cast<SkeletonJoint>(j);
      Vector3d want = f.p_KJ_K[j];
      double want_c = f.confidence[j];
      if (joint == SkeletonJoint::kNeck && set == SkeletonJointSet::kMediaPipePose) {
        want = 0.5 * (f.p(SkeletonJoint::kShoulderLeft) + f.p(SkeletonJoint::kShoulderRight));  // documented
        want_c = std::min(f.c(SkeletonJoint::kShoulderLeft), f.c(SkeletonJoint::kShoulderRight));
      }
      if (set == SkeletonJointSet::kOpenNiNite &&
          (joint == SkeletonJoint::kWristLeft || joint == SkeletonJoint::kWristRight)) {
        want = f.p(joint == SkeletonJoint::kWristLeft ? SkeletonJoint::kHandLeft : SkeletonJoint::kHandRight);
        want_c = f.c(joint == SkeletonJoint::kWristLeft ? SkeletonJoint::kHandLeft : SkeletonJoint::kHandRight);
      }
      EXPECT_NEAR((g.p_KJ_K[j] - want).norm(), 0.0, 1e-6) << control::skeleton_joint_name(joint);
      EXPECT_NEAR(g.confidence[j], want_c, 1e-7) << control::skeleton_joint_name(joint);
    }
  }
}

}  // namespace
}  // namespace dualarm::drivers

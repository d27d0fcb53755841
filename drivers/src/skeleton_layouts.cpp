#include <dualarm/drivers/skeleton_layouts.hpp>

#include <algorithm>
#include <cstddef>
#include <span>

namespace dualarm::drivers {

namespace {

using J = control::SkeletonJoint;

constexpr CanonicalSource one(std::uint8_t a) noexcept { return {a, a}; }
constexpr CanonicalSource mean(std::uint8_t a, std::uint8_t b) noexcept { return {a, b}; }
constexpr LayoutSource from(J a) noexcept { return {{a, a, a, a}}; }
constexpr LayoutSource from(J a, J b) noexcept { return {{a, b, a, b}}; }
constexpr LayoutSource from(J a, J b, J c, J d) noexcept { return {{a, b, c, d}}; }

// Canonical order: head, neck, shoulder L/R, elbow L/R, wrist L/R, hand L/R, hip L/R, knee L/R,
// ankle L/R (control/skeleton.hpp). docs/skeleton-stream.md documents each table.
constexpr CanonicalMap kCanonicalMap = {one(0), one(1), one(2),  one(3),  one(4),  one(5),  one(6),  one(7),
                                        one(8), one(9), one(10), one(11), one(12), one(13), one(14), one(15)};
constexpr CanonicalMap kKinectV2Map = {one(3), one(2),  one(4),  one(8),  one(5),  one(9),  one(6),  one(10),
                                       one(7), one(11), one(12), one(16), one(13), one(17), one(14), one(18)};
constexpr CanonicalMap kAzureMap = {one(26), one(3),  one(5),  one(12), one(6),  one(13), one(7),  one(14),
                                    one(8),  one(15), one(18), one(22), one(19), one(23), one(20), one(24)};
constexpr CanonicalMap kMediaPipeMap = {mean(7, 8), mean(11, 12), one(11),      one(12),      one(13), one(14),
                                        one(15),    one(16),      mean(19, 17), mean(20, 18), one(23), one(24),
                                        one(25),    one(26),      one(27),      one(28)};
constexpr CanonicalMap kOpenNiMap = {one(0), one(1), one(2), one(3),  one(4),  one(5),  one(6),  one(7),
                                     one(6), one(7), one(9), one(10), one(11), one(12), one(13), one(14)};

constexpr std::array<LayoutSource, 16> kCanonicalInv = {
    from(J::kHead),      from(J::kNeck),       from(J::kShoulderLeft), from(J::kShoulderRight),
    from(J::kElbowLeft), from(J::kElbowRight), from(J::kWristLeft),    from(J::kWristRight),
    from(J::kHandLeft),  from(J::kHandRight),  from(J::kHipLeft),      from(J::kHipRight),
    from(J::kKneeLeft),  from(J::kKneeRight),  from(J::kAnkleLeft),    from(J::kAnkleRight)};

constexpr std::array<LayoutSource, 25> kKinectV2Inv = {
    from(J::kHipLeft, J::kHipRight),                                       // 0 SpineBase
    from(J::kHipLeft, J::kHipRight, J::kShoulderLeft, J::kShoulderRight),  // 1 SpineMid
    from(J::kNeck),
    from(J::kHead),  // 2 Neck, 3 Head
    from(J::kShoulderLeft),
    from(J::kElbowLeft),
    from(J::kWristLeft),
    from(J::kHandLeft),  // 4-7
    from(J::kShoulderRight),
    from(J::kElbowRight),
    from(J::kWristRight),
    from(J::kHandRight),  // 8-11
    from(J::kHipLeft),
    from(J::kKneeLeft),
    from(J::kAnkleLeft),
    from(J::kAnkleLeft),  // 12-15
    from(J::kHipRight),
    from(J::kKneeRight),
    from(J::kAnkleRight),
    from(J::kAnkleRight),                       // 16-19
    from(J::kShoulderLeft, J::kShoulderRight),  // 20 SpineShoulder
    from(J::kHandLeft),
    from(J::kHandLeft),  // 21 HandTipLeft, 22 ThumbLeft
    from(J::kHandRight),
    from(J::kHandRight)};  // 23 HandTipRight, 24 ThumbRight

constexpr std::array<LayoutSource, 32> kAzureInv = {
    from(J::kHipLeft, J::kHipRight),                                       // 0 PELVIS
    from(J::kHipLeft, J::kHipRight, J::kShoulderLeft, J::kShoulderRight),  // 1 SPINE_NAVEL
    from(J::kShoulderLeft, J::kShoulderRight),                             // 2 SPINE_CHEST
    from(J::kNeck),                                                        // 3 NECK
    from(J::kNeck, J::kShoulderLeft),                                      // 4 CLAVICLE_LEFT
    from(J::kShoulderLeft),
    from(J::kElbowLeft),
    from(J::kWristLeft),
    from(J::kHandLeft),  // 5-8
    from(J::kHandLeft),
    from(J::kHandLeft),                 // 9 HANDTIP_LEFT, 10 THUMB_LEFT
    from(J::kNeck, J::kShoulderRight),  // 11 CLAVICLE_RIGHT
    from(J::kShoulderRight),
    from(J::kElbowRight),
    from(J::kWristRight),
    from(J::kHandRight),  // 12-15
    from(J::kHandRight),
    from(J::kHandRight),  // 16 HANDTIP_RIGHT, 17 THUMB_RIGHT
    from(J::kHipLeft),
    from(J::kKneeLeft),
    from(J::kAnkleLeft),
    from(J::kAnkleLeft),  // 18-21
    from(J::kHipRight),
    from(J::kKneeRight),
    from(J::kAnkleRight),
    from(J::kAnkleRight),  // 22-25
    from(J::kHead),
    from(J::kHead),
    from(J::kHead),
    from(J::kHead),
    from(J::kHead),
    from(J::kHead)};  // 26-31

constexpr std::array<LayoutSource, 33> kMediaPipeInv = {
    from(J::kHead),         from(J::kHead),          from(J::kHead),      from(J::kHead),       from(J::kHead),
    from(J::kHead),                                                                                              // 0-5
    from(J::kHead),         from(J::kHead),          from(J::kHead),      from(J::kHead),       from(J::kHead),  // 6-10
    from(J::kShoulderLeft), from(J::kShoulderRight), from(J::kElbowLeft), from(J::kElbowRight),   // 11-14
    from(J::kWristLeft),    from(J::kWristRight),                                                 // 15, 16
    from(J::kHandLeft),     from(J::kHandRight),     from(J::kHandLeft),  from(J::kHandRight),    // 17-20 pinky, index
    from(J::kHandLeft),     from(J::kHandRight),                                                  // 21, 22 thumbs
    from(J::kHipLeft),      from(J::kHipRight),      from(J::kKneeLeft),  from(J::kKneeRight),    // 23-26
    from(J::kAnkleLeft),    from(J::kAnkleRight),                                                 // 27, 28
    from(J::kAnkleLeft),    from(J::kAnkleRight),    from(J::kAnkleLeft), from(J::kAnkleRight)};  // 29-32 heel, foot

constexpr std::array<LayoutSource, 15> kOpenNiInv = {
    from(J::kHead),
    from(J::kNeck),
    from(J::kShoulderLeft),
    from(J::kShoulderRight),
    from(J::kElbowLeft),
    from(J::kElbowRight),
    from(J::kHandLeft),
    from(J::kHandRight),
    from(J::kHipLeft, J::kHipRight, J::kShoulderLeft, J::kShoulderRight),  // 8 TORSO
    from(J::kHipLeft),
    from(J::kHipRight),
    from(J::kKneeLeft),
    from(J::kKneeRight),
    from(J::kAnkleLeft),
    from(J::kAnkleRight)};  // 13 LEFT_FOOT, 14 RIGHT_FOOT

constexpr std::array<std::string_view, 25> kKinectV2Names = {
    "SpineBase",   "SpineMid",      "Neck",         "Head",       "ShoulderLeft", "ElbowLeft", "WristLeft",
    "HandLeft",    "ShoulderRight", "ElbowRight",   "WristRight", "HandRight",    "HipLeft",   "KneeLeft",
    "AnkleLeft",   "FootLeft",      "HipRight",     "KneeRight",  "AnkleRight",   "FootRight", "SpineShoulder",
    "HandTipLeft", "ThumbLeft",     "HandTipRight", "ThumbRight"};
constexpr std::array<std::string_view, 32> kAzureNames = {
    "K4ABT_JOINT_PELVIS",         "K4ABT_JOINT_SPINE_NAVEL",   "K4ABT_JOINT_SPINE_CHEST", "K4ABT_JOINT_NECK",
    "K4ABT_JOINT_CLAVICLE_LEFT",  "K4ABT_JOINT_SHOULDER_LEFT", "K4ABT_JOINT_ELBOW_LEFT",  "K4ABT_JOINT_WRIST_LEFT",
    "K4ABT_JOINT_HAND_LEFT",      "K4ABT_JOINT_HANDTIP_LEFT",  "K4ABT_JOINT_THUMB_LEFT",  "K4ABT_JOINT_CLAVICLE_RIGHT",
    "K4ABT_JOINT_SHOULDER_RIGHT", "K4ABT_JOINT_ELBOW_RIGHT",   "K4ABT_JOINT_WRIST_RIGHT", "K4ABT_JOINT_HAND_RIGHT",
    "K4ABT_JOINT_HANDTIP_RIGHT",  "K4ABT_JOINT_THUMB_RIGHT",   "K4ABT_JOINT_HIP_LEFT",    "K4ABT_JOINT_KNEE_LEFT",
    "K4ABT_JOINT_ANKLE_LEFT",     "K4ABT_JOINT_FOOT_LEFT",     "K4ABT_JOINT_HIP_RIGHT",   "K4ABT_JOINT_KNEE_RIGHT",
    "K4ABT_JOINT_ANKLE_RIGHT",    "K4ABT_JOINT_FOOT_RIGHT",    "K4ABT_JOINT_HEAD",        "K4ABT_JOINT_NOSE",
    "K4ABT_JOINT_EYE_LEFT",       "K4ABT_JOINT_EAR_LEFT",      "K4ABT_JOINT_EYE_RIGHT",   "K4ABT_JOINT_EAR_RIGHT"};
constexpr std::array<std::string_view, 33> kMediaPipeNames = {
    "nose",        "left_eye_inner",  "left_eye",        "left_eye_outer", "right_eye_inner",
    "right_eye",   "right_eye_outer", "left_ear",        "right_ear",      "mouth_left",
    "mouth_right", "left_shoulder",   "right_shoulder",  "left_elbow",     "right_elbow",
    "left_wrist",  "right_wrist",     "left_pinky",      "right_pinky",    "left_index",
    "right_index", "left_thumb",      "right_thumb",     "left_hip",       "right_hip",
    "left_knee",   "right_knee",      "left_ankle",      "right_ankle",    "left_heel",
    "right_heel",  "left_foot_index", "right_foot_index"};
constexpr std::array<std::string_view, 15> kOpenNiNames = {
    "JOINT_HEAD",        "JOINT_NECK",      "JOINT_LEFT_SHOULDER", "JOINT_RIGHT_SHOULDER", "JOINT_LEFT_ELBOW",
    "JOINT_RIGHT_ELBOW", "JOINT_LEFT_HAND", "JOINT_RIGHT_HAND",    "JOINT_TORSO",          "JOINT_LEFT_HIP",
    "JOINT_RIGHT_HIP",   "JOINT_LEFT_KNEE", "JOINT_RIGHT_KNEE",    "JOINT_LEFT_FOOT",      "JOINT_RIGHT_FOOT"};

std::span<const LayoutSource> inverse_table(SkeletonJointSet set) noexcept {
  switch (set) {
    case SkeletonJointSet::kCanonical: return kCanonicalInv;
    case SkeletonJointSet::kKinectV2: return kKinectV2Inv;
    case SkeletonJointSet::kAzureKinect: return kAzureInv;
    case SkeletonJointSet::kMediaPipePose: return kMediaPipeInv;
    case SkeletonJointSet::kOpenNiNite: return kOpenNiInv;
  }
  return {};
}

bool known(SkeletonJointSet set) noexcept { return skeleton_joint_count(set) != 0; }

}  // namespace

const CanonicalMap& canonical_map(SkeletonJointSet set) noexcept {
  switch (set) {
    case SkeletonJointSet::kCanonical: return kCanonicalMap;
    case SkeletonJointSet::kKinectV2: return kKinectV2Map;
    case SkeletonJointSet::kAzureKinect: return kAzureMap;
    case SkeletonJointSet::kMediaPipePose: return kMediaPipeMap;
    case SkeletonJointSet::kOpenNiNite: return kOpenNiMap;
  }
  return kCanonicalMap;
}

const LayoutSource& layout_source(SkeletonJointSet set, std::size_t index) noexcept {
  const std::span<const LayoutSource> t = inverse_table(set);
  if (index >= t.size()) return kCanonicalInv[0];
  return t[index];
}

std::string_view layout_joint_name(SkeletonJointSet set, std::size_t index) noexcept {
  switch (set) {
    case SkeletonJointSet::kCanonical:
      return index < 16 ? control::skeleton_joint_name(static_cast<J>(index)) : std::string_view{};
    case SkeletonJointSet::kKinectV2: return index < kKinectV2Names.size() ? kKinectV2Names[index] : "";
    case SkeletonJointSet::kAzureKinect: return index < kAzureNames.size() ? kAzureNames[index] : "";
    case SkeletonJointSet::kMediaPipePose: return index < kMediaPipeNames.size() ? kMediaPipeNames[index] : "";
    case SkeletonJointSet::kOpenNiNite: return index < kOpenNiNames.size() ? kOpenNiNames[index] : "";
  }
  return {};
}

bool skeleton_to_canonical(const SkeletonDatagram& d, control::SkeletonFrame& out) noexcept {
  if (!known(d.joint_set) || d.joint_count != skeleton_joint_count(d.joint_set)) return false;
  const CanonicalMap& map = canonical_map(d.joint_set);
  control::SkeletonFrame f;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const SkeletonJointSample& a = d.joints[map[i].a];
    const SkeletonJointSample& b = d.joints[map[i].b];
    if (map[i].a == map[i].b) {
      f.p_KJ_K[i] = control::Vector3d(static_cast<double>(a.x), static_cast<double>(a.y), static_cast<double>(a.z));
      f.confidence[i] = static_cast<double>(a.confidence);
    } else {
      f.p_KJ_K[i] = 0.5 *
                    (control::Vector3d(static_cast<double>(a.x), static_cast<double>(a.y), static_cast<double>(a.z)) +
                     control::Vector3d(static_cast<double>(b.x), static_cast<double>(b.y), static_cast<double>(b.z)));
      f.confidence[i] = static_cast<double>(std::min(a.confidence, b.confidence));
    }
  }
  f.t_capture_ns = d.capture_ns;
  f.sequence = d.sequence;
  f.body_id = d.body_id;
  out = f;
  return true;
}

bool canonical_to_skeleton(const control::SkeletonFrame& f, SkeletonJointSet set, SkeletonDatagram& d) noexcept {
  if (!known(set)) return false;
  const std::span<const LayoutSource> t = inverse_table(set);
  d.joint_set = set;
  d.joint_count = static_cast<std::uint16_t>(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto& j = t[i].j;
    // Pairwise means: exact when the four indices are one joint, or two joints repeated.
    const control::Vector3d p = 0.5 * (0.5 * (f.p(j[0]) + f.p(j[1])) + 0.5 * (f.p(j[2]) + f.p(j[3])));
    double c = std::min(std::min(f.c(j[0]), f.c(j[1])), std::min(f.c(j[2]), f.c(j[3])));
    c = std::clamp(c, 0.0, 1.0);
    d.joints[i] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                   static_cast<float>(c)};
  }
  for (std::size_t i = t.size(); i < d.joints.size(); ++i) d.joints[i] = {};
  d.sequence = f.sequence;
  d.body_id = f.body_id;
  d.capture_ns = f.t_capture_ns;
  return true;
}

}  // namespace dualarm::drivers

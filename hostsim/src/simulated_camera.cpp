// The simulated wrist camera (simulated_camera.hpp). libapriltag is used only for the family
// bitmaps (apriltag_to_image), so what is drawn is exactly what the detector decodes.
#include <dualarm/hostsim/simulated_camera.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
}

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace dualarm::hostsim {

using control::Transform;
using control::Vector3d;

namespace {

// One family's bitmaps, copied out of libapriltag into plain vectors (1 = white, 0 = black).
struct FamilyBitmaps {
  int total_width = 0;
  int width_at_border = 0;
  std::vector<std::vector<std::uint8_t>> bitmaps;  // by id, total_width^2, row 0 on top
};

FamilyBitmaps load_family(const std::string& name, const control::TagLayout& layout) {
  apriltag_family_t* (*create)() = nullptr;
  void (*destroy)(apriltag_family_t*) = nullptr;
  if (name == "tag36h11") {
    create = tag36h11_create;
    destroy = tag36h11_destroy;
  } else if (name == "tag25h9") {
    create = tag25h9_create;
    destroy = tag25h9_destroy;
  } else if (name == "tag16h5") {
    create = tag16h5_create;
    destroy = tag16h5_destroy;
  } else if (name == "tagStandard41h12") {
    create = tagStandard41h12_create;
    destroy = tagStandard41h12_destroy;
  } else
    throw std::invalid_argument("SimulatedCamera: family '" + name +
                                "' is not rendered (tag36h11, tag25h9, tag16h5, tagStandard41h12)");
  apriltag_family_t* fam = create();
  FamilyBitmaps out;
  out.total_width = fam->total_width;
  out.width_at_border = fam->width_at_border;
  int max_id = 0;
  for (const auto& p : layout.planes)
    for (std::size_t k = 0; k < p.num_tags(); ++k) max_id = std::max(max_id, p.tag(k).id);
  if (static_cast<std::uint32_t>(max_id) >= fam->ncodes) {
    destroy(fam);
    throw std::invalid_argument("SimulatedCamera: tag id " + std::to_string(max_id) + " not in " + name);
  }
  out.bitmaps.resize(static_cast<std::size_t>(max_id) + 1);
  for (const auto& p : layout.planes) {
    for (std::size_t k = 0; k < p.num_tags(); ++k) {
      const int id = p.tag(k).id;
      auto& bm = out.bitmaps[static_cast<std::size_t>(id)];
      if (!bm.empty()) continue;
      image_u8_t* im = apriltag_to_image(fam, id);
      bm.resize(static_cast<std::size_t>(out.total_width * out.total_width));
      for (int r = 0; r < out.total_width; ++r)
        for (int c = 0; c < out.total_width; ++c)
          bm[static_cast<std::size_t>(r * out.total_width + c)] = im->buf[r * im->stride + c] != 0 ? 1 : 0;
      // image_u8_destroy is not exported by Debian's libapriltag; the image is two calloc'd blocks.
      std::free(im->buf);
      std::free(im);
    }
  }
  destroy(fam);
  return out;
}

Eigen::Vector2d undistort(const control::CameraIntrinsics& K, double u, double v) {
  const Eigen::Vector2d xd((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px);
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d f = control::distort_normalized(K, x);
    const Eigen::Vector2d err = f - xd;
    if (err.squaredNorm() < 1e-24) break;
    // Fixed-point step (OpenCV's scheme): good for the moderate distortion of real lenses.
    x -= err;
  }
  return x;
}

// clamp(lround(g), 0, 255) without the library call (a measurable share of a frame): rounds half
// away from zero exactly (the fraction of a double below 2^52 is exact), NaN gives 0 as before.
std::uint8_t to_grey_level(double g) noexcept {
  if (!(g > 0.0)) return 0;
  if (g >= 255.0) return 255;
  const auto whole = static_cast<int>(g);
  return static_cast<std::uint8_t>(g - whole >= 0.5 ? whole + 1 : whole);
}

bool has_distortion(const control::CameraIntrinsics& K) {
  return std::any_of(K.distortion.begin(), K.distortion.end(), [](double d) { return d != 0.0; });
}

// One plane as the renderer needs it for one frame.
struct PlaneView {
  Eigen::Matrix3d H_inv;  // normalised image (x, y, 1) -> plane (x_P, y_P, 1) / depth
  bool facing = false;
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;  // pixel bounding box
};

// One tag as the renderer tests it, from the layout once: the same numbers the per-sample code
// computed each time (so the frames are bit-identical to it), plus a bound beyond which the tag's
// square cannot contain the point.
struct TagRaster {
  double px = 0.0, py = 0.0;  // centre on the plane [m]
  bool yawed = false;
  double c = 1.0, s = 0.0;             // cos, sin of the yaw
  double cell = 0.0;                   // edge of one bit cell [m]
  double bound = 0.0;                  // |lx| or |ly| beyond this: outside the tag's total_width cells [m]
  const std::uint8_t* bits = nullptr;  // total_width^2, row 0 on top
};

// A pixel corner mapped onto a plane: its plane coordinates, and whether it is in front.
struct PlanePoint {
  double x = 0.0, y = 0.0;
  bool ok = false;
};

}  // namespace

struct SimulatedCamera::Impl {
  FamilyBitmaps family;
  bool distorted = false;
  std::vector<Eigen::Vector2f> corner_rays;  // (W+1) x (H+1) undistorted rays at pixel corners
  std::vector<float> radiance;               // W x H
  std::vector<float> scratch;                // W x H (blur)
  std::vector<float> kernel;
  std::vector<PlaneView> views;
  std::vector<std::vector<TagRaster>> tags;  // per plane, in the layout's order (target first)
  // Per plane: its pixel corners on the lines above and below the current pixel row (W + 1 each).
  std::vector<std::vector<PlanePoint>> line_above, line_below;
};

SimulatedCamera::SimulatedCamera(const control::CameraIntrinsics& intrinsics, const control::TagLayout& layout,
                                 const CameraEffects& effects, std::uint64_t seed, double rate_hz)
    : K_(intrinsics), layout_(layout), seed_(seed), impl_(std::make_unique<Impl>()) {
  if (K_.width_px < 16 || K_.height_px < 16 || !(K_.fx_px > 0.0) || !(K_.fy_px > 0.0))
    throw std::invalid_argument("SimulatedCamera: bad intrinsics");
  if (!(rate_hz > 0.0)) throw std::invalid_argument("SimulatedCamera: rate_hz must be > 0");
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  impl_->family = load_family(layout.family, layout);
  impl_->distorted = has_distortion(K_);
  const auto W = static_cast<std::size_t>(K_.width_px);
  const auto H = static_cast<std::size_t>(K_.height_px);
  if (impl_->distorted) {
    impl_->corner_rays.resize((W + 1) * (H + 1));
    for (std::size_t v = 0; v <= H; ++v)
      for (std::size_t u = 0; u <= W; ++u)
        impl_->corner_rays[v * (W + 1) + u] =
            undistort(K_, static_cast<double>(u) - 0.5, static_cast<double>(v) - 0.5).cast<float>();
  }
  impl_->radiance.resize(W * H);
  impl_->scratch.resize(W * H);
  impl_->views.resize(layout_.planes.size());
  const FamilyBitmaps& fam = impl_->family;
  const double half_tw = 0.5 * fam.total_width;
  for (const control::TagPlane& plane : layout_.planes) {
    std::vector<TagRaster> ts;
    for (std::size_t k = 0; k < plane.num_tags(); ++k) {
      const control::TagSpec& spec = plane.tag(k);
      TagRaster t;
      t.px = spec.p_PG_P.x();
      t.py = spec.p_PG_P.y();
      t.yawed = spec.yaw_rad != 0.0;
      if (t.yawed) {
        t.c = std::cos(spec.yaw_rad);
        t.s = std::sin(spec.yaw_rad);
      }
      t.cell = spec.size_m / fam.width_at_border;
      // |l| / cell > half_tw + 1 puts the cell index outside [0, total_width) whatever the rounding.
      t.bound = (half_tw + 1.0) * t.cell * (1.0 + 1e-9);
      t.bits = fam.bitmaps[static_cast<std::size_t>(spec.id)].data();
      ts.push_back(t);
    }
    impl_->tags.push_back(std::move(ts));
  }
  impl_->line_above.assign(layout_.planes.size(), std::vector<PlanePoint>(W + 1));
  impl_->line_below.assign(layout_.planes.size(), std::vector<PlanePoint>(W + 1));
  set_effects(effects);
}

SimulatedCamera::~SimulatedCamera() = default;

void SimulatedCamera::set_effects(const CameraEffects& e) {
  if (e.supersample < 1 || e.supersample > 16) throw std::invalid_argument("SimulatedCamera: supersample in [1, 16]");
  if (!(e.blur_sigma_px >= 0.0) || !(e.noise_sigma >= 0.0) || !(e.gain > 0.0) || !(e.gamma > 0.0) ||
      !(e.vignetting >= 0.0 && e.vignetting < 1.0))
    throw std::invalid_argument("SimulatedCamera: bad effects");
  effects_ = e;
  impl_->kernel.clear();
  if (e.blur_sigma_px > 0.0) {
    const int r = static_cast<int>(std::ceil(3.0 * e.blur_sigma_px));
    double sum = 0.0;
    for (int i = -r; i <= r; ++i) {
      const double w = std::exp(-0.5 * i * i / (e.blur_sigma_px * e.blur_sigma_px));
      impl_->kernel.push_back(static_cast<float>(w));
      sum += w;
    }
    for (auto& w : impl_->kernel) w = static_cast<float>(static_cast<double>(w) / sum);
  }
}

std::vector<TagTruth> SimulatedCamera::truth(const Transform& X_CO) const {
  std::vector<TagTruth> out;
  for (std::size_t pi = 0; pi < layout_.planes.size(); ++pi) {
    const control::TagPlane& plane = layout_.planes[pi];
    const Transform X_CP = X_CO * plane.X_OP;
    for (std::size_t k = 0; k < plane.num_tags(); ++k) {
      const control::TagSpec& spec = plane.tag(k);
      TagTruth t;
      t.id = spec.id;
      t.plane_index = static_cast<int>(pi);
      t.layout_index = static_cast<int>(k);
      t.X_CG = X_CP * spec.X_PG();
      // Facing: the camera (origin of C) is on the +z side of the tag plane.
      t.facing = t.X_CG.R.col(2).dot(-t.X_CG.p) > 0.0;
      bool inside = t.facing;
      for (int c = 0; c < 4; ++c) {
        const Vector3d p_C = t.X_CG * spec.corner_G(c);
        if (p_C.z() <= 1e-6) {
          inside = false;
          continue;
        }
        const Eigen::Vector2d uv = control::project_to_pixels(K_, p_C);
        t.corners_px[static_cast<std::size_t>(c)] = uv;
        if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > K_.width_px - 0.5 || uv.y() > K_.height_px - 0.5) inside = false;
      }
      t.in_image = inside;
      out.push_back(t);
    }
  }
  return out;
}

bool SimulatedCamera::render(const Transform& X_CO, std::uint32_t sequence, control::GrayFrame& out) {
  const int W = K_.width_px;
  const int H = K_.height_px;
  if (out.width != W || out.height != H || out.stride < W ||
      out.pixels.size() < static_cast<std::size_t>(out.stride) * static_cast<std::size_t>(H))
    return false;
  Impl& im = *impl_;
  const FamilyBitmaps& fam = im.family;
  const int tw = fam.total_width;
  const double half_tw = 0.5 * tw;

  // Per plane: the homography from normalised image coordinates to the plane, and its bounding
  // box in the image (all pixels when a sheet corner is behind the camera).
  for (std::size_t pi = 0; pi < layout_.planes.size(); ++pi) {
    const control::TagPlane& plane = layout_.planes[pi];
    const Transform X_CP = X_CO * plane.X_OP;
    PlaneView& view = im.views[pi];
    view.facing = X_CP.R.col(2).dot(-X_CP.p) > 1e-9;
    if (!view.facing) continue;
    Eigen::Matrix3d Hm;
    Hm.col(0) = X_CP.R.col(0);
    Hm.col(1) = X_CP.R.col(1);
    Hm.col(2) = X_CP.p;
    view.H_inv = Hm.inverse();
    bool all_front = true;
    double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
    for (int c = 0; c < 4; ++c) {
      const double sx = (c == 0 || c == 3) ? -1.0 : 1.0;
      const double sy = (c < 2) ? -1.0 : 1.0;
      const Vector3d p_C = X_CP * Vector3d(sx * plane.half_extent_m.x(), sy * plane.half_extent_m.y(), 0.0);
      if (p_C.z() <= 1e-3) {
        all_front = false;
        break;
      }
      const Eigen::Vector2d uv = control::project_to_pixels(K_, p_C);
      umin = std::min(umin, uv.x());
      umax = std::max(umax, uv.x());
      vmin = std::min(vmin, uv.y());
      vmax = std::max(vmax, uv.y());
    }
    if (all_front && !im.distorted) {
      view.u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
      view.u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)) + 1);
      view.v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
      view.v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)) + 1);
    } else {
      view.u0 = 0;
      view.u1 = W - 1;
      view.v0 = 0;
      view.v1 = H - 1;
    }
  }

  const int S = effects_.supersample;
  const double inv_S = 1.0 / S;
  const auto Wz = static_cast<std::size_t>(W);
  const std::size_t num_views = im.views.size();

  // The reflectance at plane point (x, y) of plane pi: the ink or paper of the first tag whose
  // square holds it, else paper.
  const auto reflectance = [&](std::size_t pi, double x, double y) {
    for (const TagRaster& t : im.tags[pi]) {
      double lx = x - t.px;
      double ly = y - t.py;
      if (t.yawed) {
        const double rx = t.c * lx + t.s * ly;
        ly = -t.s * lx + t.c * ly;
        lx = rx;
      }
      if (std::abs(lx) > t.bound || std::abs(ly) > t.bound) continue;
      const double col = std::floor(lx / t.cell + half_tw);
      const double row = std::floor(half_tw - ly / t.cell);
      if (col < 0.0 || row < 0.0 || col >= tw || row >= tw) continue;
      return t.bits[static_cast<std::size_t>(row) * static_cast<std::size_t>(tw) + static_cast<std::size_t>(col)] != 0
                 ? 1.0
                 : effects_.ink;
    }
    return 1.0;
  };

  // A pixel's corner (cu, cv) in [0, W] x [0, H] mapped onto a plane.
  const auto corner_on_plane = [&](const PlaneView& view, int cu, int cv) {
    Eigen::Vector2d ray;
    if (im.distorted) {
      ray = im.corner_rays[static_cast<std::size_t>(cv) * (Wz + 1) + static_cast<std::size_t>(cu)].cast<double>();
    } else {
      ray = {(cu - 0.5 - K_.cx_px) / K_.fx_px, (cv - 0.5 - K_.cy_px) / K_.fy_px};
    }
    const Vector3d q = view.H_inv * Vector3d(ray.x(), ray.y(), 1.0);
    PlanePoint pp;
    pp.ok = q.z() > 1e-9;
    if (pp.ok) {
      pp.x = q.x() / q.z();
      pp.y = q.y() / q.z();
    }
    return pp;
  };

  // Whole-pixel shortcut (S >= 2, one plane's box over the pixel). Every sample of the pixel lies
  // in the convex hull of its four corners, and so does its point on the plane (a projective map
  // keeps hulls in front of the camera). If the corners' box, widened by far more than rounding,
  // is off the sheet, or on it and inside one bit cell of one tag (every earlier tag missed), or
  // on the paper clear of every tag, then every sample has the same value: the cell indices come
  // from the same monotone floating-point operations as the per-sample test. Gives the value, or
  // false to sample. The samples' sum is then formed exactly as the per-sample loop forms it.
  const auto whole_pixel = [&](std::size_t pi, int u, const std::vector<PlanePoint>& above,
                               const std::vector<PlanePoint>& below, double& value) {
    const auto uz = static_cast<std::size_t>(u);
    const PlanePoint* c[4] = {&above[uz], &above[uz + 1], &below[uz], &below[uz + 1]};
    double xmin = c[0]->x, xmax = c[0]->x, ymin = c[0]->y, ymax = c[0]->y;
    for (const PlanePoint* p : c) {
      if (!p->ok) return false;
      xmin = std::min(xmin, p->x);
      xmax = std::max(xmax, p->x);
      ymin = std::min(ymin, p->y);
      ymax = std::max(ymax, p->y);
    }
    constexpr double kEps = 1e-9;  // [m]; rounding is ~1e-16 m here
    xmin -= kEps;
    xmax += kEps;
    ymin -= kEps;
    ymax += kEps;
    const control::TagPlane& plane = layout_.planes[pi];
    const double hx = plane.half_extent_m.x();
    const double hy = plane.half_extent_m.y();
    if (xmax < -hx || xmin > hx || ymax < -hy || ymin > hy) {
      value = effects_.background;  // the sheet is missed by every sample
      return true;
    }
    if (xmin < -hx || xmax > hx || ymin < -hy || ymax > hy) return false;  // on the sheet's edge
    double refl = 1.0;
    for (const TagRaster& t : im.tags[pi]) {
      double lxmin = xmin - t.px, lxmax = xmax - t.px;
      double lymin = ymin - t.py, lymax = ymax - t.py;
      if (t.yawed) {
        double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
        for (const double lx : {lxmin, lxmax})
          for (const double ly : {lymin, lymax}) {
            const double rx = t.c * lx + t.s * ly;
            const double ry = -t.s * lx + t.c * ly;
            a0 = std::min(a0, rx);
            a1 = std::max(a1, rx);
            b0 = std::min(b0, ry);
            b1 = std::max(b1, ry);
          }
        lxmin = a0 - kEps;
        lxmax = a1 + kEps;
        lymin = b0 - kEps;
        lymax = b1 + kEps;
      }
      if (lxmin > t.bound || lxmax < -t.bound || lymin > t.bound || lymax < -t.bound) continue;  // clear
      const double col0 = std::floor(lxmin / t.cell + half_tw);
      const double col1 = std::floor(lxmax / t.cell + half_tw);
      const double row0 = std::floor(half_tw - lymax / t.cell);
      const double row1 = std::floor(half_tw - lymin / t.cell);
      if (col1 < 0.0 || col0 >= tw || row1 < 0.0 || row0 >= tw) continue;  // clear of this tag
      if (col0 != col1 || row0 != row1) return false;                      // across cells
      refl = t.bits[static_cast<std::size_t>(row0) * static_cast<std::size_t>(tw) + static_cast<std::size_t>(col0)] != 0
                 ? 1.0
                 : effects_.ink;
      break;
    }
    value = plane.albedo * refl;
    return true;
  };

  for (int v = 0; v < H; ++v) {
    if (S >= 2 && whole_pixel_shortcut_) {
      for (std::size_t pi = 0; pi < num_views; ++pi) {
        const PlaneView& view = im.views[pi];
        if (!view.facing || v < view.v0 || v > view.v1) continue;
        std::vector<PlanePoint>& above = im.line_above[pi];
        std::vector<PlanePoint>& below = im.line_below[pi];
        if (v == view.v0) {
          for (int cu = view.u0; cu <= view.u1 + 1; ++cu)
            above[static_cast<std::size_t>(cu)] = corner_on_plane(view, cu, v);
        } else {
          above.swap(below);
        }
        for (int cu = view.u0; cu <= view.u1 + 1; ++cu)
          below[static_cast<std::size_t>(cu)] = corner_on_plane(view, cu, v + 1);
      }
    }
    for (int u = 0; u < W; ++u) {
      std::size_t covering = 0, only = 0;
      for (std::size_t pi = 0; pi < num_views; ++pi) {
        const PlaneView& view = im.views[pi];
        if (view.facing && u >= view.u0 && u <= view.u1 && v >= view.v0 && v <= view.v1) {
          ++covering;
          only = pi;
        }
      }
      if (covering == 0) {
        im.radiance[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(u)] = static_cast<float>(
            effects_.background);
        continue;
      }
      double acc = 0.0;
      double uniform = 0.0;
      if (S >= 2 && whole_pixel_shortcut_ && covering == 1 &&
          whole_pixel(only, u, im.line_above[only], im.line_below[only], uniform)) {
        for (int k = 0; k < S * S; ++k) acc += uniform;
        im.radiance[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(u)] = static_cast<float>(acc * inv_S *
                                                                                                         inv_S);
        continue;
      }
      Eigen::Vector2d r00, r10, r01, r11;
      if (im.distorted) {
        const std::size_t i00 = static_cast<std::size_t>(v) * (Wz + 1) + static_cast<std::size_t>(u);
        r00 = im.corner_rays[i00].cast<double>();
        r10 = im.corner_rays[i00 + 1].cast<double>();
        r01 = im.corner_rays[i00 + Wz + 1].cast<double>();
        r11 = im.corner_rays[i00 + Wz + 2].cast<double>();
      }
      for (int j = 0; j < S; ++j) {
        for (int i = 0; i < S; ++i) {
          const double a = (i + 0.5) * inv_S;  // fraction across the pixel from its left edge
          const double b = (j + 0.5) * inv_S;
          Eigen::Vector2d ray;
          if (im.distorted) {
            ray = (1 - b) * ((1 - a) * r00 + a * r10) + b * ((1 - a) * r01 + a * r11);
          } else {
            ray = {(u - 0.5 + a - K_.cx_px) / K_.fx_px, (v - 0.5 + b - K_.cy_px) / K_.fy_px};
          }
          double value = effects_.background;
          double best_inv_depth = 0.0;  // nearest plane = largest 1 / depth
          for (std::size_t pi = 0; pi < num_views; ++pi) {
            const PlaneView& view = im.views[pi];
            if (!view.facing || u < view.u0 || u > view.u1 || v < view.v0 || v > view.v1) continue;
            const Vector3d q = view.H_inv * Vector3d(ray.x(), ray.y(), 1.0);
            if (q.z() <= 0.0 || q.z() <= best_inv_depth) continue;  // behind, or farther than a nearer plane
            const double x = q.x() / q.z();
            const double y = q.y() / q.z();
            const control::TagPlane& plane = layout_.planes[pi];
            if (std::abs(x) > plane.half_extent_m.x() || std::abs(y) > plane.half_extent_m.y()) continue;
            best_inv_depth = q.z();
            value = plane.albedo * reflectance(pi, x, y);
          }
          acc += value;
        }
      }
      im.radiance[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(u)] = static_cast<float>(acc * inv_S *
                                                                                                       inv_S);
    }
  }

  // Blur: separable Gaussian, edges clamped.
  if (!im.kernel.empty()) {
    const int r = static_cast<int>(im.kernel.size() / 2);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        float s = 0.0F;
        for (int k = -r; k <= r; ++k) {
          const int uu = std::clamp(u + k, 0, W - 1);
          s += im.kernel[static_cast<std::size_t>(k + r)] *
               im.radiance[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(uu)];
        }
        im.scratch[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(u)] = s;
      }
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        float s = 0.0F;
        for (int k = -r; k <= r; ++k) {
          const int vv = std::clamp(v + k, 0, H - 1);
          s += im.kernel[static_cast<std::size_t>(k + r)] *
               im.scratch[static_cast<std::size_t>(vv) * Wz + static_cast<std::size_t>(u)];
        }
        im.radiance[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(u)] = s;
      }
  }

  // Vignetting, gain, gamma, noise, quantisation. The noise depends on (seed, sequence) only.
  std::mt19937_64 rng(seed_ * 0x9E3779B97F4A7C15ULL + sequence);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double r2_max = K_.cx_px * K_.cx_px + K_.cy_px * K_.cy_px;
  const double inv_gamma = 1.0 / effects_.gamma;
  for (int v = 0; v < H; ++v) {
    std::uint8_t* row = out.row(v);
    for (int u = 0; u < W; ++u) {
      double L = im.radiance[static_cast<std::size_t>(v) * Wz + static_cast<std::size_t>(u)];
      if (effects_.vignetting > 0.0) {
        const double du = u - K_.cx_px;
        const double dv = v - K_.cy_px;
        L *= 1.0 - effects_.vignetting * (du * du + dv * dv) / r2_max;
      }
      L = std::clamp(effects_.gain * L, 0.0, 1.0);
      if (effects_.gamma != 1.0) L = std::pow(L, inv_gamma);
      double g = 255.0 * L;
      if (effects_.noise_sigma > 0.0) g += effects_.noise_sigma * noise(rng);
      row[u] = to_grey_level(g);
    }
  }
  return true;
}

void SimulatedCamera::set_scene(const Transform& X_CO, std::int64_t t_ns) noexcept {
  const std::uint64_t s = scene_seq_.load(std::memory_order_relaxed);
  scene_seq_.store(s + 1, std::memory_order_relaxed);  // odd: writing
  std::atomic_thread_fence(std::memory_order_release);
  for (int i = 0; i < 9; ++i)
    scene_X_[static_cast<std::size_t>(i)].store(X_CO.R(i % 3, i / 3), std::memory_order_relaxed);
  for (int i = 0; i < 3; ++i) scene_X_[static_cast<std::size_t>(9 + i)].store(X_CO.p[i], std::memory_order_relaxed);
  scene_t_ns_.store(t_ns, std::memory_order_relaxed);
  scene_seq_.store(s + 2, std::memory_order_release);
}

control::CameraStatus SimulatedCamera::grab(control::GrayFrame& out, std::int64_t /*timeout_ns*/) noexcept {
  if (out.width != K_.width_px || out.height != K_.height_px) return control::CameraStatus::kWrongSize;
  Transform X_CO;
  std::int64_t t_ns = 0;
  std::uint64_t s0 = 0;
  for (;;) {
    s0 = scene_seq_.load(std::memory_order_acquire);
    if (s0 == 0) return control::CameraStatus::kNoFrame;
    if ((s0 & 1U) != 0) continue;
    for (int i = 0; i < 9; ++i)
      X_CO.R(i % 3, i / 3) = scene_X_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
    for (int i = 0; i < 3; ++i) X_CO.p[i] = scene_X_[static_cast<std::size_t>(9 + i)].load(std::memory_order_relaxed);
    t_ns = scene_t_ns_.load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (scene_seq_.load(std::memory_order_relaxed) == s0) break;
  }
  if (have_frame_ && t_ns - last_frame_t_ns_ < period_ns_) return control::CameraStatus::kNoFrame;
  try {
    if (!render(X_CO, next_sequence_, out)) return control::CameraStatus::kWrongSize;
  } catch (...) {
    return control::CameraStatus::kError;
  }
  out.t_ns = t_ns;
  out.sequence = next_sequence_++;
  last_frame_t_ns_ = t_ns;
  have_frame_ = true;
  return control::CameraStatus::kOk;
}

}  // namespace dualarm::hostsim

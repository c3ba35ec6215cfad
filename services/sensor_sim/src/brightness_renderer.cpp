#include "apo/sensor_sim/brightness_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "noise.hpp"
#include "ray_cast.hpp"

namespace apo::sensor_sim {
namespace {

constexpr double kTwoPi = 6.283185307179586;

double shade(double albedo, double ambient, const Eigen::Vector3d& n, const Eigen::Vector3d& l) {
  return albedo * (ambient + (1.0 - ambient) * std::max(0.0, n.dot(l)));
}

detail::PixelRect capsule_rect(const detail::CapsuleS& c, const CameraIntrinsics& k) {
  const Eigen::Vector3f lo = c.a.cwiseMin(c.b) - Eigen::Vector3f::Constant(c.radius);
  const Eigen::Vector3f hi = c.a.cwiseMax(c.b) + Eigen::Vector3f::Constant(c.radius);
  std::vector<Eigen::Vector3d> corners;
  corners.reserve(8);
  for (int i = 0; i < 8; ++i) {
    corners.emplace_back((i & 1) != 0 ? hi.x() : lo.x(), (i & 2) != 0 ? hi.y() : lo.y(),
                         (i & 4) != 0 ? hi.z() : lo.z());
  }
  return detail::project_rect(corners, k);
}

}  // namespace

BrightnessRenderer::BrightnessRenderer(Sensor camera, LightingParams lighting)
    : camera_(std::move(camera)), lighting_(std::move(lighting)) {
  const CameraIntrinsics& k = camera_.intrinsics;
  if (k.width < 1 || k.height < 1 || !(k.fx > 0.0) || !(k.fy > 0.0)) {
    throw std::invalid_argument("BrightnessRenderer: bad camera intrinsics (" +
                                std::to_string(k.width) + " x " + std::to_string(k.height) + ")");
  }
  light_W_ = lighting_.light_direction_W.norm() > 0.0 ? lighting_.light_direction_W.normalized()
                                                      : Eigen::Vector3d::UnitZ();
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  depth_.resize(n);
  radiance_.resize(n);
  surface_.resize(n);
  mask_.assign(n, 0);
}

StaticLayer BrightnessRenderer::render_static(const Scene& scene) const {
  const CameraIntrinsics& k = camera_.intrinsics;
  const detail::PixelRays& rays = detail::cached_rays(k);
  detail::CastGeometry geometry;
  const Pose X_SW = camera_.X_WS.inverse();
  for (std::size_t i = 0; i < scene.objects().size(); ++i) {
    detail::add_object(scene.objects()[i], static_cast<int>(i), X_SW, k, geometry);
  }
  StaticLayer layer;
  layer.width = k.width;
  layer.height = k.height;
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  layer.depth_m.assign(n, std::numeric_limits<float>::infinity());
  std::vector<std::int32_t> surface(n, -1);
  detail::cast(rays, geometry, 0, layer.depth_m.data(), surface.data());

  std::vector<float> plane_radiance(geometry.planes.size());
  for (std::size_t p = 0; p < geometry.planes.size(); ++p) {
    const SceneObject& object = scene.objects()[static_cast<std::size_t>(geometry.plane_object[p])];
    plane_radiance[p] = static_cast<float>(
        shade(object.shape->albedo, lighting_.ambient, geometry.plane_normal_W[p], light_W_));
  }
  layer.radiance.resize(n);
  const auto background = static_cast<float>(lighting_.background);
  for (std::size_t i = 0; i < n; ++i) {
    layer.radiance[i] =
        surface[i] >= 0 ? plane_radiance[static_cast<std::size_t>(surface[i])] : background;
  }
  return layer;
}

int BrightnessRenderer::overlay(const StaticLayer& background, const DynamicScene& dynamic,
                                bool with_shading) {
  const CameraIntrinsics& k = camera_.intrinsics;
  if (background.width != k.width || background.height != k.height) {
    throw std::invalid_argument("BrightnessRenderer: static layer is " +
                                std::to_string(background.width) + " x " +
                                std::to_string(background.height) + ", the camera " +
                                std::to_string(k.width) + " x " + std::to_string(k.height));
  }
  const detail::PixelRays& rays = detail::cached_rays(k);
  const Pose X_SW = camera_.X_WS.inverse();
  const Eigen::Matrix3d R_SW = X_SW.linear();

  detail::CastGeometry geometry;
  for (std::size_t i = 0; i < dynamic.objects.size(); ++i) {
    detail::add_object(dynamic.objects[i], static_cast<int>(i), X_SW, k, geometry);
  }
  std::vector<detail::CapsuleS> capsules;
  std::vector<detail::PixelRect> capsule_rects;
  detail::PixelRect rect = geometry.bounds;
  for (const Capsule& c : dynamic.capsules) {
    const detail::CapsuleS cs{.a = (X_SW * c.a_W).cast<float>(),
                              .b = (X_SW * c.b_W).cast<float>(),
                              .radius = static_cast<float>(c.radius_m)};
    capsules.push_back(cs);
    capsule_rects.push_back(capsule_rect(cs, k));
    rect = detail::unite(rect, capsule_rects.back());
  }
  rect_u0_ = rect.u0;
  rect_u1_ = rect.u1;
  rect_v0_ = rect.v0;
  rect_v1_ = rect.v1;
  if (rect.empty()) {
    return 0;
  }

  // Work on the rectangle only: copy the background's depth there and clear the mask.
  const auto w = static_cast<std::size_t>(k.width);
  const int columns = rect.u1 - rect.u0 + 1;
  const auto span = static_cast<std::size_t>(columns);
  for (int v = rect.v0; v <= rect.v1; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * w + static_cast<std::size_t>(rect.u0);
    std::memcpy(depth_.data() + row, background.depth_m.data() + row, span * sizeof(float));
    std::memset(mask_.data() + row, 0, span);
  }

  detail::cast(rays, geometry, 0, depth_.data(), surface_.data(), mask_.data());
  if (with_shading && !geometry.pieces.empty()) {
    std::vector<float> plane_radiance(geometry.planes.size());
    for (std::size_t p = 0; p < geometry.planes.size(); ++p) {
      const SceneObject& object =
          dynamic.objects[static_cast<std::size_t>(geometry.plane_object[p])];
      plane_radiance[p] = static_cast<float>(
          shade(object.shape->albedo, lighting_.ambient, geometry.plane_normal_W[p], light_W_));
    }
    for (int v = rect.v0; v <= rect.v1; ++v) {
      const std::size_t row = static_cast<std::size_t>(v) * w;
      for (int u = rect.u0; u <= rect.u1; ++u) {
        const std::size_t i = row + static_cast<std::size_t>(u);
        if (mask_[i] != 0) {
          radiance_[i] = plane_radiance[static_cast<std::size_t>(surface_[i])];
        }
      }
    }
  }

  const Eigen::Vector3f light_in_sensor = (R_SW * light_W_).cast<float>();
  const auto ambient = static_cast<float>(lighting_.ambient);
  for (std::size_t c = 0; c < capsules.size(); ++c) {
    const detail::PixelRect& r = capsule_rects[c];
    if (r.empty()) {
      continue;
    }
    const auto albedo = static_cast<float>(dynamic.capsules[c].albedo);
    for (int v = r.v0; v <= r.v1; ++v) {
      const std::size_t row = static_cast<std::size_t>(v) * w;
      const float b = rays.b[static_cast<std::size_t>(v)];
      for (int u = r.u0; u <= r.u1; ++u) {
        const std::size_t i = row + static_cast<std::size_t>(u);
        const Eigen::Vector3f d(rays.a[static_cast<std::size_t>(u)], b, 1.0F);
        float t = 0.0F;
        Eigen::Vector3f n;
        if (detail::intersect_capsule(capsules[c], d, t, n) && t < depth_[i]) {
          depth_[i] = t;
          mask_[i] = 1;
          if (with_shading) {
            radiance_[i] =
                albedo * (ambient + (1.0F - ambient) * std::max(0.0F, n.dot(light_in_sensor)));
          }
        }
      }
    }
  }

  int marked = 0;
  for (int v = rect.v0; v <= rect.v1; ++v) {
    const std::uint8_t* row = mask_.data() + static_cast<std::size_t>(v) * w;
    for (int u = rect.u0; u <= rect.u1; ++u) {
      marked += row[u];
    }
  }
  return marked;
}

double BrightnessRenderer::gain(const FrameSpec& frame) const {
  const LightingParams& l = lighting_;
  double g = 1.0;
  if (l.drift_period_s > 0.0) {
    g += l.drift_amplitude * std::sin(kTwoPi * frame.time_s / l.drift_period_s);
  }
  g += l.flicker_amplitude * std::sin(kTwoPi * l.flicker_frequency_hz * frame.time_s);
  if (l.gain_jitter > 0.0) {
    const std::uint64_t bits =
        detail::pixel_bits(detail::stream_key(frame.seed, 0x4741494EULL), frame.frame_index);
    g += l.gain_jitter * detail::normal16(bits, 0);
  }
  return g;
}

int BrightnessRenderer::count_visible(const StaticLayer& background, const DynamicScene& dynamic) {
  return overlay(background, dynamic, false);
}

int BrightnessRenderer::render(const StaticLayer& background, const DynamicScene& dynamic,
                               const FrameSpec& frame, std::uint8_t* out, std::size_t step) {
  const CameraIntrinsics& k = camera_.intrinsics;
  if (step < static_cast<std::size_t>(k.width)) {
    throw std::invalid_argument("BrightnessRenderer: step " + std::to_string(step) +
                                " is shorter than a row of " + std::to_string(k.width));
  }
  const int visible = overlay(background, dynamic, true);
  const detail::PixelRect rect{.u0 = rect_u0_, .u1 = rect_u1_, .v0 = rect_v0_, .v1 = rect_v1_};

  const auto scale = static_cast<float>(lighting_.exposure * gain(frame));
  const auto sigma = static_cast<float>(lighting_.noise_sigma);
  const std::uint64_t key = detail::stream_key(frame.seed, frame.frame_index);
  const auto& table = detail::normal_table();
  const auto w = static_cast<std::size_t>(k.width);
  for (int v = 0; v < k.height; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * w;
    const float* radiance = background.radiance.data() + row;
    std::uint8_t* dst = out + static_cast<std::size_t>(v) * step;
    const bool in_rect = !rect.empty() && v >= rect.v0 && v <= rect.v1;
    std::uint64_t bits = 0;
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      // One hash gives the noise of four pixels.
      if ((i & 3U) == 0 || u == 0) {
        bits = detail::pixel_bits(key, i >> 2U);
      }
      float r = radiance[u];
      if (in_rect && u >= rect.u0 && u <= rect.u1 && mask_[i] != 0) {
        r = radiance_[i];
      }
      const float noise = sigma * table[(bits >> (16U * (i & 3U))) & 0xFFFFU];
      const float g = std::clamp(scale * r + noise + 0.5F, 0.0F, 255.0F);
      dst[u] = static_cast<std::uint8_t>(g);
    }
  }
  return visible;
}

}  // namespace apo::sensor_sim

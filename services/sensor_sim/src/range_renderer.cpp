#include "apo/sensor_sim/range_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "noise.hpp"
#include "ray_cast.hpp"

namespace apo::sensor_sim {
namespace {

constexpr double kHalfPi = 1.5707963267948966;
constexpr double kSixtyDegrees = 1.0471975511965976;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void check_sensor(const Sensor& sensor) {
  const CameraIntrinsics& k = sensor.intrinsics;
  if (k.width < 1 || k.height < 1 || !(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.cx) ||
      !std::isfinite(k.cy)) {
    throw std::invalid_argument("render_range: bad intrinsics (" + std::to_string(k.width) + " x " +
                                std::to_string(k.height) + ", fx " + std::to_string(k.fx) +
                                ", fy " + std::to_string(k.fy) + ")");
  }
  if (!(sensor.min_range_m >= 0.0) || !(sensor.max_range_m > sensor.min_range_m)) {
    throw std::invalid_argument("render_range: empty range [" + std::to_string(sensor.min_range_m) +
                                ", " + std::to_string(sensor.max_range_m) + "] m");
  }
}

// Marks pixels within `band` (Chebyshev) of a depth edge: a 4-neighbour pair whose clean depths
// differ by more than `jump`, or of which only one has a hit.
std::vector<std::uint8_t> edge_mask(const std::vector<float>& z, int width, int height, float jump,
                                    int band) {
  const auto w = static_cast<std::size_t>(width);
  std::vector<std::uint8_t> edge(z.size(), 0);
  const auto differs = [&](std::size_t i, std::size_t j) {
    const bool hi = !std::isnan(z[i]);
    const bool hj = !std::isnan(z[j]);
    return hi != hj || (hi && std::abs(z[i] - z[j]) > jump);
  };
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + static_cast<std::size_t>(u);
      if (u + 1 < width && differs(i, i + 1)) {
        edge[i] = edge[i + 1] = 1;
      }
      if (v + 1 < height && differs(i, i + w)) {
        edge[i] = edge[i + w] = 1;
      }
    }
  }
  for (int pass = 1; pass < band; ++pass) {
    std::vector<std::uint8_t> grown = edge;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + static_cast<std::size_t>(u);
        if (edge[i] == 0) {
          continue;
        }
        for (int dv = -1; dv <= 1; ++dv) {
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du;
            const int vv = v + dv;
            if (uu >= 0 && uu < width && vv >= 0 && vv < height) {
              grown[static_cast<std::size_t>(vv) * w + static_cast<std::size_t>(uu)] = 1;
            }
          }
        }
      }
    }
    edge.swap(grown);
  }
  return edge;
}

}  // namespace

NoiseParams NoiseParams::none() {
  NoiseParams p;
  p.axial_a_m = 0.0;
  p.axial_b_per_m = 0.0;
  p.axial_grazing_m = 0.0;
  p.lateral_a_px = 0.0;
  p.lateral_b_px = 0.0;
  p.disparity_step_px = 0.0;
  p.max_incidence_rad = kHalfPi;
  p.edge_band_px = 0;
  p.dropout_probability = 0.0;
  return p;
}

double NoiseParams::axial_sigma_m(double z_m, double theta_rad) const {
  double sigma = axial_a_m + axial_b_per_m * (z_m - axial_z0_m) * (z_m - axial_z0_m);
  if (theta_rad > kSixtyDegrees && z_m > 0.0) {
    const double q = theta_rad / std::max(kHalfPi - theta_rad, 1e-6);
    sigma += axial_grazing_m / std::sqrt(z_m) * q * q;
  }
  return sigma;
}

double NoiseParams::lateral_sigma_px(double theta_rad) const {
  return lateral_a_px + lateral_b_px * theta_rad / std::max(kHalfPi - theta_rad, 1e-6);
}

float RangeImageData::depth(int u, int v) const {
  return depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(intrinsics.width) +
                 static_cast<std::size_t>(u)];
}

int RangeImageData::label(int u, int v) const {
  return object_index[static_cast<std::size_t>(v) * static_cast<std::size_t>(intrinsics.width) +
                      static_cast<std::size_t>(u)];
}

bool RangeImageData::is_return(int u, int v) const {
  const float z = depth(u, v);
  return z >= min_depth_m && z <= max_depth_m;
}

std::optional<Eigen::Vector3d> RangeImageData::point_in_sensor(int u, int v) const {
  if (!is_return(u, v)) {
    return std::nullopt;
  }
  const double z = depth(u, v);
  return Eigen::Vector3d(z * (u - intrinsics.cx) / intrinsics.fx,
                         z * (v - intrinsics.cy) / intrinsics.fy, z);
}

std::optional<Eigen::Vector3d> RangeImageData::point_in_world(int u, int v) const {
  if (const auto p = point_in_sensor(u, v)) {
    return X_WS * *p;
  }
  return std::nullopt;
}

std::size_t RangeImageData::return_count() const {
  return static_cast<std::size_t>(std::count_if(depth_m.begin(), depth_m.end(), [&](float z) {
    return z >= min_depth_m && z <= max_depth_m;
  }));
}

RangeImageData render_range(const Scene& scene, const Sensor& sensor, const NoiseParams& noise,
                            std::uint64_t seed) {
  check_sensor(sensor);
  const CameraIntrinsics& k = sensor.intrinsics;
  const detail::PixelRays& rays = detail::cached_rays(k);
  const int width = k.width;
  const int height = k.height;
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);

  // Clean ray cast.
  detail::CastGeometry geometry;
  const Pose X_SW = sensor.X_WS.inverse();
  for (std::size_t i = 0; i < scene.objects().size(); ++i) {
    detail::add_object(scene.objects()[i], static_cast<int>(i), X_SW, k, geometry);
  }
  std::vector<float> clean(n, std::numeric_limits<float>::infinity());
  std::vector<std::int32_t> surface(n, -1);
  detail::cast(rays, geometry, 0, clean.data(), surface.data());

  RangeImageData image;
  image.intrinsics = k;
  image.X_WS = sensor.X_WS;
  image.min_depth_m = static_cast<float>(sensor.min_range_m);
  image.max_depth_m = static_cast<float>(sensor.max_range_m);
  image.object_index.assign(n, -1);
  std::vector<float> theta(n, 0.0F);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
                            static_cast<std::size_t>(u);
      const std::int32_t s = surface[i];
      if (s < 0) {
        clean[i] = kNaN;
        continue;
      }
      const detail::Plane& p = geometry.planes[static_cast<std::size_t>(s)];
      image.object_index[i] =
          static_cast<std::int16_t>(geometry.plane_object[static_cast<std::size_t>(s)]);
      const float cos_theta = -(p.nx * rays.a[static_cast<std::size_t>(u)] +
                                p.ny * rays.b[static_cast<std::size_t>(v)] + p.nz) *
                              rays.inv_length[i];
      theta[i] = std::acos(std::clamp(cos_theta, 0.0F, 1.0F));
    }
  }

  std::vector<std::uint8_t> edges;
  if (noise.edge_band_px > 0) {
    edges =
        edge_mask(clean, width, height, static_cast<float>(noise.edge_jump_m), noise.edge_band_px);
  }
  const bool lateral = noise.lateral_a_px > 0.0 || noise.lateral_b_px > 0.0;
  const bool axial =
      noise.axial_a_m > 0.0 || noise.axial_b_per_m > 0.0 || noise.axial_grazing_m > 0.0;
  const double fb = k.fx * noise.baseline_m;
  const bool quantize = noise.disparity_step_px > 0.0 && fb > 0.0;
  const std::uint64_t key = detail::stream_key(seed, 0x52414E4745ULL);  // "RANGE"

  image.depth_m.assign(n, kNaN);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
                            static_cast<std::size_t>(u);
      if (std::isnan(clean[i]) || theta[i] > noise.max_incidence_rad ||
          (!edges.empty() && edges[i] != 0)) {
        continue;
      }
      const std::uint64_t bits = detail::pixel_bits(key, i);
      if (noise.dropout_probability > 0.0 &&
          detail::uniform16(bits, 3) < noise.dropout_probability) {
        continue;
      }
      std::size_t source = i;
      if (lateral) {
        const double sigma = noise.lateral_sigma_px(theta[i]);
        const int du = static_cast<int>(std::lround(sigma * detail::normal16(bits, 0)));
        const int dv = static_cast<int>(std::lround(sigma * detail::normal16(bits, 1)));
        const int su = std::clamp(u + du, 0, width - 1);
        const int sv = std::clamp(v + dv, 0, height - 1);
        source = static_cast<std::size_t>(sv) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(su);
        // The neighbour's surface must give a return itself: a grazing face would otherwise
        // lend its huge axial noise to this pixel.
        if (std::isnan(clean[source]) || theta[source] > noise.max_incidence_rad) {
          continue;
        }
      }
      double z = clean[source];
      if (axial) {
        z += noise.axial_sigma_m(z, theta[source]) * detail::normal16(bits, 2);
      }
      if (quantize && z > 0.0) {
        const double disparity = fb / z;
        const double q = std::round(disparity / noise.disparity_step_px) * noise.disparity_step_px;
        z = q > 0.0 ? fb / q : std::numeric_limits<double>::infinity();
      }
      if (z >= sensor.min_range_m && z <= sensor.max_range_m) {
        image.depth_m[i] = static_cast<float>(z);
      }
    }
  }
  return image;
}

}  // namespace apo::sensor_sim

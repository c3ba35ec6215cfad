#include "ray_cast.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace apo::sensor_sim::detail {
namespace {

// Rays nearer than this to the sensor plane [m] are treated as behind it.
constexpr double kNearPlaneM = 1e-4;

PixelRect full_image(const CameraIntrinsics& k) {
  return {.u0 = 0, .u1 = k.width - 1, .v0 = 0, .v1 = k.height - 1};
}

// The first hit t > 0 of the ray t * d with the sphere |p - center| = radius.
bool intersect_sphere(const Eigen::Vector3f& center, float radius, const Eigen::Vector3f& d,
                      float& t) {
  const float dd = d.dot(d);
  const float dc = d.dot(center);
  const float disc = dc * dc - dd * (center.dot(center) - radius * radius);
  if (disc < 0.0F) {
    return false;
  }
  t = (dc - std::sqrt(disc)) / dd;
  return t > 0.0F;
}

}  // namespace

PixelRect unite(const PixelRect& a, const PixelRect& b) {
  if (a.empty()) {
    return b;
  }
  if (b.empty()) {
    return a;
  }
  return {.u0 = std::min(a.u0, b.u0),
          .u1 = std::max(a.u1, b.u1),
          .v0 = std::min(a.v0, b.v0),
          .v1 = std::max(a.v1, b.v1)};
}

PixelRays make_rays(const CameraIntrinsics& k) {
  PixelRays rays;
  rays.width = k.width;
  rays.height = k.height;
  rays.a.resize(static_cast<std::size_t>(k.width));
  rays.b.resize(static_cast<std::size_t>(k.height));
  for (int u = 0; u < k.width; ++u) {
    rays.a[static_cast<std::size_t>(u)] = static_cast<float>((u - k.cx) / k.fx);
  }
  for (int v = 0; v < k.height; ++v) {
    rays.b[static_cast<std::size_t>(v)] = static_cast<float>((v - k.cy) / k.fy);
  }
  rays.inv_length.resize(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height));
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const float a = rays.a[static_cast<std::size_t>(u)];
      const float b = rays.b[static_cast<std::size_t>(v)];
      rays.inv_length[static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) +
                      static_cast<std::size_t>(u)] = 1.0F / std::sqrt(a * a + b * b + 1.0F);
    }
  }
  return rays;
}

const PixelRays& cached_rays(const CameraIntrinsics& k) {
  thread_local CameraIntrinsics cached_k{.width = 0, .height = 0};
  thread_local PixelRays cached;
  if (cached_k.width != k.width || cached_k.height != k.height || cached_k.fx != k.fx ||
      cached_k.fy != k.fy || cached_k.cx != k.cx || cached_k.cy != k.cy) {
    cached = make_rays(k);
    cached_k = k;
  }
  return cached;
}

PixelRect project_rect(const std::vector<Eigen::Vector3d>& points_S, const CameraIntrinsics& k) {
  double u_min = std::numeric_limits<double>::infinity();
  double u_max = -u_min;
  double v_min = u_min;
  double v_max = -u_min;
  for (const Eigen::Vector3d& p : points_S) {
    if (p.z() <= kNearPlaneM) {
      return full_image(k);
    }
    const double u = k.fx * p.x() / p.z() + k.cx;
    const double v = k.fy * p.y() / p.z() + k.cy;
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  if (points_S.empty() || u_max < 0.0 || v_max < 0.0 || u_min > k.width - 1.0 ||
      v_min > k.height - 1.0) {
    return {};
  }
  return {.u0 = std::max(0, static_cast<int>(std::floor(u_min))),
          .u1 = std::min(k.width - 1, static_cast<int>(std::ceil(u_max))),
          .v0 = std::max(0, static_cast<int>(std::floor(v_min))),
          .v1 = std::min(k.height - 1, static_cast<int>(std::ceil(v_max)))};
}

void add_object(const SceneObject& object, int object_index, const Pose& X_SW,
                const CameraIntrinsics& k, CastGeometry& geometry) {
  const Pose X_SO = X_SW * object.X_WO;
  const Eigen::Matrix3d R_WO = object.X_WO.linear();
  const Eigen::Matrix3d R_SO = X_SO.linear();
  const Eigen::Vector3d p_SO = X_SO.translation();
  std::vector<Eigen::Vector3d> p_SC;
  for (const ConvexPiece& piece : object.shape->pieces) {
    p_SC.clear();
    for (const Eigen::Vector3d& p_O : piece.vertices_O) {
      p_SC.push_back(X_SO * p_O);
    }
    const PixelRect rect = project_rect(p_SC, k);
    if (rect.empty()) {
      continue;
    }
    PieceRef ref{.first_plane = static_cast<int>(geometry.planes.size()),
                 .plane_count = static_cast<int>(piece.normals_O.size()),
                 .rect = rect};
    for (std::size_t i = 0; i < piece.normals_O.size(); ++i) {
      const Eigen::Vector3d normal = R_SO * piece.normals_O[i];
      const double offset = piece.offsets_m[i] + normal.dot(p_SO);
      geometry.planes.push_back({.nx = static_cast<float>(normal.x()),
                                 .ny = static_cast<float>(normal.y()),
                                 .nz = static_cast<float>(normal.z()),
                                 .c = static_cast<float>(offset)});
      geometry.plane_object.push_back(object_index);
      geometry.plane_normal_W.push_back(R_WO * piece.normals_O[i]);
    }
    geometry.pieces.push_back(ref);
    geometry.bounds = unite(geometry.bounds, rect);
  }
}

std::int64_t cast(const PixelRays& rays, const CastGeometry& geometry, int surface_offset,
                  float* depth, std::int32_t* surface, std::uint8_t* mark) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::int64_t writes = 0;
  const Plane* planes = geometry.planes.data();
  int max_count = 0;
  for (const PieceRef& piece : geometry.pieces) {
    max_count = std::max(max_count, piece.plane_count);
  }
  // Per row, each plane's n . d is nx * a_u + (ny * b_v + nz): the bracket is hoisted.
  std::vector<float> row_term(static_cast<std::size_t>(max_count));
  for (const PieceRef& piece : geometry.pieces) {
    const Plane* first = planes + piece.first_plane;
    const int count = piece.plane_count;
    for (int v = piece.rect.v0; v <= piece.rect.v1; ++v) {
      const float b = rays.b[static_cast<std::size_t>(v)];
      for (int i = 0; i < count; ++i) {
        row_term[static_cast<std::size_t>(i)] = first[i].ny * b + first[i].nz;
      }
      const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(rays.width);
      for (int u = piece.rect.u0; u <= piece.rect.u1; ++u) {
        const float a = rays.a[static_cast<std::size_t>(u)];
        float t_in = 0.0F;
        float t_out = kInf;
        int entry = -1;
        for (int i = 0; i < count; ++i) {
          const Plane& p = first[i];
          const float den = p.nx * a + row_term[static_cast<std::size_t>(i)];
          if (den < 0.0F) {
            const float t = p.c / den;
            if (t > t_in) {
              t_in = t;
              entry = i;
            }
          } else if (den > 0.0F) {
            t_out = std::min(t_out, p.c / den);
          } else if (p.c < 0.0F) {
            t_out = -1.0F;  // parallel to a plane and outside it
          }
        }
        const std::size_t index = row + static_cast<std::size_t>(u);
        if (entry >= 0 && t_in <= t_out && t_in < depth[index]) {
          depth[index] = t_in;
          surface[index] = surface_offset + piece.first_plane + entry;
          if (mark != nullptr) {
            mark[index] = 1;
          }
          ++writes;
        }
      }
    }
  }
  return writes;
}

bool intersect_capsule(const CapsuleS& c, const Eigen::Vector3f& d, float& t, Eigen::Vector3f& n) {
  // Points t d at distance r from the axis line A + s u solve a t^2 - 2 h t + k = 0 (derived from
  // |t d - A|^2 - ((t d - A) . u)^2 / |u|^2 = r^2, multiplied by |u|^2).
  const Eigen::Vector3f u = c.b - c.a;
  const float uu = u.dot(u);
  const float ud = u.dot(d);
  const float ua = u.dot(c.a);
  const float dd = d.dot(d);
  const float r2 = c.radius * c.radius;
  const float qa = dd * uu - ud * ud;
  if (qa > 1e-12F * dd * uu) {
    const float h = d.dot(c.a) * uu - ud * ua;
    const float k = c.a.dot(c.a) * uu - ua * ua - r2 * uu;
    const float disc = h * h - qa * k;
    if (disc < 0.0F) {
      return false;  // the ray misses the infinite cylinder, hence the capsule
    }
    const float t_cyl = (h - std::sqrt(disc)) / qa;
    const float s = (t_cyl * ud - ua) / uu;
    if (s >= 0.0F && s <= 1.0F) {
      if (t_cyl <= 0.0F) {
        return false;
      }
      t = t_cyl;
      n = (t * d - c.a - s * u) / c.radius;
      return true;
    }
    // The ray enters the infinite cylinder beyond an end: it can only enter the capsule through
    // that end's sphere.
    const Eigen::Vector3f& center = s < 0.0F ? c.a : c.b;
    if (!intersect_sphere(center, c.radius, d, t)) {
      return false;
    }
    n = (t * d - center) / c.radius;
    return true;
  }
  // Ray along the axis: the nearer end sphere.
  float ta = 0.0F;
  float tb = 0.0F;
  const bool hit_a = intersect_sphere(c.a, c.radius, d, ta);
  const bool hit_b = intersect_sphere(c.b, c.radius, d, tb);
  if (!hit_a && !hit_b) {
    return false;
  }
  const bool use_a = hit_a && (!hit_b || ta < tb);
  t = use_a ? ta : tb;
  n = (t * d - (use_a ? c.a : c.b)) / c.radius;
  return true;
}

}  // namespace apo::sensor_sim::detail

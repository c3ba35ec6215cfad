#include "apo/recognizer/render.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace apo::recognizer {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

ModelShape::Part part_from_points(const std::vector<Eigen::Vector3d>& points,
                                  const std::string& what) {
  const ConvexHull hull = convex_hull(points);
  if (!(hull.volume_m3 > 0.0) || hull.facets.size() < 4) {
    throw std::invalid_argument(what + " is degenerate (zero volume)");
  }
  ModelShape::Part part;
  for (const int i : hull.extreme_points) {
    part.corners_O.push_back(points[static_cast<std::size_t>(i)]);
  }
  for (const HullFacet& f : hull.facets) {
    part.normals_O.push_back(f.normal);
    part.offsets_m.push_back(f.offset_m);
  }
  return part;
}

struct Window {
  int u0 = 0;
  int v0 = 0;
  int u1 = 0;  // exclusive
  int v1 = 0;
  bool empty() const { return u1 <= u0 || v1 <= v0; }
};

// The pixels the part can cover: the bounding box of its projected corners, one pixel wider; the
// whole image if a corner is at or behind the sensor plane.
Window part_window(const ModelShape::Part& part, const Pose& X_SO, const CameraIntrinsics& k) {
  double u_min = std::numeric_limits<double>::max();
  double v_min = u_min;
  double u_max = -u_min;
  double v_max = -u_min;
  for (const Eigen::Vector3d& p_OC : part.corners_O) {
    const Eigen::Vector3d p_S = X_SO * p_OC;
    if (p_S.z() <= 1e-6) {
      return {0, 0, k.width, k.height};
    }
    const double u = k.fx * p_S.x() / p_S.z() + k.cx;
    const double v = k.fy * p_S.y() / p_S.z() + k.cy;
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  Window w;
  w.u0 = std::max(0, static_cast<int>(std::floor(u_min)) - 1);
  w.v0 = std::max(0, static_cast<int>(std::floor(v_min)) - 1);
  w.u1 = std::min(k.width, static_cast<int>(std::ceil(u_max)) + 2);
  w.v1 = std::min(k.height, static_cast<int>(std::ceil(v_max)) + 2);
  return w;
}

}  // namespace

ModelShape::ModelShape(const ObjectModel& model) : model_id_(model.id) {
  if (model.convex_parts.empty()) {
    ModelShape::Part part = part_from_points(model.shape.vertices_O, "model '" + model.id + "'");
    const ConvexHull hull = convex_hull(model.shape.vertices_O);
    if (std::abs(hull.volume_m3 - model.shape.volume()) > 1e-3 * hull.volume_m3) {
      throw std::invalid_argument("model '" + model.id +
                                  "' has no convex parts and a non-convex shape");
    }
    parts_.push_back(std::move(part));
    return;
  }
  for (const ConvexPart& p : model.convex_parts) {
    parts_.push_back(
        part_from_points(p.vertices_O, "convex part '" + p.name + "' of model '" + model.id + "'"));
  }
}

float ModelView::depth(int u, int v) const {
  return in_window(u, v) ? z_m[static_cast<std::size_t>(at(u, v))] : kNaN;
}

int ModelView::hit_count() const {
  return static_cast<int>(
      std::count_if(z_m.begin(), z_m.end(), [](float z) { return !std::isnan(z); }));
}

ModelView render_model(const ModelShape& shape, const Pose& X_WO, const CameraIntrinsics& k,
                       const Pose& X_WS) {
  const Pose X_OS = X_WO.inverse() * X_WS;
  const Pose X_SO = X_OS.inverse();
  const Eigen::Matrix3d& R_OS = X_OS.linear();
  const Eigen::Vector3d p_OS = X_OS.translation();
  const Eigen::Matrix3f R_WO = X_WO.linear().cast<float>();

  std::vector<Window> windows;
  Window all{k.width, k.height, 0, 0};
  for (const ModelShape::Part& part : shape.parts()) {
    const Window w = part_window(part, X_SO, k);
    windows.push_back(w);
    if (!w.empty()) {
      all.u0 = std::min(all.u0, w.u0);
      all.v0 = std::min(all.v0, w.v0);
      all.u1 = std::max(all.u1, w.u1);
      all.v1 = std::max(all.v1, w.v1);
    }
  }
  ModelView view;
  view.image_width = k.width;
  if (all.empty()) {
    return view;
  }
  view.u0 = all.u0;
  view.v0 = all.v0;
  view.width = all.u1 - all.u0;
  view.height = all.v1 - all.v0;
  const std::size_t n = static_cast<std::size_t>(view.width) * view.height;
  view.z_m.assign(n, kNaN);
  view.normal_W.assign(n, Eigen::Vector3f::Zero());

  struct Plane {
    double a, b, c, num;  // n.d_O = a x + b y + c for d_S = (x, y, 1); num = offset - n.p_OS
  };
  std::vector<Plane> planes;
  for (std::size_t p = 0; p < shape.parts().size(); ++p) {
    const ModelShape::Part& part = shape.parts()[p];
    const Window& w = windows[p];
    if (w.empty()) {
      continue;
    }
    planes.clear();
    for (std::size_t i = 0; i < part.normals_O.size(); ++i) {
      const Eigen::Vector3d& nrm = part.normals_O[i];
      planes.push_back({nrm.dot(R_OS.col(0)), nrm.dot(R_OS.col(1)), nrm.dot(R_OS.col(2)),
                        part.offsets_m[i] - nrm.dot(p_OS)});
    }
    for (int v = w.v0; v < w.v1; ++v) {
      const double y = (v - k.cy) / k.fy;
      for (int u = w.u0; u < w.u1; ++u) {
        const double x = (u - k.cx) / k.fx;
        double t_enter = 0.0;
        double t_exit = std::numeric_limits<double>::max();
        int entered = -1;
        bool miss = false;
        for (std::size_t i = 0; i < planes.size(); ++i) {
          const Plane& pl = planes[i];
          const double den = pl.a * x + pl.b * y + pl.c;
          if (std::abs(den) < 1e-15) {
            if (pl.num < 0.0) {
              miss = true;
              break;
            }
            continue;
          }
          const double t = pl.num / den;
          if (den < 0.0) {
            if (t > t_enter) {
              t_enter = t;
              entered = static_cast<int>(i);
            }
          } else if (t < t_exit) {
            t_exit = t;
          }
          if (t_enter > t_exit) {
            miss = true;
            break;
          }
        }
        if (miss || entered < 0) {
          continue;
        }
        const std::size_t idx = static_cast<std::size_t>(view.at(u, v));
        const float z = static_cast<float>(t_enter);
        if (std::isnan(view.z_m[idx]) || z < view.z_m[idx]) {
          view.z_m[idx] = z;
          view.normal_W[idx] =
              R_WO * part.normals_O[static_cast<std::size_t>(entered)].cast<float>();
        }
      }
    }
  }
  return view;
}

std::vector<float> render_depth(const std::vector<PlacedShape>& objects, const CameraIntrinsics& k,
                                const Pose& X_WS, std::vector<int>* object_index) {
  const std::size_t n = static_cast<std::size_t>(k.width) * k.height;
  std::vector<float> depth(n, kNaN);
  if (object_index != nullptr) {
    object_index->assign(n, -1);
  }
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const ModelView view = render_model(*objects[o].shape, objects[o].X_WO, k, X_WS);
    for (int v = view.v0; v < view.v0 + view.height; ++v) {
      for (int u = view.u0; u < view.u0 + view.width; ++u) {
        const float z = view.z_m[static_cast<std::size_t>(view.at(u, v))];
        const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
        if (!std::isnan(z) && (std::isnan(depth[i]) || z < depth[i])) {
          depth[i] = z;
          if (object_index != nullptr) {
            (*object_index)[i] = static_cast<int>(o);
          }
        }
      }
    }
  }
  return depth;
}

}  // namespace apo::recognizer

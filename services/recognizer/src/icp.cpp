#include "icp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace apo::recognizer::detail {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kDu[4] = {1, -1, 0, 0};
constexpr int kDv[4] = {0, 0, 1, -1};

// The contour rule shared by the observed region and the emulated model: a present pixel with a
// direction in which the next two pixels are both absent (so single missing pixels inside a face
// do not count) and, within `reach` pixels past them (the sensor's missing band), a pixel with a
// return in both captures: the boundary is a depth edge or the difference threshold, which the
// model emulation reproduces, and not a gap of unknown depth, which it cannot.
template <class Present, class Known>
int contour_directions(int u, int v, const Present& present, const Known& known, int reach) {
  int mask = 0;
  for (int d = 0; d < 4; ++d) {
    if (present(u + kDu[d], v + kDv[d]) || present(u + 2 * kDu[d], v + 2 * kDv[d])) {
      continue;
    }
    for (int t = 3; t <= reach; ++t) {
      if (known(u + t * kDu[d], v + t * kDv[d])) {
        mask |= 1 << d;
        break;
      }
    }
  }
  return mask;
}

// The outward direction in W of a contour with direction mask `mask` (image directions +u, -u,
// +v, -v), for a sensor with rotation R_WS.
Eigen::Vector3d outward_in_world(int mask, const Eigen::Matrix3d& R_WS) {
  Eigen::Vector3d ray_in_s = Eigen::Vector3d::Zero();
  for (int d = 0; d < 4; ++d) {
    if ((mask & (1 << d)) != 0) {
      ray_in_s += Eigen::Vector3d(kDu[d], kDv[d], 0.0);
    }
  }
  return ray_in_s.isZero() ? ray_in_s : Eigen::Vector3d((R_WS * ray_in_s).normalized());
}

// True if pixel (u, v) is in the image and has a return in both captures.
bool known_in_both(const DepthImage& pre, const DepthImage& post, int u, int v) {
  if (u < 0 || v < 0 || u >= post.width() || v >= post.height()) {
    return false;
  }
  const int i = v * post.width() + u;
  return pre.is_return(i) && post.is_return(i);
}

double point_segment_distance2(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
  return (a + t * ab - p).squaredNorm();
}

struct Pair {
  Eigen::Vector3d p;  // observed, W
  Eigen::Vector3d q;  // model, W
  Eigen::Vector3d n;  // residual direction
  double sigma;
};

}  // namespace

ObservedSet prepare_observed(const Region& region, const DepthImage& pre, const DepthImage& image,
                             std::vector<ObservedFace> faces, double edge_jump_m,
                             int edge_band_px) {
  ObservedSet o;
  const int w = image.width();
  o.image_width = w;
  o.faces = std::move(faces);
  const std::size_t n = region.pixels.size();
  o.contour.assign(n, 0);
  o.outward_W.assign(n, Eigen::Vector3d::Zero());
  o.face.assign(n, -1);
  if (n == 0) {
    return o;
  }
  int u0 = w, v0 = image.height(), u1 = -1, v1 = -1;
  for (const int i : region.pixels) {
    u0 = std::min(u0, i % w);
    u1 = std::max(u1, i % w);
    v0 = std::min(v0, i / w);
    v1 = std::max(v1, i / w);
  }
  o.u0 = u0;
  o.v0 = v0;
  o.width = u1 - u0 + 1;
  o.height = v1 - v0 + 1;
  o.slot.assign(static_cast<std::size_t>(o.width) * o.height, -1);
  for (std::size_t j = 0; j < n; ++j) {
    const int i = region.pixels[j];
    o.slot[static_cast<std::size_t>((i / w - v0) * o.width + (i % w - u0))] = static_cast<int>(j);
    o.centroid_W += region.points_W[j];
  }
  o.centroid_W /= static_cast<double>(n);
  for (std::size_t f = 0; f < o.faces.size(); ++f) {
    for (const int m : o.faces[f].members) {
      o.face[static_cast<std::size_t>(m)] = static_cast<int>(f);
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    const int i = region.pixels[j];
    const float z = image.depth_m[static_cast<std::size_t>(i)];
    const auto present = [&](int u, int v) {
      const int s = o.point_at(u, v);
      if (s < 0) {
        return false;
      }
      const float zs =
          image.depth_m[static_cast<std::size_t>(region.pixels[static_cast<std::size_t>(s)])];
      return std::abs(zs - z) <= edge_jump_m;
    };
    const auto known = [&](int u, int v) { return known_in_both(pre, image, u, v); };
    const int mask = contour_directions(i % w, i / w, present, known, 2 * edge_band_px + 5);
    o.contour[j] = mask != 0 ? 1 : 0;
    o.outward_W[j] = outward_in_world(mask, image.X_WS.linear());
  }
  return o;
}

IcpResult refine_pose(const Region& region, const ObservedSet& observed, const FaceModel& model,
                      const Pose& X_WO, const FitContext& context, const IcpParams& params) {
  const DepthImage& post = *context.post;
  const DepthImage& pre = *context.pre;
  const CameraIntrinsics& k = post.intrinsics;
  const Pose X_SW = post.X_WS.inverse();
  const Eigen::Matrix3f R_SW = X_SW.linear().cast<float>();
  const float cos_max_incidence = static_cast<float>(std::cos(params.max_incidence_rad));
  IcpResult result;
  result.X_WO = X_WO;
  Pose X = X_WO;
  double best_cost = std::numeric_limits<double>::max();

  std::vector<float> z_pred;
  std::vector<char> observable;
  std::vector<char> edge;
  std::vector<char> contour;
  std::vector<Eigen::Vector3d> edge_normal;
  std::vector<int> edge_of;       // per window pixel: index into model.edges, or -1
  std::vector<double> inset_sum;  // per model edge: sum of its contour pixels' insets
  std::vector<int> inset_count;
  std::vector<Pair> pairs;
  for (int it = 0; it < params.max_iterations; ++it) {
    result.iterations = it + 1;
    const ModelView view = render_model(model.shape, X, k, post.X_WS);
    if (view.width == 0) {
      break;
    }
    const int margin = params.edge_band_px + 3;
    const int wu0 = std::max(0, view.u0 - margin);
    const int wv0 = std::max(0, view.v0 - margin);
    const int wu1 = std::min(k.width, view.u0 + view.width + margin);
    const int wv1 = std::min(k.height, view.v0 + view.height + margin);
    const int ww = wu1 - wu0;
    const int wh = wv1 - wv0;
    const std::size_t wn = static_cast<std::size_t>(ww) * wh;
    const auto at = [&](int u, int v) {
      return static_cast<std::size_t>((v - wv0) * ww + (u - wu0));
    };
    const auto inside = [&](int u, int v) { return u >= wu0 && v >= wv0 && u < wu1 && v < wv1; };

    // The clean depth the sensor would see with the model at X, and where the model would be
    // part of the appeared region.
    z_pred.assign(wn, kNaN);
    observable.assign(wn, 0);
    for (int v = wv0; v < wv1; ++v) {
      for (int u = wu0; u < wu1; ++u) {
        const std::size_t wi = at(u, v);
        const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
        const float z_pre = pre.is_return(static_cast<int>(i)) ? pre.depth_m[i] : kNaN;
        const float z_m = view.depth(u, v);
        if (std::isnan(z_m)) {
          z_pred[wi] = z_pre;
          continue;
        }
        const double s = context.noise.sigma_m(z_m, k.fx);
        const bool in_region = observed.point_at(u, v) >= 0;
        const bool occluded = !in_region && post.is_return(static_cast<int>(i)) &&
                              post.depth_m[i] < z_m - std::max(0.01, 3.0 * s);
        if (occluded) {
          z_pred[wi] = post.depth_m[i];
        } else if (!std::isnan(z_pre) && z_m > z_pre) {
          z_pred[wi] = z_pre;  // hidden behind what was there before
        } else {
          z_pred[wi] = z_m;
          const double tau =
              std::max(params.appear_min_change_m, params.appear_k_sigma * std::sqrt(2.0) * s);
          const Eigen::Vector3f ray_in_s(static_cast<float>((u - k.cx) / k.fx),
                                         static_cast<float>((v - k.cy) / k.fy), 1.0F);
          const float cos_incidence = std::abs(ray_in_s.normalized().dot(
              R_SW * view.normal_W[static_cast<std::size_t>(view.at(u, v))]));
          // As the change mask: a pixel without a return in the pre capture is unknown there,
          // so not part of the appeared region.
          observable[wi] =
              (cos_incidence >= cos_max_incidence && !std::isnan(z_pre) && z_m < z_pre - tau) ? 1
                                                                                              : 0;
        }
      }
    }
    // The sensor's missing band around depth edges.
    edge.assign(wn, 0);
    for (int v = wv0; v < wv1; ++v) {
      for (int u = wu0; u < wu1; ++u) {
        const float z = z_pred[at(u, v)];
        if (std::isnan(z)) {
          continue;
        }
        if (u + 1 < wu1) {
          const float zr = z_pred[at(u + 1, v)];
          if (!std::isnan(zr) && std::abs(zr - z) > params.edge_jump_m) {
            edge[at(u, v)] = edge[at(u + 1, v)] = 1;
          }
        }
        if (v + 1 < wv1) {
          const float zd = z_pred[at(u, v + 1)];
          if (!std::isnan(zd) && std::abs(zd - z) > params.edge_jump_m) {
            edge[at(u, v)] = edge[at(u, v + 1)] = 1;
          }
        }
      }
    }
    // As the simulated sensor: both pixels of a jump have no return, and (band - 1) more around.
    const int band = params.edge_band_px - 1;
    if (params.edge_band_px > 0) {
      std::vector<char> keep = observable;
      for (int v = wv0; v < wv1; ++v) {
        for (int u = wu0; u < wu1; ++u) {
          if (observable[at(u, v)] == 0) {
            continue;
          }
          for (int dv = -band; dv <= band && keep[at(u, v)] != 0; ++dv) {
            for (int du = -band; du <= band; ++du) {
              if (inside(u + du, v + dv) && edge[at(u + du, v + dv)] != 0) {
                keep[at(u, v)] = 0;
                break;
              }
            }
          }
        }
      }
      observable.swap(keep);
    }
    const auto present = [&](int u, int v) { return inside(u, v) && observable[at(u, v)] != 0; };
    const auto known = [&](int u, int v) { return known_in_both(pre, post, u, v); };
    const int reach = 2 * params.edge_band_px + 5;

    // Model contour pixels and their edges' outward normals.
    contour.assign(wn, 0);
    edge_normal.assign(wn, Eigen::Vector3d::Zero());
    edge_of.assign(wn, -1);
    inset_sum.assign(model.edges.size(), 0.0);
    inset_count.assign(model.edges.size(), 0);
    const Pose X_OW = X.inverse();
    for (int v = wv0; v < wv1; ++v) {
      for (int u = wu0; u < wu1; ++u) {
        const std::size_t wi = at(u, v);
        if (observable[wi] == 0 || contour_directions(u, v, present, known, reach) == 0) {
          continue;
        }
        const double z_m = z_pred[wi];
        const Eigen::Vector3d p_OQ = X_OW * (post.X_WS * post.point_in_sensor(u, v, z_m));
        const Eigen::Vector3d normal_in_o =
            X_OW.linear() * view.normal_W[static_cast<std::size_t>(view.at(u, v))].cast<double>();
        double best = std::numeric_limits<double>::max();
        const EdgeSide* nearest = nullptr;
        for (const EdgeSide& e : model.edges) {
          if (e.normal_O.dot(normal_in_o) < 0.99 ||
              std::abs(e.normal_O.dot(p_OQ) - e.offset_m) > 0.003) {
            continue;
          }
          const double d2 = point_segment_distance2(p_OQ, e.a_O, e.b_O);
          if (d2 < best) {
            best = d2;
            nearest = &e;
          }
        }
        // Near a corner the nearest edge is ambiguous (and its choice would turn the fit): such
        // pixels are left out.
        bool corner = false;
        const double corner_m = params.corner_px * z_m / k.fx;
        for (const EdgeSide& e : model.edges) {
          if (nearest == nullptr || &e == nearest || e.normal_O.dot(normal_in_o) < 0.99 ||
              std::abs(e.normal_O.dot(p_OQ) - e.offset_m) > 0.003 ||
              std::abs(e.outward_O.dot(nearest->outward_O)) > 0.9) {
            continue;
          }
          corner = corner || point_segment_distance2(p_OQ, e.a_O, e.b_O) <
                                 std::pow(std::sqrt(best) + corner_m, 2);
        }
        if (nearest != nullptr && !corner) {
          contour[wi] = 1;
          edge_normal[wi] = X.linear() * nearest->outward_O;
          const auto e = static_cast<std::size_t>(nearest - model.edges.data());
          edge_of[wi] = static_cast<int>(e);
          inset_sum[e] += nearest->outward_O.dot(nearest->a_O - p_OQ);
          ++inset_count[e];
        }
      }
    }

    // Pairs.
    pairs.clear();
    int surface_pairs = 0;
    int contour_pairs = 0;
    for (std::size_t j = 0; j < region.pixels.size(); ++j) {
      const int i = region.pixels[j];
      const int u = i % k.width;
      const int v = i / k.width;
      const Eigen::Vector3d& p = region.points_W[j];
      if (inside(u, v) && observable[at(u, v)] != 0) {
        const double z_m = z_pred[at(u, v)];
        const Eigen::Vector3d q = post.X_WS * post.point_in_sensor(u, v, z_m);
        const Eigen::Vector3d n =
            view.normal_W[static_cast<std::size_t>(view.at(u, v))].cast<double>();
        const double sigma = context.noise.sigma_m(z_m, k.fx);
        if (std::abs(n.dot(p - q)) < params.outlier_sigmas * sigma) {
          pairs.push_back({p, q, n, sigma});
          ++surface_pairs;
        }
      }
      if (observed.contour[j] == 0 || observed.face[j] < 0) {
        continue;
      }
      const Eigen::Vector3d& face_n =
          observed.faces[static_cast<std::size_t>(observed.face[j])].normal_W;
      const double z_o = (X_SW * p).z();
      const double footprint = z_o / k.fx;
      const int r = params.contour_search_px;
      double best = std::numeric_limits<double>::max();
      int best_edge = -1;
      for (int dv = -r; dv <= r; ++dv) {
        for (int du = -r; du <= r; ++du) {
          const int uu = u + du;
          const int vv = v + dv;
          if (!inside(uu, vv) || contour[at(uu, vv)] == 0) {
            continue;
          }
          const Eigen::Vector3f& n_m = view.normal_W[static_cast<std::size_t>(view.at(uu, vv))];
          if (n_m.cast<double>().dot(face_n) < 0.9 ||
              edge_normal[at(uu, vv)].dot(observed.outward_W[j]) < 0.5) {
            continue;
          }
          const Eigen::Vector3d q = post.X_WS * post.point_in_sensor(uu, vv, z_pred[at(uu, vv)]);
          const double d2 = (q - p).squaredNorm();
          if (d2 < best) {
            best = d2;
            best_edge = edge_of[at(uu, vv)];
          }
        }
      }
      if (best_edge >= 0 && best < std::pow((r + 1) * footprint, 2)) {
        // The target is the model edge's line moved inward by the mean inset of its rendered
        // contour pixels: the residual then changes smoothly with the pose, not in pixel steps.
        const EdgeSide& e = model.edges[static_cast<std::size_t>(best_edge)];
        const double inset = inset_sum[static_cast<std::size_t>(best_edge)] /
                             inset_count[static_cast<std::size_t>(best_edge)];
        const Eigen::Vector3d n = X.linear() * e.outward_O;
        const Eigen::Vector3d q = X * e.a_O - inset * n;
        pairs.push_back(
            {p, q, n,
             std::max(0.7 * footprint, 3e-4) / std::sqrt(std::max(params.contour_weight, 1e-6))});
        ++contour_pairs;
      }
    }
    result.surface_pairs = surface_pairs;
    result.contour_pairs = contour_pairs;
    if (pairs.size() < 6) {
      break;
    }

    // One Gauss-Newton step of sum w (n . (dT p - q))^2 for a small motion dT of the observed
    // points (centred on the region), with Huber weights.
    const Eigen::Vector3d c = observed.centroid_W;
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    double cost = 0.0;
    for (const Pair& pr : pairs) {
      const Eigen::Vector3d pc = pr.p - c;
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = pc.cross(pr.n);
      J.tail<3>() = pr.n;
      const double res = pr.n.dot(pr.q - pr.p);
      double w = 1.0 / (pr.sigma * pr.sigma);
      const double delta = params.huber_sigmas * pr.sigma;
      if (std::abs(res) > delta) {
        w *= delta / std::abs(res);
      }
      cost += w * res * res;
      H.selfadjointView<Eigen::Upper>().rankUpdate(J, w);
      g += (w * res) * J;
    }
    // The pose the pairs were made at is a candidate answer: the re-association makes the
    // iteration oscillate on small faces (pixel-sized changes of the pair sets), so the pose of
    // the lowest mean cost is kept.
    cost /= static_cast<double>(pairs.size());
    if (cost < best_cost) {
      best_cost = cost;
      result.X_WO = X;
    }
    H.diagonal().array() += 1e-9 * H.trace() / 6.0 + 1e-12;
    Eigen::Matrix<double, 6, 1> x = H.selfadjointView<Eigen::Upper>().ldlt().solve(g);
    // Damped steps after the first third of the iterations, against that oscillation.
    if (3 * it >= params.max_iterations) {
      x *= 3 * it >= 2 * params.max_iterations ? 0.25 : 0.5;
    }
    const Eigen::Vector3d omega = x.head<3>();
    const Eigen::Vector3d tau = x.tail<3>();
    if (!x.allFinite()) {
      break;
    }
    Pose dT = Pose::Identity();
    const double angle = omega.norm();
    if (angle > 0.0) {
      dT.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    }
    // p' = R (p - c) + c + tau
    dT.translation() = c + tau - dT.linear() * c;
    X = dT.inverse() * X;
    X.linear() = Eigen::Quaterniond(X.linear()).normalized().toRotationMatrix();
    if (tau.norm() < params.translation_epsilon_m && angle < params.rotation_epsilon_rad) {
      result.converged = true;
      result.X_WO = X;
      break;
    }
  }
  return result;
}

}  // namespace apo::recognizer::detail

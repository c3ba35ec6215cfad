#include "apo/recognizer/ppf_fitter.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/surface_matching.hpp>

namespace apo::recognizer {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Faces seen more obliquely than this (cosine of the angle between the ray and the normal) give
// no range data worth fitting: the simulated sensor drops them beyond 75 degrees, real ones
// return few, noisy points. Samples and faces beyond it are not expected to be seen.
constexpr double kMinViewCosine = 0.2;

// Ranking the votes looks at every kRankStride-th region point only.
constexpr std::size_t kRankStride = 4;

// Margin [px] of the silhouette's distance map around the region's bounding box.
constexpr int kSilhouetteMarginPx = 40;

// Index of the cell (u, v) of a row-major grid `width` cells wide (u, v >= 0).
std::size_t grid_index(int u, int v, int width) {
  return static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
         static_cast<std::size_t>(u);
}

// ---------------------------------------------------------------------------------------------
// The model's faces

// One face in its own 2D frame: origin_O + x * e1_O + y * e2_O, with the polygon in (x, y).
struct FaceFrame {
  Vector3d normal_O = Vector3d::Zero();
  double offset_m = 0.0;
  Vector3d origin_O = Vector3d::Zero();
  Vector3d e1_O = Vector3d::Zero();
  Vector3d e2_O = Vector3d::Zero();
  std::vector<Vector2d> polygon;
  std::vector<Vector3d> vertices_O;
  Vector3d centroid_O = Vector3d::Zero();
};

FaceFrame face_frame(const Polyhedron& shape, int f) {
  const Face& face = shape.faces[static_cast<std::size_t>(f)];
  FaceFrame frame;
  frame.normal_O = face.normal_O.normalized();
  frame.offset_m = face.offset_m;
  frame.origin_O = frame.normal_O * face.offset_m;
  // Any unit vector not parallel to the normal seeds the in-plane basis.
  const Vector3d seed = std::abs(frame.normal_O.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  frame.e1_O = (seed - seed.dot(frame.normal_O) * frame.normal_O).normalized();
  frame.e2_O = frame.normal_O.cross(frame.e1_O);
  for (const int v : face.loop) {
    const Vector3d& p = shape.vertices_O[static_cast<std::size_t>(v)];
    frame.vertices_O.push_back(p);
    const Vector3d d = p - frame.origin_O;
    frame.polygon.emplace_back(d.dot(frame.e1_O), d.dot(frame.e2_O));
    frame.centroid_O += p / static_cast<double>(face.loop.size());
  }
  return frame;
}

// Crossing-number test; the polygon may be non-convex (the castle's crenellated faces).
bool inside_polygon(const std::vector<Vector2d>& polygon, const Vector2d& q) {
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vector2d& a = polygon[i];
    const Vector2d& b = polygon[j];
    if ((a.y() > q.y()) != (b.y() > q.y())) {
      const double x = a.x() + (q.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (q.x() < x) {
        inside = !inside;
      }
    }
  }
  return inside;
}

// The closest point of a face polygon to p_O, split into the distance across the face's plane
// and the distance along it (zero when p_O projects inside the polygon).
struct Closest {
  /// Signed distance of p_O from the face's plane (along the outward normal).
  double across_m = 0.0;
  /// From the closest point of the polygon to p_O's projection onto the plane (in the plane).
  Vector3d along_O = Vector3d::Zero();
  /// The closest point of the polygon.
  Vector3d point_O = Vector3d::Zero();
  double distance2 = std::numeric_limits<double>::infinity();
};

// `best2`: the squared distance of the best face so far; a face whose plane alone is farther is
// not looked at (distance2 stays infinite).
Closest closest_on_face(const FaceFrame& face, const Vector3d& p_O, double best2) {
  Closest c;
  const double h = face.normal_O.dot(p_O) - face.offset_m;
  if (h * h >= best2) {
    return c;
  }
  c.across_m = h;
  const Vector3d q = p_O - h * face.normal_O;
  const Vector3d d = q - face.origin_O;
  if (inside_polygon(face.polygon, {d.dot(face.e1_O), d.dot(face.e2_O)})) {
    c.point_O = q;
    c.distance2 = h * h;
    return c;
  }
  // The polygon's edges lie in the plane: the closest edge point to q is the closest to p_O.
  double best_along2 = std::numeric_limits<double>::infinity();
  const std::size_t n = face.vertices_O.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vector3d& a = face.vertices_O[i];
    const Vector3d& b = face.vertices_O[(i + 1) % n];
    const Vector3d ab = b - a;
    const double t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const Vector3d e = a + t * ab;
    const double d2 = (q - e).squaredNorm();
    if (d2 < best_along2) {
      best_along2 = d2;
      c.point_O = e;
    }
  }
  c.along_O = q - c.point_O;
  c.distance2 = h * h + best_along2;
  return c;
}

// ---------------------------------------------------------------------------------------------
// The capture

bool is_return(const DepthImage& image, int index) {
  const float z = image.depth_m[static_cast<std::size_t>(index)];
  return std::isfinite(z) && z >= image.min_depth_m && z <= image.max_depth_m;
}

double depth_sigma(const DepthNoise& noise, double z_m, double fx_px) {
  return noise.sigma_m(z_m, fx_px);
}

// The region's points the fit works on, with normals recomputed from the post capture: a plane
// fit (PCA) over the region pixels of a (2 h + 1)^2 window that lie within a ball around the
// point, so that a window reaching over a depth step keeps one side. Every point on the region's
// outline is kept (the outline fixes the pose along the faces); the inside is thinned to
// max_points. A window that is cut (less than 70 % of it on the point's surface: the outline, a
// depth step, missing pixels) or bent (a crease: the fit's smallest spread is not small against
// the next) marks the point as near an edge: those are the points PPF votes with.
struct Cloud {
  std::vector<Vector3d> points_W;
  /// Unit normals towards the sensor; zero where too few neighbours.
  std::vector<Vector3d> normals_W;
  std::vector<char> near_edge;
  /// The number of region pixels each point stands for (1 on the outline, the thinning stride
  /// inside).
  std::vector<double> weights;
};

Cloud region_cloud(const Region& region, const DepthImage& post, int half_window,
                   std::size_t max_points, double sigma_m) {
  Cloud cloud;
  const std::size_t n_all = region.points_W.size();
  const int w = post.width();
  const int h = post.height();
  bool have_pixels =
      region.pixels.size() == n_all && w > 0 && h > 0 &&
      post.depth_m.size() == static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  for (std::size_t i = 0; have_pixels && i < n_all; ++i) {
    have_pixels = region.pixels[i] >= 0 && region.pixels[i] < w * h;
  }
  if (!have_pixels) {
    // No pixel grid to work on: every k-th point with the caller's normals, all of them voting.
    const std::size_t stride = std::max<std::size_t>(1, (n_all + max_points - 1) / max_points);
    for (std::size_t i = 0; i < n_all; i += stride) {
      cloud.points_W.push_back(region.points_W[i]);
      cloud.normals_W.push_back(region.normals_W[i]);
      cloud.near_edge.push_back(1);
      cloud.weights.push_back(static_cast<double>(stride));
    }
    return cloud;
  }
  // Pixel -> point index over the region's bounding box.
  int u0 = w;
  int v0 = h;
  int u1 = -1;
  int v1 = -1;
  for (const int p : region.pixels) {
    u0 = std::min(u0, p % w);
    u1 = std::max(u1, p % w);
    v0 = std::min(v0, p / w);
    v1 = std::max(v1, p / w);
  }
  const int bw = u1 - u0 + 1;
  const int bh = v1 - v0 + 1;
  std::vector<int> index(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), -1);
  for (std::size_t k = 0; k < n_all; ++k) {
    const int p = region.pixels[k];
    index[grid_index(p % w - u0, p / w - v0, bw)] = static_cast<int>(k);
  }
  const auto in_region = [&](int u, int v) {
    return u >= 0 && v >= 0 && u < bw && v < bh && index[grid_index(u, v, bw)] >= 0;
  };
  // The outline: pixels within 2 px of one outside the region.
  std::vector<char> outline(n_all, 0);
  std::size_t n_outline = 0;
  for (std::size_t k = 0; k < n_all; ++k) {
    const int uc = region.pixels[k] % w - u0;
    const int vc = region.pixels[k] / w - v0;
    for (int dv = -2; dv <= 2 && outline[k] == 0; ++dv) {
      for (int du = -2; du <= 2 && outline[k] == 0; ++du) {
        if (!in_region(uc + du, vc + dv)) {
          outline[k] = 1;
        }
      }
    }
    n_outline += static_cast<std::size_t>(outline[k]);
  }
  const std::size_t n_inside = n_all - n_outline;
  const std::size_t budget = max_points > n_outline ? max_points - n_outline : 1;
  const std::size_t stride = std::max<std::size_t>(1, (n_inside + budget - 1) / budget);
  std::vector<std::size_t> chosen;
  std::size_t inside_seen = 0;
  for (std::size_t k = 0; k < n_all; ++k) {
    if (outline[k] != 0 || inside_seen++ % stride == 0) {
      chosen.push_back(k);
      cloud.points_W.push_back(region.points_W[k]);
      cloud.weights.push_back(outline[k] != 0 ? 1.0 : static_cast<double>(stride));
    }
  }
  cloud.normals_W.assign(chosen.size(), Vector3d::Zero());
  cloud.near_edge.assign(chosen.size(), 1);

  const Vector3d eye_W = post.X_WS.translation();
  const Pose X_SW = post.X_WS.inverse();
  const int window = (2 * half_window + 1) * (2 * half_window + 1);
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    const int uc = region.pixels[chosen[k]] % w - u0;
    const int vc = region.pixels[chosen[k]] / w - v0;
    const Vector3d& p0 = cloud.points_W[k];
    // The window's corner is sqrt(2) h pixels of z / fx away, plus the depth noise.
    const double z = (X_SW * p0).z();
    const double radius =
        std::sqrt(2.0) * (half_window + 0.5) * z / post.intrinsics.fx + 4.0 * sigma_m;
    Vector3d sum = Vector3d::Zero();
    Eigen::Matrix3d sum2 = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int v = vc - half_window; v <= vc + half_window; ++v) {
      for (int u = uc - half_window; u <= uc + half_window; ++u) {
        if (!in_region(u, v)) {
          continue;
        }
        const int j = index[grid_index(u, v, bw)];
        const Vector3d d = region.points_W[static_cast<std::size_t>(j)] - p0;
        if (d.squaredNorm() > radius * radius) {
          continue;
        }
        sum += d;
        sum2 += d * d.transpose();
        ++n;
      }
    }
    if (n < 6) {
      continue;
    }
    const Vector3d mean = sum / n;
    const Eigen::Matrix3d cov = sum2 / n - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Vector3d normal = eig.eigenvectors().col(0);
    if (normal.dot(eye_W - p0) < 0.0) {
      normal = -normal;
    }
    cloud.normals_W[k] = normal.normalized();
    const bool cut = n < 0.7 * window;
    const bool bent = eig.eigenvalues()(0) > 0.5 * eig.eigenvalues()(1);
    cloud.near_edge[k] = cut || bent ? 1 : 0;
  }
  return cloud;
}

// The length of the diagonal of the points' extent along their principal axes, each axis from
// the 2nd to the 98th percentile (stray returns do not count).
double robust_extent(const std::vector<Vector3d>& points, const Vector3d& centre) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vector3d& p : points) {
    cov += (p - centre) * (p - centre).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  double extent2 = 0.0;
  std::vector<double> t(points.size());
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      t[i] = eig.eigenvectors().col(axis).dot(points[i] - centre);
    }
    const auto lo = t.begin() + static_cast<std::ptrdiff_t>(0.02 * static_cast<double>(t.size()));
    const auto hi = t.begin() + static_cast<std::ptrdiff_t>(0.98 * static_cast<double>(t.size()));
    std::nth_element(t.begin(), lo, t.end());
    const double low = *lo;
    std::nth_element(t.begin(), hi, t.end());
    extent2 += (*hi - low) * (*hi - low);
  }
  return std::sqrt(extent2);
}

// One point per cubic voxel of `step_m` (the one nearest the voxel's centre), in voxel order.
void voxel_subsample(const std::vector<Vector3d>& points, const std::vector<Vector3d>& normals,
                     double step_m, std::vector<Vector3d>* points_out,
                     std::vector<Vector3d>* normals_out) {
  std::map<std::array<std::int64_t, 3>, std::pair<double, std::size_t>> voxels;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vector3d cell = (points[i] / step_m).array().floor();
    const std::array<std::int64_t, 3> key{static_cast<std::int64_t>(cell.x()),
                                          static_cast<std::int64_t>(cell.y()),
                                          static_cast<std::int64_t>(cell.z())};
    const double d2 = (points[i] - (cell.array() + 0.5).matrix() * step_m).squaredNorm();
    const auto [it, inserted] = voxels.try_emplace(key, d2, i);
    if (!inserted && d2 < it->second.first) {
      it->second = {d2, i};
    }
  }
  points_out->clear();
  normals_out->clear();
  for (const auto& [key, entry] : voxels) {
    points_out->push_back(points[entry.second]);
    normals_out->push_back(normals[entry.second]);
  }
}

// ---------------------------------------------------------------------------------------------
// OpenCV's point clouds: N x 6 CV_32F rows (x, y, z, nx, ny, nz)

cv::Mat to_cv_cloud(const std::vector<Vector3d>& points, const std::vector<Vector3d>& normals,
                    const Vector3d& origin) {
  cv::Mat m(static_cast<int>(points.size()), 6, CV_32F);
  for (std::size_t i = 0; i < points.size(); ++i) {
    float* row = m.ptr<float>(static_cast<int>(i));
    const Vector3d p = points[i] - origin;
    for (int c = 0; c < 3; ++c) {
      row[c] = static_cast<float>(p[c]);
      row[3 + c] = static_cast<float>(normals[i][c]);
    }
  }
  return m;
}

Pose to_pose(const cv::Matx44d& m) {
  Pose X = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      X.matrix()(r, c) = m(r, c);
    }
  }
  // The detector's poses come from quaternions averaged in float and ICP composes small-angle
  // updates: make the rotation exactly orthonormal.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(X.linear(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0.0) {
    U.col(2) *= -1.0;
  }
  X.linear() = U * svd.matrixV().transpose();
  return X;
}

// Rotation by the rotation vector w and translation v, applied about the point c.
Pose increment_about(const Vector3d& w, const Vector3d& v, const Vector3d& c) {
  Pose D = Pose::Identity();
  const double angle = w.norm();
  if (angle > 0.0) {
    D.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  }
  D.translation() = c - D.linear() * c + v;
  return D;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parameters

PpfParams read_ppf_fitter_params(ParamReader& r) {
  PpfParams p;
  const auto positive = [&](std::string_view key, double& v) {
    if (r.read(key, v) && !(v > 0.0)) {
      r.fail(key, "must be positive");
    }
  };
  const auto fraction = [&](std::string_view key, double& v, bool zero_ok) {
    if (r.read(key, v) && !((zero_ok ? v >= 0.0 : v > 0.0) && v <= 1.0)) {
      r.fail(key, zero_ok ? "must be in [0, 1]" : "must be in (0, 1]");
    }
  };
  const auto non_negative = [&](std::string_view key, double& v) {
    if (r.read(key, v) && !(v >= 0.0)) {
      r.fail(key, "must not be negative");
    }
  };
  const auto count = [&](std::string_view key, int& v, int min, int max) {
    if (r.read(key, v) && (v < min || v > max)) {
      r.fail(key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
  };
  positive("train_sample_step_m", p.train_sample_step_m);
  non_negative("train_edge_band_m", p.train_edge_band_m);
  count("max_train_points", p.max_train_points, 10, 100000);
  positive("pair_distance_step_m", p.pair_distance_step_m);
  count("num_angles", p.num_angles, 4, 360);
  positive("scene_sample_step_m", p.scene_sample_step_m);
  positive("min_scene_sample_step_m", p.min_scene_sample_step_m);
  count("max_vote_points", p.max_vote_points, 10, 100000);
  count("min_vote_points", p.min_vote_points, 1, 100000);
  fraction("relative_scene_sample_step", p.relative_scene_sample_step, false);
  count("min_reference_points", p.min_reference_points, 1, 100000);
  fraction("relative_scene_distance", p.relative_scene_distance, false);
  positive("cluster_position_m", p.cluster_position_m);
  positive("cluster_rotation_rad", p.cluster_rotation_rad);
  count("max_hypotheses", p.max_hypotheses, 1, 1000);
  count("turned_hypotheses", p.turned_hypotheses, 0, 1000);
  count("max_refined", p.max_refined, 1, 1000);
  if (r.read("min_refine_score", p.min_refine_score) &&
      !(p.min_refine_score >= 0.0 && p.min_refine_score <= 2.0)) {
    r.fail("min_refine_score", "must be in [0, 2]");
  }
  fraction("accept_fraction", p.accept_fraction, true);
  count("icp_iterations", p.icp_iterations, 0, 10000);
  positive("icp_tolerance", p.icp_tolerance);
  positive("icp_rejection_scale", p.icp_rejection_scale);
  count("icp_levels", p.icp_levels, 1, 10);
  positive("model_sample_step_m", p.model_sample_step_m);
  positive("inlier_sigmas", p.inlier_sigmas);
  non_negative("region_tolerance_m", p.region_tolerance_m);
  non_negative("violation_weight", p.violation_weight);
  count("max_polished", p.max_polished, 1, 100);
  fraction("polish_min_fraction", p.polish_min_fraction, true);
  count("polish_iterations", p.polish_iterations, 0, 1000);
  positive("polish_sample_step_m", p.polish_sample_step_m);
  count("max_region_points", p.max_region_points, 10, 10'000'000);
  non_negative("extent_margin_m", p.extent_margin_m);
  count("normal_window_px", p.normal_window_px, 1, 10);
  if (p.min_vote_points > p.max_vote_points) {
    r.fail("min_vote_points",
           "must not exceed max_vote_points (" + std::to_string(p.max_vote_points) + ")");
  }
  if (p.min_scene_sample_step_m > p.scene_sample_step_m) {
    r.fail("min_scene_sample_step_m", "must not exceed scene_sample_step_m");
  }
  return p;
}

PpfParams ppf_params_from_json(const nlohmann::json& j, const std::string& source) {
  ParamReader reader(j, source);
  const PpfParams p = read_ppf_fitter_params(reader);
  reader.finish();
  return p;
}

// ---------------------------------------------------------------------------------------------
// Model sampling

SurfaceSamples sample_surface(const Polyhedron& shape, double step_m, double edge_band_m) {
  if (!(step_m > 0.0)) {
    throw std::invalid_argument("sample_surface: step must be positive, got " +
                                std::to_string(step_m));
  }
  // Which face lies across each undirected edge, to tell creases from the seams of coplanar
  // faces (the block's top annulus is four trapezoids).
  std::map<std::pair<int, int>, std::array<int, 2>> across;
  for (const Edge& e : shape.edges()) {
    across[{std::min(e.vertices[0], e.vertices[1]), std::max(e.vertices[0], e.vertices[1])}] =
        e.faces;
  }
  SurfaceSamples samples;
  for (int f = 0; f < static_cast<int>(shape.faces.size()); ++f) {
    const FaceFrame face = face_frame(shape, f);
    const std::vector<int>& loop = shape.faces[static_cast<std::size_t>(f)].loop;
    std::vector<std::pair<Vector2d, Vector2d>> creases;
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const int a = loop[i];
      const int b = loop[(i + 1) % loop.size()];
      const auto it = across.find({std::min(a, b), std::max(a, b)});
      int other = -1;
      if (it != across.end()) {
        other = it->second[0] == f ? it->second[1] : it->second[0];
      }
      const Vector3d other_normal_O =
          other >= 0 ? shape.faces[static_cast<std::size_t>(other)].normal_O.normalized()
                     : Vector3d::Zero();
      const bool seam = other_normal_O.dot(face.normal_O) > 1.0 - 1e-6;
      if (!seam) {
        creases.emplace_back(face.polygon[i], face.polygon[(i + 1) % loop.size()]);
      }
    }
    const auto near_crease = [&](const Vector2d& q) {
      for (const auto& [a, b] : creases) {
        const Vector2d ab = b - a;
        const double t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        if ((a + t * ab - q).squaredNorm() <= edge_band_m * edge_band_m) {
          return true;
        }
      }
      return false;
    };
    Vector2d lo = face.polygon.front();
    Vector2d hi = lo;
    for (const Vector2d& q : face.polygon) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    // Grid cells centred in the face's bounding box, so a face gets the same samples however
    // its bounding box falls against the origin.
    const int nx = std::max(1, static_cast<int>(std::round((hi.x() - lo.x()) / step_m)));
    const int ny = std::max(1, static_cast<int>(std::round((hi.y() - lo.y()) / step_m)));
    const double sx = (hi.x() - lo.x()) / nx;
    const double sy = (hi.y() - lo.y()) / ny;
    const std::size_t before = samples.points_O.size();
    for (int iy = 0; iy < ny; ++iy) {
      for (int ix = 0; ix < nx; ++ix) {
        const Vector2d q(lo.x() + (ix + 0.5) * sx, lo.y() + (iy + 0.5) * sy);
        if (!inside_polygon(face.polygon, q) || (edge_band_m > 0.0 && !near_crease(q))) {
          continue;
        }
        samples.points_O.push_back(face.origin_O + q.x() * face.e1_O + q.y() * face.e2_O);
        samples.normals_O.push_back(face.normal_O);
        samples.faces.push_back(f);
      }
    }
    if (samples.points_O.size() == before && edge_band_m <= 0.0) {
      // A sliver narrower than the grid: its vertex mean stands for it.
      samples.points_O.push_back(face.centroid_O);
      samples.normals_O.push_back(face.normal_O);
      samples.faces.push_back(f);
    }
  }
  return samples;
}

// ---------------------------------------------------------------------------------------------
// Scoring and polishing

namespace {

// What the fitter keeps of a model besides its detector.
struct ModelData {
  /// Samples for ICP and scoring, and the finer ones of the polish.
  SurfaceSamples samples;
  SurfaceSamples fine_samples;
  std::vector<FaceFrame> faces;
  std::vector<Eigen::Matrix3d> symmetries;
  /// The diagonal of the model's bounding box [m].
  double diameter_m = 0.0;
};

// The region's silhouette in the post capture: per pixel of a window around the region, the
// distance [px] to the nearest region pixel (0 inside), after a 3 x 3 closing that fills single
// missing pixels and the bands the sensor loses along depth steps inside the region.
struct Silhouette {
  int u0 = 0;
  int v0 = 0;
  int width = 0;
  int height = 0;
  std::vector<float> distance_px;

  bool empty() const { return distance_px.empty(); }

  // The distance at the image point (x, y) [px], bilinear, and its gradient; points beyond the
  // window take the value at its border plus their distance from it.
  double at(double x, double y, Vector2d* gradient) const {
    const double lx = std::clamp(x - u0, 0.0, width - 1.001);
    const double ly = std::clamp(y - v0, 0.0, height - 1.001);
    const int i = static_cast<int>(lx);
    const int j = static_cast<int>(ly);
    const double fx = lx - i;
    const double fy = ly - j;
    const auto d = [&](int a, int b) {
      return static_cast<double>(distance_px[grid_index(a, b, width)]);
    };
    const double d00 = d(i, j);
    const double d10 = d(i + 1, j);
    const double d01 = d(i, j + 1);
    const double d11 = d(i + 1, j + 1);
    double value = (1 - fy) * ((1 - fx) * d00 + fx * d10) + fy * ((1 - fx) * d01 + fx * d11);
    *gradient = {(1 - fy) * (d10 - d00) + fy * (d11 - d01),
                 (1 - fx) * (d01 - d00) + fx * (d11 - d10)};
    const Vector2d beyond(x - u0 - lx, y - v0 - ly);
    if (beyond.squaredNorm() > 0.0) {
      value += beyond.norm();
      *gradient = beyond.normalized();
    }
    return value;
  }
};

Silhouette make_silhouette(const Region& region, const DepthImage& post, int margin_px) {
  Silhouette s;
  const int w = post.width();
  const int h = post.height();
  int u0 = w;
  int v0 = h;
  int u1 = -1;
  int v1 = -1;
  for (const int p : region.pixels) {
    if (p < 0 || p >= w * h) {
      return s;  // no pixel grid: the polish does without the silhouette
    }
    u0 = std::min(u0, p % w);
    u1 = std::max(u1, p % w);
    v0 = std::min(v0, p / w);
    v1 = std::max(v1, p / w);
  }
  if (u1 < u0) {
    return s;
  }
  s.u0 = u0 - margin_px;
  s.v0 = v0 - margin_px;
  s.width = u1 - u0 + 1 + 2 * margin_px;
  s.height = v1 - v0 + 1 + 2 * margin_px;
  cv::Mat inside(s.height, s.width, CV_8U, cv::Scalar(0));
  for (const int p : region.pixels) {
    inside.at<std::uint8_t>(p / w - s.v0, p % w - s.u0) = 255;
  }
  cv::morphologyEx(inside, inside, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat outside;
  cv::bitwise_not(inside, outside);
  cv::Mat distance;
  cv::distanceTransform(outside, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  s.distance_px.assign(distance.begin<float>(), distance.end<float>());
  return s;
}

// Everything a fit works on, built once per fit() call.
struct FitData {
  const DepthImage* post = nullptr;
  Pose X_SW = Pose::Identity();
  DepthNoise noise;
  Cloud cloud;
  /// Per cloud point: how near the model's surface counts as on it [m].
  std::vector<double> tolerance_m;
  Vector3d centre_W = Vector3d::Zero();
  double centre_tolerance_m = 0.0;
  Silhouette silhouette;
};

// A model sample the sensor would see at a pose, and where it lands in the post capture.
struct VisibleSample {
  Vector3d p_W = Vector3d::Zero();
  Vector3d n_W = Vector3d::Zero();
  int pixel = -1;
  double z_m = 0.0;
};

// The samples the sensor sees at X_WO: facing it at less than acos(kMinViewCosine) incidence
// and not behind the model's own surface (a z-buffer of the samples, each splatted over the
// pixels its grid cell covers). Occlusion by other objects is the capture's business (observe).
std::vector<VisibleSample> visible_samples(const SurfaceSamples& samples, const Pose& X_WO,
                                           const FitData& data, double step_m) {
  const DepthImage& post = *data.post;
  const CameraIntrinsics& k = post.intrinsics;
  const Vector3d eye_W = post.X_WS.translation();
  std::vector<VisibleSample> front;
  front.reserve(samples.points_O.size());
  int u0 = k.width;
  int v0 = k.height;
  int u1 = -1;
  int v1 = -1;
  for (std::size_t i = 0; i < samples.points_O.size(); ++i) {
    VisibleSample s;
    s.p_W = X_WO * samples.points_O[i];
    s.n_W = X_WO.linear() * samples.normals_O[i];
    const Vector3d to_eye = eye_W - s.p_W;
    if (s.n_W.dot(to_eye) < kMinViewCosine * to_eye.norm()) {
      continue;
    }
    const Vector3d p_S = data.X_SW * s.p_W;
    if (p_S.z() <= 0.0) {
      continue;
    }
    const int u = static_cast<int>(std::lround(k.fx * p_S.x() / p_S.z() + k.cx));
    const int v = static_cast<int>(std::lround(k.fy * p_S.y() / p_S.z() + k.cy));
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) {
      continue;
    }
    s.pixel = v * k.width + u;
    s.z_m = p_S.z();
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
    front.push_back(s);
  }
  if (front.empty()) {
    return front;
  }
  const int bw = u1 - u0 + 1;
  const int bh = v1 - v0 + 1;
  std::vector<float> zbuffer(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh),
                             std::numeric_limits<float>::infinity());
  for (const VisibleSample& s : front) {
    const int r = std::max(0, static_cast<int>(std::ceil(0.5 * step_m * k.fx / s.z_m)));
    const int u = s.pixel % k.width - u0;
    const int v = s.pixel / k.width - v0;
    for (int dv = std::max(0, v - r); dv <= std::min(bh - 1, v + r); ++dv) {
      for (int du = std::max(0, u - r); du <= std::min(bw - 1, u + r); ++du) {
        float& z = zbuffer[grid_index(du, dv, bw)];
        z = std::min(z, static_cast<float>(s.z_m));
      }
    }
  }
  std::vector<VisibleSample> visible;
  visible.reserve(front.size());
  const double tolerance = std::max(0.002, step_m);
  for (const VisibleSample& s : front) {
    const int u = s.pixel % k.width - u0;
    const int v = s.pixel / k.width - v0;
    if (s.z_m <= zbuffer[grid_index(u, v, bw)] + tolerance) {
      visible.push_back(s);
    }
  }
  return visible;
}

// A region point matched to the model's surface at a pose (see Closest), in W.
struct SurfaceMatch {
  Vector3d point_W = Vector3d::Zero();
  Vector3d normal_W = Vector3d::Zero();
  double across_m = 0.0;
  Vector3d along_W = Vector3d::Zero();
  double distance_m = std::numeric_limits<double>::infinity();
};

// The closest point of the model's surface to every stride-th region point, among the faces the
// sensor sees (a region point can only lie on one of those; matching points to a face seen
// edge-on would let the noise below a face's edge pull the fit sideways).
std::vector<SurfaceMatch> match_surface(const std::vector<FaceFrame>& faces, const Pose& X_WO,
                                        const FitData& data, std::size_t stride = 1) {
  const Pose X_OW = X_WO.inverse();
  const Vector3d eye_O = X_OW * data.post->X_WS.translation();
  std::vector<const FaceFrame*> front;
  for (const FaceFrame& f : faces) {
    const Vector3d to_eye = eye_O - f.centroid_O;
    if (f.normal_O.dot(to_eye) > kMinViewCosine * to_eye.norm()) {
      front.push_back(&f);
    }
  }
  std::vector<SurfaceMatch> matches(data.cloud.points_W.size());
  for (std::size_t i = 0; i < matches.size(); i += stride) {
    const Vector3d p_O = X_OW * data.cloud.points_W[i];
    Closest best;
    const FaceFrame* best_face = nullptr;
    for (const FaceFrame* f : front) {
      const Closest c = closest_on_face(*f, p_O, best.distance2);
      if (c.distance2 < best.distance2) {
        best = c;
        best_face = f;
      }
    }
    if (best_face != nullptr) {
      SurfaceMatch& m = matches[i];
      m.point_W = X_WO * best.point_O;
      m.normal_W = X_WO.linear() * best_face->normal_O;
      m.across_m = best.across_m;
      m.along_W = X_WO.linear() * best.along_O;
      m.distance_m = std::sqrt(best.distance2);
    }
  }
  return matches;
}

// What the capture says about one visible sample.
enum class Observation { kConfirmed, kViolated, kOccluded, kMissing };

Observation observe(const VisibleSample& s, const FitData& data, const PpfParams& params) {
  if (!is_return(*data.post, s.pixel)) {
    return Observation::kMissing;
  }
  const double z_obs = data.post->depth_m[static_cast<std::size_t>(s.pixel)];
  const double tol =
      params.inlier_sigmas * depth_sigma(data.noise, s.z_m, data.post->intrinsics.fx) +
      params.region_tolerance_m;
  if (z_obs > s.z_m + tol) {
    return Observation::kViolated;  // the sensor sees through the hypothesised surface
  }
  if (z_obs < s.z_m - tol) {
    return Observation::kOccluded;
  }
  return Observation::kConfirmed;
}

// How well a pose explains the capture.
struct Evaluation {
  /// explained_fraction * (1 + support), support being the confirmed samples less
  /// violation_weight times the contradicted ones, over both, and at least -1; in [0, 2].
  double score = -std::numeric_limits<double>::infinity();
  /// Share of the region (by area) within tolerance of the model's surface.
  double explained_fraction = 0.0;
  /// Share of confirmed samples among the confirmed and the contradicted ones.
  double confirmed_fraction = 0.0;
  /// RMS distance of the explained region points to the surface [m].
  double rms_m = 0.0;
  /// Confirmed samples among the visible ones the capture is not occluding.
  double inlier_ratio = 0.0;
};

// With a stride, only every stride-th region point is looked at (a quicker, rougher score).
Evaluation evaluate(const ModelData& model, const Pose& X_WO, const FitData& data,
                    const PpfParams& params, std::size_t stride = 1) {
  Evaluation e;
  const std::vector<SurfaceMatch> matches = match_surface(model.faces, X_WO, data, stride);
  double sum2 = 0.0;
  double area = 0.0;
  double explained = 0.0;
  for (std::size_t i = 0; i < matches.size(); i += stride) {
    const double w = data.cloud.weights[i];
    area += w;
    if (matches[i].distance_m <= data.tolerance_m[i]) {
      explained += w;
      sum2 += w * matches[i].distance_m * matches[i].distance_m;
    }
  }
  int confirmed = 0;
  int violated = 0;
  int missing = 0;
  for (const VisibleSample& s :
       visible_samples(model.samples, X_WO, data, params.model_sample_step_m)) {
    switch (observe(s, data, params)) {
      case Observation::kConfirmed:
        ++confirmed;
        break;
      case Observation::kViolated:
        ++violated;
        break;
      case Observation::kMissing:
        ++missing;
        break;
      case Observation::kOccluded:
        break;
    }
  }
  const double told = static_cast<double>(std::max(1, confirmed + violated));
  e.explained_fraction = explained / std::max(1e-12, area);
  e.confirmed_fraction = confirmed / told;
  e.rms_m = explained > 0.0 ? std::sqrt(sum2 / explained) : 0.0;
  e.inlier_ratio = static_cast<double>(confirmed) /
                   static_cast<double>(std::max(1, confirmed + violated + missing));
  // The explained share, scaled by the support in [-1, 1]: a pose that explains nothing scores
  // 0 however few of its samples the capture contradicts, one the capture sees through scores 0
  // however much it explains.
  const double support = std::max(-1.0, (confirmed - params.violation_weight * violated) / told);
  e.score = e.explained_fraction * (1.0 + support);
  return e;
}

// The linearized polish problem at a pose: normal equations of the robust residuals (a rotation
// vector about the region's centre, then a translation) and their robust cost.
struct Linearization {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double cost = 0.0;
};

// The polish's residuals at X_WO:
//   region point -> the model's surface: the distance across the closest face and, for a point
//     beyond the face's outline, the distance along it (one-sided: a point the face covers
//     pulls nothing along it);
//   visible model sample -> the region's silhouette: the distance [px] of its pixel outside the
//     region, where the capture does not show the sample's surface (one-sided too).
// Both silhouette terms count per unit area (a region point on the outline stands for a pixel,
// a sample for sample_step^2) and vanish inside, so the fit settles where the outlines agree,
// along the faces, where point-to-plane terms and ICP cannot tell. Huber weights; a residual
// beyond three tolerances is an outlier (constant cost).
Linearization linearize(const ModelData& model, const Pose& X_WO, const FitData& data,
                        const PpfParams& params) {
  Linearization L;
  const Vector3d& c = data.centre_W;
  const CameraIntrinsics& k = data.post->intrinsics;
  const double pixel_m = (data.X_SW * c).z() / k.fx;
  const double sample_step_m = params.polish_sample_step_m;
  const double sample_weight = (sample_step_m / pixel_m) * (sample_step_m / pixel_m);
  // A residual r that grows with the motion of the model point a (relative to c) along
  // gradient_W: dr = gradient_W . (w x a + v).
  const auto add = [&](const Vector3d& a, const Vector3d& gradient_W, double r, double tol,
                       double weight) {
    const double abs_r = std::abs(r);
    if (abs_r > 3.0 * tol) {
      L.cost += weight * tol * (2.5 * tol);  // the Huber cost at 3 tol
      return;
    }
    const double w = weight * (abs_r <= tol ? 1.0 : tol / abs_r);
    L.cost += weight * (abs_r <= tol ? 0.5 * r * r : tol * (abs_r - 0.5 * tol));
    Eigen::Matrix<double, 6, 1> J;
    J << a.cross(gradient_W), gradient_W;
    L.H += w * J * J.transpose();
    L.g += w * J * r;
  };
  const std::vector<SurfaceMatch> matches = match_surface(model.faces, X_WO, data);
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const SurfaceMatch& m = matches[i];
    if (!std::isfinite(m.distance_m)) {
      continue;
    }
    // The region point is fixed; the model point moves, so the residual shrinks along +n.
    const Vector3d a = m.point_W - c;
    const double tol = data.tolerance_m[i];
    const double weight = data.cloud.weights[i];
    add(a, -m.normal_W, m.across_m, tol, weight);
    const double along = m.along_W.norm();
    if (along > 1e-12) {
      add(a, -m.along_W / along, along, tol, weight);
    }
  }
  if (data.silhouette.empty()) {
    return L;
  }
  for (const VisibleSample& s : visible_samples(model.fine_samples, X_WO, data, sample_step_m)) {
    // Only where the capture does not show the sample's surface: a sample it confirms is fine
    // even off the region (a pixel whose pre capture had no return cannot change), one it
    // occludes cannot be told about.
    const Observation seen = observe(s, data, params);
    if (seen == Observation::kConfirmed || seen == Observation::kOccluded) {
      continue;
    }
    const Vector3d p_S = data.X_SW * s.p_W;
    Vector2d gradient_px;
    const double r_px = data.silhouette.at(k.fx * p_S.x() / p_S.z() + k.cx,
                                           k.fy * p_S.y() / p_S.z() + k.cy, &gradient_px);
    if (r_px <= 0.0) {
      continue;
    }
    Eigen::Matrix<double, 2, 3> projection;
    projection << k.fx / p_S.z(), 0.0, -k.fx * p_S.x() / (p_S.z() * p_S.z()), 0.0, k.fy / p_S.z(),
        -k.fy * p_S.y() / (p_S.z() * p_S.z());
    // The gradient in W [px/m]; as a residual in metres, scaled by the pixel size.
    const Vector3d gradient_W =
        data.X_SW.linear().transpose() * (projection.transpose() * gradient_px);
    const double scale = p_S.z() / k.fx;
    add(s.p_W - c, scale * gradient_W, scale * r_px, data.centre_tolerance_m, sample_weight);
  }
  return L;
}

// The final polish: Levenberg-Marquardt on linearize()'s residuals. A step that raises the cost
// is taken back and the damping raised (the one-sided terms appear and vanish as the outlines
// cross, so plain Gauss-Newton overshoots about the viewing axis).
Pose polish(const ModelData& model, const Pose& X_WO_start, const FitData& data,
            const PpfParams& params) {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  Pose X_WO = X_WO_start;
  Linearization L = linearize(model, X_WO, data, params);
  double lambda = 1e-4;
  for (int iteration = 0; iteration < params.polish_iterations; ++iteration) {
    Matrix6d A = L.H;
    A.diagonal() += lambda * L.H.diagonal() + Matrix6d::Identity().diagonal() * 1e-12;
    const Eigen::Matrix<double, 6, 1> step = A.ldlt().solve(-L.g);
    if (!step.allFinite()) {
      break;
    }
    const Pose X_try = increment_about(step.head<3>(), step.tail<3>(), data.centre_W) * X_WO;
    const Linearization L_try = linearize(model, X_try, data, params);
    if (L_try.cost <= L.cost) {
      X_WO = X_try;
      L = L_try;
      lambda = std::max(1e-6, lambda / 3.0);
      if (step.head<3>().norm() < 1e-5 && step.tail<3>().norm() < 1e-6) {
        break;
      }
    } else {
      lambda *= 8.0;
      if (lambda > 1e6) {
        break;
      }
    }
  }
  return X_WO;
}

// ---------------------------------------------------------------------------------------------
// The stages of fit()

// The region's cloud, tolerances, centre and silhouette; nullopt if too few usable points.
std::optional<FitData> make_fit_data(const Region& region, const FitContext& context,
                                     const PpfParams& params) {
  FitData data;
  data.post = context.post;
  data.X_SW = context.post->X_WS.inverse();
  data.noise = context.noise;
  Region finite = region;
  finite.points_W.clear();
  finite.normals_W.clear();
  finite.pixels.clear();
  const bool with_pixels = region.pixels.size() == region.points_W.size();
  for (std::size_t i = 0; i < region.points_W.size(); ++i) {
    if (region.points_W[i].allFinite() && region.normals_W[i].allFinite()) {
      finite.points_W.push_back(region.points_W[i]);
      finite.normals_W.push_back(region.normals_W[i]);
      if (with_pixels) {
        finite.pixels.push_back(region.pixels[i]);
      }
    }
  }
  if (finite.points_W.size() < 10) {
    return std::nullopt;
  }
  const double fx = data.post->intrinsics.fx;
  double z_mean = 0.0;
  for (const Vector3d& p : finite.points_W) {
    z_mean += (data.X_SW * p).z() / static_cast<double>(finite.points_W.size());
  }
  data.cloud = region_cloud(finite, *data.post, params.normal_window_px,
                            static_cast<std::size_t>(params.max_region_points),
                            depth_sigma(data.noise, z_mean, fx));
  for (const Vector3d& p : data.cloud.points_W) {
    data.centre_W += p / static_cast<double>(data.cloud.points_W.size());
    data.tolerance_m.push_back(params.inlier_sigmas *
                                   depth_sigma(data.noise, (data.X_SW * p).z(), fx) +
                               params.region_tolerance_m);
  }
  data.centre_tolerance_m =
      params.inlier_sigmas * depth_sigma(data.noise, (data.X_SW * data.centre_W).z(), fx) +
      params.region_tolerance_m;
  data.silhouette = make_silhouette(finite, *data.post, kSilhouetteMarginPx);
  return data;
}

// Pose hypotheses from the detector's votes, most voted first, plus the quarter turns of the
// best of them.
std::vector<Pose> vote(cv::ppf_match_3d::PPF3DDetector& detector, const ModelData& model,
                       const FitData& data, const PpfParams& params) {
  // The voting points: points near an edge (as the detector was trained), or all if too few.
  std::vector<Vector3d> edge_points;
  std::vector<Vector3d> edge_normals;
  std::vector<Vector3d> all_points;
  std::vector<Vector3d> all_normals;
  for (std::size_t i = 0; i < data.cloud.points_W.size(); ++i) {
    if (data.cloud.normals_W[i].squaredNorm() > 0.5) {
      all_points.push_back(data.cloud.points_W[i]);
      all_normals.push_back(data.cloud.normals_W[i]);
      if (data.cloud.near_edge[i] != 0) {
        edge_points.push_back(data.cloud.points_W[i]);
        edge_normals.push_back(data.cloud.normals_W[i]);
      }
    }
  }
  const bool use_edges = static_cast<int>(edge_points.size()) >= params.min_vote_points;
  const std::vector<Vector3d>& candidates = use_edges ? edge_points : all_points;
  const std::vector<Vector3d>& candidate_normals = use_edges ? edge_normals : all_normals;
  if (candidates.size() < 3) {
    return {};
  }
  // Matching time grows with the square of the voting points: coarser voxels for a region with
  // many edges (the castle's crenellations) keep it bounded; finer ones for a small region (the
  // end of a standing stick) give it enough votes.
  std::vector<Vector3d> points;
  std::vector<Vector3d> normals;
  double step = params.scene_sample_step_m;
  for (int attempt = 0; attempt < 20; ++attempt) {
    voxel_subsample(candidates, candidate_normals, step, &points, &normals);
    const int n = static_cast<int>(points.size());
    if (n > params.max_vote_points) {
      step *= 1.2;
    } else if (n < params.min_vote_points && step > params.min_scene_sample_step_m) {
      step = std::max(params.min_scene_sample_step_m, step / 1.2);
    } else {
      break;
    }
  }
  // Every reference point casts one pose vote: at least min_reference_points of them.
  const double reference_fraction =
      std::clamp(std::max(params.relative_scene_sample_step,
                          params.min_reference_points / static_cast<double>(points.size())),
                 1e-3, 1.0);
  std::vector<cv::ppf_match_3d::Pose3DPtr> votes;
  try {
    detector.match(to_cv_cloud(points, normals, data.centre_W), votes, reference_fraction,
                   params.relative_scene_distance);
  } catch (const cv::Exception&) {
    return {};  // a degenerate cloud (e.g. every point in one voxel): no votes, no fit
  }

  // Greedy clustering of the votes (most voted first, as OpenCV sorts them): a vote joins the
  // first cluster whose seed pose equals it up to the model's symmetries within the thresholds.
  const Pose T_WC(Eigen::Translation3d(data.centre_W));
  struct Cluster {
    Pose X_WO;
    double votes = 0.0;
  };
  std::vector<Cluster> clusters;
  for (const cv::ppf_match_3d::Pose3DPtr& v : votes) {
    const Pose X_WO = T_WC * to_pose(v->pose);
    if (!is_rigid(X_WO, 1e-6)) {
      continue;
    }
    const auto it = std::find_if(clusters.begin(), clusters.end(), [&](const Cluster& c) {
      const PoseError e = pose_error(c.X_WO, X_WO, model.symmetries);
      return e.translation_m < params.cluster_position_m &&
             e.rotation_rad < params.cluster_rotation_rad;
    });
    if (it != clusters.end()) {
      it->votes += static_cast<double>(v->numVotes);
    } else {
      clusters.push_back({X_WO, static_cast<double>(v->numVotes)});
    }
  }
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const Cluster& a, const Cluster& b) { return a.votes > b.votes; });
  std::vector<Pose> hypotheses;
  for (const Cluster& c : clusters) {
    if (static_cast<int>(hypotheses.size()) >= params.max_hypotheses) {
      break;
    }
    hypotheses.push_back(c.X_WO);
  }

  // Seen from one side, a box-like object shows mostly one plane, whose pairs tell the detector
  // little about the turn about its normal (perception.md 1.3): the best voted hypotheses also
  // enter turned by none, a quarter, a half and three quarters about the region's mean normal,
  // each moved so that the centroid of its visible samples falls on the region's centroid.
  Vector3d mean_normal = Vector3d::Zero();
  for (const Vector3d& n : data.cloud.normals_W) {
    mean_normal += n;
  }
  if (mean_normal.norm() > 1e-9) {
    mean_normal.normalize();
    const std::size_t voted =
        std::min(hypotheses.size(), static_cast<std::size_t>(params.turned_hypotheses));
    for (std::size_t h = 0; h < voted; ++h) {
      const std::vector<VisibleSample> visible =
          visible_samples(model.samples, hypotheses[h], data, params.model_sample_step_m);
      if (visible.empty()) {
        continue;
      }
      Vector3d visible_centre = Vector3d::Zero();
      for (const VisibleSample& s : visible) {
        visible_centre += s.p_W / static_cast<double>(visible.size());
      }
      for (int quarter = 0; quarter <= 3; ++quarter) {
        Pose X = increment_about(mean_normal * (quarter * 0.5 * std::numbers::pi), Vector3d::Zero(),
                                 visible_centre) *
                 hypotheses[h];
        X.pretranslate(data.centre_W - visible_centre);
        hypotheses.push_back(X);
      }
    }
  }
  return hypotheses;
}

// A hypothesis after ICP, with its evaluation.
struct Refined {
  Pose X_WO;
  Evaluation evaluation;
};

// Ranks the hypotheses by a quick score, refines the best max_refined with OpenCV's ICP (the
// model cloud being the samples visible at the hypothesis) until one explains the capture well.
std::vector<Refined> refine(const std::vector<Pose>& hypotheses, const ModelData& model,
                            const FitData& data, const PpfParams& params) {
  std::vector<std::pair<double, std::size_t>> ranked;
  for (std::size_t h = 0; h < hypotheses.size(); ++h) {
    ranked.emplace_back(-evaluate(model, hypotheses[h], data, params, kRankStride).score, h);
  }
  std::stable_sort(ranked.begin(), ranked.end());
  // The best always; the others only if their quick score reaches min_refine_score (ICP rarely
  // turns a hypothesis that explains little into a good one, and the wrong models' fits stay
  // cheap).
  std::size_t keep = 1;
  while (keep < ranked.size() && static_cast<int>(keep) < params.max_refined &&
         -ranked[keep].first >= params.min_refine_score) {
    ++keep;
  }
  ranked.resize(std::min(keep, ranked.size()));
  // ICP's scene: the region's points with a normal, at the model samples' density.
  std::vector<Vector3d> scene_points;
  std::vector<Vector3d> scene_normals;
  for (std::size_t i = 0; i < data.cloud.points_W.size(); ++i) {
    if (data.cloud.normals_W[i].squaredNorm() > 0.5) {
      scene_points.push_back(data.cloud.points_W[i]);
      scene_normals.push_back(data.cloud.normals_W[i]);
    }
  }
  std::vector<Vector3d> icp_points;
  std::vector<Vector3d> icp_normals;
  voxel_subsample(scene_points, scene_normals, params.model_sample_step_m, &icp_points,
                  &icp_normals);
  const cv::Mat scene = to_cv_cloud(icp_points, icp_normals, data.centre_W);
  const Pose T_WC(Eigen::Translation3d(data.centre_W));
  cv::ppf_match_3d::ICP icp(params.icp_iterations, static_cast<float>(params.icp_tolerance),
                            static_cast<float>(params.icp_rejection_scale), params.icp_levels);

  std::vector<Refined> refined;
  for (const auto& entry : ranked) {
    const Pose& X_WO_vote = hypotheses[entry.second];
    const Evaluation e_vote = evaluate(model, X_WO_vote, data, params);
    Refined r{X_WO_vote, e_vote};
    if (params.icp_iterations > 0 && scene.rows >= 10) {
      const std::vector<VisibleSample> visible =
          visible_samples(model.samples, X_WO_vote, data, params.model_sample_step_m);
      if (visible.size() >= 10) {
        std::vector<Vector3d> points;
        std::vector<Vector3d> normals;
        for (const VisibleSample& s : visible) {
          points.push_back(s.p_W);
          normals.push_back(s.n_W);
        }
        double residual = 0.0;
        cv::Matx44d delta = cv::Matx44d::eye();
        try {
          icp.registerModelToScene(to_cv_cloud(points, normals, data.centre_W), scene, residual,
                                   delta);
        } catch (const cv::Exception&) {
          delta = cv::Matx44d::eye();  // keep the vote
        }
        const Pose X_WO = T_WC * to_pose(delta) * T_WC.inverse() * X_WO_vote;
        // ICP on a view of a single plane is free to slide along it: keep the vote if ICP made
        // it worse.
        if (is_rigid(X_WO, 1e-6)) {
          const Evaluation e_icp = evaluate(model, X_WO, data, params);
          if (e_icp.score > e_vote.score) {
            r = {X_WO, e_icp};
          }
        }
      }
    }
    refined.push_back(r);
    if (r.evaluation.explained_fraction >= params.accept_fraction &&
        r.evaluation.confirmed_fraction >= params.accept_fraction) {
      break;
    }
  }
  return refined;
}

// Polishes the best max_polished distinct refined poses (polished poses tell right from nearly
// right better than rough ones do); the best polished one, or the best refined one if none is
// worth polishing.
Refined polish_best(std::vector<Refined> refined, const ModelData& model, const FitData& data,
                    const PpfParams& params) {
  std::stable_sort(refined.begin(), refined.end(), [](const Refined& a, const Refined& b) {
    return a.evaluation.score > b.evaluation.score;
  });
  Refined best = refined.front();
  if (params.polish_iterations <= 0) {
    return best;
  }
  bool polished_any = false;
  std::vector<Pose> started;
  for (const Refined& r : refined) {
    if (static_cast<int>(started.size()) >= params.max_polished) {
      break;
    }
    // A pose that explains little of the region is no candidate: the recognizer rejects it,
    // polished or not (this keeps the fits of the wrong models cheap).
    if (r.evaluation.explained_fraction < params.polish_min_fraction ||
        r.evaluation.confirmed_fraction < params.polish_min_fraction) {
      continue;
    }
    const bool duplicate = std::any_of(started.begin(), started.end(), [&](const Pose& p) {
      const PoseError d = pose_error(p, r.X_WO, model.symmetries);
      return d.translation_m < 0.003 && d.rotation_rad < 0.05;
    });
    if (duplicate) {
      continue;
    }
    started.push_back(r.X_WO);
    const Pose X_WO = polish(model, r.X_WO, data, params);
    if (!is_rigid(X_WO, 1e-6)) {
      continue;
    }
    const Evaluation e = evaluate(model, X_WO, data, params);
    if (!polished_any || e.score > best.evaluation.score) {
      best = {X_WO, e};
      polished_any = true;
    }
  }
  return best;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct PpfFitter::TrainedModel {
  std::unique_ptr<cv::ppf_match_3d::PPF3DDetector> detector;
  ModelData data;
  int train_points = 0;
  double training_time_s = 0.0;
};

PpfFitter::PpfFitter(const PpfParams& params) : params_(params) {}

PpfFitter::~PpfFitter() = default;

void PpfFitter::prepare(const ModelLibrary& models) {
  for (const std::string& id : models.ids()) {
    if (!models_.contains(id)) {
      training_time_s_ += trained(models.get(id)).training_time_s;
    }
  }
}

std::optional<PpfFitter::TrainingInfo> PpfFitter::training_info(std::string_view model_id) const {
  const auto it = models_.find(model_id);
  if (it == models_.end()) {
    return std::nullopt;
  }
  return TrainingInfo{.points = it->second->train_points, .time_s = it->second->training_time_s};
}

PpfFitter::TrainedModel& PpfFitter::trained(const ObjectModel& model) {
  if (const auto it = models_.find(model.id); it != models_.end()) {
    return *it->second;
  }
  const auto start = std::chrono::steady_clock::now();
  auto m = std::make_unique<TrainedModel>();
  ModelData& d = m->data;
  d.symmetries = model.symmetries;
  for (int f = 0; f < static_cast<int>(model.shape.faces.size()); ++f) {
    d.faces.push_back(face_frame(model.shape, f));
  }
  d.samples = sample_surface(model.shape, params_.model_sample_step_m);
  d.fine_samples = sample_surface(model.shape, params_.polish_sample_step_m);
  d.diameter_m = model.shape.bounds().diagonal().norm();

  // Training time grows with the square of the hash buckets' lengths: a large model (a table)
  // is sampled coarser, so that no model has more than max_train_points samples.
  double step = params_.train_sample_step_m;
  double band = params_.train_edge_band_m;
  SurfaceSamples train = sample_surface(model.shape, step, band);
  while (static_cast<int>(train.points_O.size()) > params_.max_train_points) {
    step *= 1.25;
    band *= 1.25;
    train = sample_surface(model.shape, step, band);
  }
  if (train.points_O.size() < 3) {
    train = sample_surface(model.shape, step);  // a model too small for the band
  }
  m->train_points = static_cast<int>(train.points_O.size());
  // OpenCV ties the pair distance quantum to its voxel size, both relative to the diagonal of
  // the trained cloud's bounding box.
  Eigen::AlignedBox3d box;
  for (const Vector3d& p : train.points_O) {
    box.extend(p);
  }
  const double relative_step =
      std::min(1.0, params_.pair_distance_step_m / std::max(1e-9, box.diagonal().norm()));
  m->detector = std::make_unique<cv::ppf_match_3d::PPF3DDetector>(relative_step, relative_step,
                                                                  params_.num_angles);
  m->detector->trainModel(to_cv_cloud(train.points_O, train.normals_O, Vector3d::Zero()));
  // OpenCV's pose clustering compares only the rotation angles of two poses, not their axes, and
  // averages quaternions across symmetric poses: with zero thresholds every vote stays its own
  // pose, and vote() clusters them aware of the model's symmetries.
  m->detector->setSearchParams(1e-12, 1e-12, false);
  m->training_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return *models_.emplace(model.id, std::move(m)).first->second;
}

std::optional<FitResult> PpfFitter::fit(const Region& region, const ObjectModel& model,
                                        const FitContext& context) {
  if (context.post == nullptr) {
    throw std::invalid_argument("PpfFitter::fit: context.post is null");
  }
  if (region.normals_W.size() != region.points_W.size()) {
    throw std::invalid_argument("PpfFitter::fit: the region has " +
                                std::to_string(region.points_W.size()) + " points but " +
                                std::to_string(region.normals_W.size()) + " normals");
  }
  if (!(context.post->intrinsics.fx > 0.0 && context.post->intrinsics.fy > 0.0) ||
      context.post->depth_m.size() != static_cast<std::size_t>(context.post->width()) *
                                          static_cast<std::size_t>(context.post->height())) {
    throw std::invalid_argument(
        "PpfFitter::fit: the post capture is not a " + std::to_string(context.post->width()) +
        " x " + std::to_string(context.post->height()) + " image with positive focal lengths");
  }
  TrainedModel& tm = trained(model);
  const std::optional<FitData> data = make_fit_data(region, context, params_);
  if (!data) {
    return std::nullopt;
  }
  // A region wider than the model cannot be it.
  if (robust_extent(data->cloud.points_W, data->centre_W) >
      tm.data.diameter_m + params_.extent_margin_m) {
    return std::nullopt;
  }
  const std::vector<Pose> hypotheses = vote(*tm.detector, tm.data, *data, params_);
  if (hypotheses.empty()) {
    return std::nullopt;
  }
  const Refined best =
      polish_best(refine(hypotheses, tm.data, *data, params_), tm.data, *data, params_);
  FitResult result;
  result.model_id = model.id;
  result.X_WO = best.X_WO;
  result.rms_m = best.evaluation.rms_m;
  result.inlier_ratio = best.evaluation.inlier_ratio;
  result.score = best.evaluation.score;
  return result;
}

}  // namespace apo::recognizer

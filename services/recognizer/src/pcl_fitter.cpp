#include "apo/recognizer/pcl_fitter.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "face_model.hpp"
#include "icp.hpp"

namespace apo::recognizer {
namespace {

using detail::FaceGroup;
using detail::FaceModel;
using detail::ObservedFace;
using detail::ObservedSet;

constexpr double kPi = 3.14159265358979323846;

// Crossing-number test of p against a simple polygon.
bool inside_polygon(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& n) {
  const Eigen::Vector3d a =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(a).normalized();
}

Pose make(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  X.translation() = t;
  return X;
}

// Single-face hypotheses: face f of the region on group g of the model.
void single_face_hypotheses(const ObservedFace& f, const std::vector<Eigen::Vector3d>& points,
                            const FaceGroup& g, const PclFitterParams& p, std::vector<Pose>& out) {
  const Eigen::Matrix3d R0 =
      Eigen::Quaterniond::FromTwoVectors(g.normal_O, f.normal_W).toRotationMatrix();
  const Eigen::Vector3d a1 = any_perpendicular(f.normal_W);
  const Eigen::Vector3d a2 = f.normal_W.cross(a1);
  // The face's points (every k-th, at most ~150) in the plane's 2D frame about its centroid.
  std::vector<Eigen::Vector2d> obs;
  const std::size_t stride = std::max<std::size_t>(1, f.members.size() / 150);
  for (std::size_t i = 0; i < f.members.size(); i += stride) {
    const Eigen::Vector3d d = points[static_cast<std::size_t>(f.members[i])] - f.centroid_W;
    obs.emplace_back(d.dot(a1), d.dot(a2));
  }
  std::vector<std::vector<Eigen::Vector2d>> polys;
  for (const std::vector<Eigen::Vector3d>& polygon_in_o : g.polygons_O) {
    std::vector<Eigen::Vector2d> poly;
    for (const Eigen::Vector3d& v : polygon_in_o) {
      const Eigen::Vector3d w = R0 * (v - g.centroid_O);
      poly.emplace_back(w.dot(a1), w.dot(a2));
    }
    polys.push_back(std::move(poly));
  }
  // The fraction of the face's points inside the model face turned by psi; stops counting (and
  // returns a lower bound) once the fraction cannot reach min_inside_fraction.
  const int allowed_misses =
      static_cast<int>(std::floor((1.0 - p.min_inside_fraction) * static_cast<double>(obs.size())));
  const auto inside_fraction = [&](double psi) {
    const double c = std::cos(psi);
    const double s = std::sin(psi);
    int in = 0;
    int misses = 0;
    for (const Eigen::Vector2d& q : obs) {
      // Rotating the model by psi is rotating the observed points by -psi.
      const Eigen::Vector2d r(c * q.x() + s * q.y(), -s * q.x() + c * q.y());
      bool hit = false;
      for (const auto& poly : polys) {
        if (inside_polygon(r, poly)) {
          hit = true;
          break;
        }
      }
      if (hit) {
        ++in;
      } else if (++misses > allowed_misses) {
        return static_cast<double>(in) / static_cast<double>(obs.size());
      }
    }
    return static_cast<double>(in) / static_cast<double>(obs.size());
  };
  const int n = std::max(8, static_cast<int>(std::lround(2.0 * kPi / p.in_plane_step_rad)));
  const double step = 2.0 * kPi / n;
  std::vector<double> coarse(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    coarse[static_cast<std::size_t>(i)] = inside_fraction(i * step);
  }
  for (int i = 0; i < n; ++i) {
    const double fi = coarse[static_cast<std::size_t>(i)];
    const double prev = coarse[static_cast<std::size_t>((i + n - 1) % n)];
    // The start of a peak or plateau (a face smaller than the model's fits over a range of
    // angles).
    if (fi < p.min_inside_fraction || fi <= prev + 1e-9) {
      continue;
    }
    int end = i;  // last coarse sample of the plateau
    while (end - i < n - 1 && coarse[static_cast<std::size_t>((end + 1) % n)] >= fi - 1e-9) {
      ++end;
    }
    if (coarse[static_cast<std::size_t>((end + 1) % n)] > fi + 1e-9) {
      continue;  // still rising: not a peak
    }
    // Refine between the neighbours of the plateau: the centre of the best fine plateau.
    constexpr int kFine = 8;
    double best = -1.0;
    double lo = 0.0;
    double hi = 0.0;
    for (int j = -kFine; j <= (end - i + 1) * kFine; ++j) {
      const double psi = i * step + j * step / kFine;
      const double fj = inside_fraction(psi);
      if (fj > best + 1e-9) {
        best = fj;
        lo = hi = psi;
      } else if (std::abs(fj - best) <= 1e-9 && psi - hi <= step / kFine + 1e-12) {
        hi = psi;
      }
    }
    const double psi = 0.5 * (lo + hi);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(psi, f.normal_W).toRotationMatrix() * R0;
    out.push_back(make(R, f.centroid_W - R * g.centroid_O));
  }
}

// Two-face hypothesis: faces f1, f2 on groups g1, g2 (same angle between their normals).
Pose pair_hypothesis(const ObservedFace& f1, const ObservedFace& f2, const FaceGroup& g1,
                     const FaceGroup& g2) {
  const Eigen::Vector3d m3 = g1.normal_O.cross(g2.normal_O).normalized();
  const Eigen::Vector3d n3 = f1.normal_W.cross(f2.normal_W).normalized();
  const Eigen::Matrix3d H = g1.normal_O * f1.normal_W.transpose() +
                            g2.normal_O * f2.normal_W.transpose() + m3 * n3.transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  const Eigen::Vector3d n1 = R * g1.normal_O;
  const Eigen::Vector3d n2 = R * g2.normal_O;
  const Eigen::Vector3d u = n1.cross(n2).normalized();
  Eigen::Matrix3d A;
  A.row(0) = n1.transpose();
  A.row(1) = n2.transpose();
  A.row(2) = u.transpose();
  const double w1 = f1.area_m2;
  const double w2 = f2.area_m2;
  const double along = ((f1.centroid_W - R * g1.centroid_O).dot(u) * w1 +
                        (f2.centroid_W - R * g2.centroid_O).dot(u) * w2) /
                       (w1 + w2);
  const Eigen::Vector3d b(f1.offset_m - g1.offset_m, f2.offset_m - g2.offset_m, along);
  return make(R, A.colPivHouseholderQr().solve(b));
}

bool same_pose(const Pose& a, const Pose& b, const ObjectModel& model) {
  const PoseError e = symmetric_pose_error(model, a, b);
  return e.translation_m < 0.002 && e.rotation_rad < 0.05;
}

}  // namespace

PclFitterParams read_pcl_fitter_params(ParamReader& r) {
  PclFitterParams p;
  const auto positive = [&](std::string_view key, double& v) {
    if (r.read(key, v) && !(v > 0.0)) {
      r.fail(key, "must be positive");
    }
  };
  const auto at_least = [&](std::string_view key, int& v, int min) {
    if (r.read(key, v) && v < min) {
      r.fail(key, "must be at least " + std::to_string(min));
    }
  };
  positive("plane_distance_sigmas", p.plane_distance_sigmas);
  at_least("min_face_points", p.min_face_points, 3);
  at_least("max_faces", p.max_faces, 1);
  at_least("ransac_iterations", p.ransac_iterations, 1);
  positive("max_normal_angle_rad", p.max_normal_angle_rad);
  at_least("max_seed_faces", p.max_seed_faces, 1);
  positive("min_area_ratio", p.min_area_ratio);
  positive("max_area_ratio", p.max_area_ratio);
  if (p.max_area_ratio < p.min_area_ratio) {
    r.fail("max_area_ratio", "must not be below min_area_ratio");
  }
  positive("in_plane_step_rad", p.in_plane_step_rad);
  if (r.read("min_inside_fraction", p.min_inside_fraction) &&
      !(p.min_inside_fraction > 0.0 && p.min_inside_fraction <= 1.0)) {
    r.fail("min_inside_fraction", "must be in (0, 1]");
  }
  positive("pair_angle_tolerance_rad", p.pair_angle_tolerance_rad);
  at_least("max_refined", p.max_refined, 1);
  if (r.read("refine_score_margin", p.refine_score_margin) && !(p.refine_score_margin >= 0.0)) {
    r.fail("refine_score_margin", "must not be negative");
  }
  at_least("icp_screen_iterations", p.icp_screen_iterations, 1);
  at_least("icp_max_iterations", p.icp_max_iterations, 1);
  positive("icp_translation_epsilon_m", p.icp_translation_epsilon_m);
  positive("icp_rotation_epsilon_rad", p.icp_rotation_epsilon_rad);
  at_least("contour_search_px", p.contour_search_px, 1);
  positive("contour_weight", p.contour_weight);
  positive("huber_sigmas", p.huber_sigmas);
  positive("edge_jump_m", p.edge_jump_m);
  at_least("edge_band_px", p.edge_band_px, 0);
  if (r.read("max_incidence_rad", p.max_incidence_rad) &&
      !(p.max_incidence_rad > 0.0 && p.max_incidence_rad <= kPi / 2.0)) {
    r.fail("max_incidence_rad", "must be in (0, pi/2]");
  }
  positive("appear_k_sigma", p.appear_k_sigma);
  if (r.read("appear_min_change_m", p.appear_min_change_m) && !(p.appear_min_change_m >= 0.0)) {
    r.fail("appear_min_change_m", "must not be negative");
  }
  return p;
}

struct PclFaceFitter::Impl {
  std::map<std::string, std::unique_ptr<FaceModel>, std::less<>> models;
  // The last region's faces and contours: fit() is called once per candidate model on the same
  // region.
  std::vector<int> cached_pixels;
  std::vector<Eigen::Vector3d> cached_first_last;
  ObservedSet observed;

  const FaceModel& model(const ObjectModel& m) {
    auto it = models.find(m.id);
    if (it == models.end() || it->second->model != &m) {
      it = models.insert_or_assign(m.id, std::make_unique<FaceModel>(m)).first;
    }
    return *it->second;
  }
};

PclFaceFitter::PclFaceFitter(PclFitterParams params)
    : params_(params), impl_(std::make_unique<Impl>()) {}

PclFaceFitter::~PclFaceFitter() = default;

void PclFaceFitter::prepare(const ModelLibrary& models) {
  for (const std::string& id : models.ids()) {
    impl_->model(models.get(id));
  }
}

std::optional<FitResult> PclFaceFitter::fit(const Region& region, const ObjectModel& model,
                                            const FitContext& context) {
  if (context.post == nullptr || context.pre == nullptr) {
    throw std::invalid_argument("PclFaceFitter::fit: the context lacks a capture");
  }
  const PclFitterParams& p = params_;
  const FaceModel& fm = impl_->model(model);
  const std::vector<Eigen::Vector3d> first_last =
      region.points_W.empty()
          ? std::vector<Eigen::Vector3d>{}
          : std::vector<Eigen::Vector3d>{region.points_W.front(), region.points_W.back()};
  if (impl_->cached_pixels != region.pixels || impl_->cached_first_last != first_last) {
    const detail::FaceSegmentationParams fp{.plane_distance_sigmas = p.plane_distance_sigmas,
                                            .min_face_points = p.min_face_points,
                                            .max_faces = p.max_faces,
                                            .ransac_iterations = p.ransac_iterations,
                                            .max_normal_angle_rad = p.max_normal_angle_rad};
    impl_->observed =
        detail::prepare_observed(region, *context.pre, *context.post,
                                 detail::segment_faces(region, *context.post, context.noise, fp),
                                 p.edge_jump_m, p.edge_band_px);
    impl_->cached_pixels = region.pixels;
    impl_->cached_first_last = first_last;
  }
  const ObservedSet& observed = impl_->observed;
  const std::vector<ObservedFace>& faces = observed.faces;
  if (faces.empty()) {
    return std::nullopt;
  }

  std::vector<Pose> hypotheses;
  const std::size_t seeds =
      std::min<std::size_t>(faces.size(), static_cast<std::size_t>(p.max_seed_faces));
  for (std::size_t i = 0; i < seeds; ++i) {
    for (const FaceGroup& g : fm.groups) {
      const double ratio = faces[i].area_m2 / g.area_m2;
      if (ratio >= p.min_area_ratio && ratio <= p.max_area_ratio) {
        single_face_hypotheses(faces[i], region.points_W, g, p, hypotheses);
      }
    }
  }
  for (std::size_t i = 0; i < faces.size(); ++i) {
    for (std::size_t j = i + 1; j < faces.size(); ++j) {
      const double angle =
          std::acos(std::clamp(faces[i].normal_W.dot(faces[j].normal_W), -1.0, 1.0));
      if (angle < 0.4) {
        continue;  // (nearly) parallel: no rotation from the pair
      }
      for (const FaceGroup& g1 : fm.groups) {
        if (faces[i].area_m2 > p.max_area_ratio * g1.area_m2) {
          continue;
        }
        for (const FaceGroup& g2 : fm.groups) {
          if (&g1 == &g2 || faces[j].area_m2 > p.max_area_ratio * g2.area_m2) {
            continue;
          }
          const double model_angle = std::acos(std::clamp(g1.normal_O.dot(g2.normal_O), -1.0, 1.0));
          if (std::abs(model_angle - angle) <= p.pair_angle_tolerance_rad) {
            hypotheses.push_back(pair_hypothesis(faces[i], faces[j], g1, g2));
          }
        }
      }
    }
  }
  // Merge hypotheses equal up to the model's symmetries.
  std::vector<Pose> unique;
  for (const Pose& h : hypotheses) {
    if (std::none_of(unique.begin(), unique.end(),
                     [&](const Pose& u) { return same_pose(u, h, model); })) {
      unique.push_back(h);
    }
  }
  if (unique.empty()) {
    return std::nullopt;
  }
  std::vector<FitResult> ranked;
  ranked.reserve(unique.size());
  for (const Pose& h : unique) {
    ranked.push_back(score_pose(region, model, h, context));
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const FitResult& a, const FitResult& b) { return a.score > b.score; });

  const detail::IcpParams ip{.max_iterations = p.icp_max_iterations,
                             .translation_epsilon_m = p.icp_translation_epsilon_m,
                             .rotation_epsilon_rad = p.icp_rotation_epsilon_rad,
                             .contour_search_px = p.contour_search_px,
                             .contour_weight = p.contour_weight,
                             .huber_sigmas = p.huber_sigmas,
                             .edge_jump_m = p.edge_jump_m,
                             .edge_band_px = p.edge_band_px,
                             .max_incidence_rad = p.max_incidence_rad,
                             .appear_k_sigma = p.appear_k_sigma,
                             .appear_min_change_m = p.appear_min_change_m};
  // The best few hypotheses (not far below the best) get a short refinement; the best of
  // those is refined to convergence.
  std::vector<FitResult> candidates;
  std::vector<Pose> refined;
  detail::IcpParams short_ip = ip;
  short_ip.max_iterations = std::min(ip.max_iterations, p.icp_screen_iterations);
  for (const FitResult& h : ranked) {
    if (static_cast<int>(refined.size()) >= p.max_refined ||
        h.score < ranked.front().score - p.refine_score_margin) {
      break;
    }
    const detail::IcpResult icp =
        detail::refine_pose(region, observed, fm, h.X_WO, context, short_ip);
    // Two hypotheses that converge to the same pose count once.
    if (std::any_of(refined.begin(), refined.end(),
                    [&](const Pose& r) { return same_pose(r, icp.X_WO, model); })) {
      continue;
    }
    refined.push_back(icp.X_WO);
    FitResult r = score_pose(region, model, icp.X_WO, context);
    candidates.push_back(r.score >= h.score ? r : h);  // a refinement that made it worse is dropped
  }
  if (candidates.empty()) {
    return std::nullopt;
  }
  const auto top =
      std::max_element(candidates.begin(), candidates.end(),
                       [](const FitResult& a, const FitResult& b) { return a.score < b.score; });
  FitResult best = *top;
  if (ip.max_iterations > short_ip.max_iterations) {
    const detail::IcpResult icp = detail::refine_pose(region, observed, fm, best.X_WO, context, ip);
    const FitResult r = score_pose(region, model, icp.X_WO, context);
    if (r.score >= best.score) {
      best = r;
    }
  }
  return best;
}

}  // namespace apo::recognizer

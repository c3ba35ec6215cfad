#include "apo/recognizer/recognizer.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

namespace apo::recognizer {
namespace {

Eigen::Vector3d centroid(const Region& r) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : r.points_W) {
    c += p;
  }
  return r.points_W.empty() ? c : Eigen::Vector3d(c / static_cast<double>(r.points_W.size()));
}

std::string describe(const FitResult& f) {
  std::ostringstream s;
  s.precision(3);
  s << f.model_id << " (score " << f.score << ", inlier ratio " << f.inlier_ratio << ", rms "
    << f.rms_m * 1000.0 << " mm)";
  return s.str();
}

// Whether point p (in the plane of `face`) lies inside the face's polygon: the winding of the
// polygon's edges around p, in the plane.
bool inside_face(const FacePolygon& face, const Eigen::Vector3d& p) {
  double winding = 0.0;
  const std::size_t n = face.vertices_W.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = face.vertices_W[i] - p;
    const Eigen::Vector3d b = face.vertices_W[(i + 1) % n] - p;
    winding += std::atan2(a.cross(b).dot(face.normal_W), a.dot(b));
  }
  return std::abs(winding) > 3.14159265358979323846;
}

Eigen::Vector3d polygon_centroid(const FacePolygon& face) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : face.vertices_W) {
    c += v;
  }
  return c / static_cast<double>(face.vertices_W.size());
}

// Whether the faces overlap, tested on points of `a` (its centroid, and points a quarter of the
// way from each vertex to the centroid) projected onto b's plane.
bool overlap(const FacePolygon& a, const FacePolygon& b) {
  const Eigen::Vector3d c = polygon_centroid(a);
  std::vector<Eigen::Vector3d> samples{c};
  for (const Eigen::Vector3d& v : a.vertices_W) {
    samples.push_back(0.75 * v + 0.25 * c);
  }
  return std::any_of(samples.begin(), samples.end(), [&](const Eigen::Vector3d& p) {
    return inside_face(b, p - (b.normal_W.dot(p) - b.offset_m) * b.normal_W);
  });
}

struct Contact {
  int face = -1;
  const FacePolygon* environment = nullptr;
  double area_m2 = 0.0;
};

// Faces of the model at X_WO that lie on an opposite environment face within the tolerances,
// largest first.
std::vector<Contact> contacts(const ObjectModel& model, const Pose& X_WO,
                              const std::vector<FacePolygon>& environment,
                              const RecognitionParams& p) {
  std::vector<Contact> out;
  const std::vector<FacePolygon> faces = model.shape.faces_in_world(X_WO);
  const double cos_tol = std::cos(p.settle_angle_rad);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const FacePolygon& mf = faces[f];
    for (const FacePolygon& e : environment) {
      if (mf.normal_W.dot(e.normal_W) > -cos_tol) {
        continue;
      }
      bool near = true;
      for (const Eigen::Vector3d& v : mf.vertices_W) {
        near = near && std::abs(e.normal_W.dot(v) - e.offset_m) <= p.settle_distance_m;
      }
      if (!near) {
        continue;
      }
      if (overlap(mf, e) || overlap(e, mf)) {
        out.push_back({static_cast<int>(f), &e, model.shape.face_area(static_cast<int>(f))});
      }
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Contact& a, const Contact& b) { return a.area_m2 > b.area_m2; });
  return out;
}

// X_WO rotated by R about the point c (in W).
Pose rotated_about(const Pose& X_WO, const Eigen::Matrix3d& R, const Eigen::Vector3d& c) {
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = c - R * c;
  return T * X_WO;
}

}  // namespace

std::pair<Pose, int> settle_pose(const ObjectModel& model, const Pose& X_WO,
                                 const Eigen::Vector3d& pivot_W, const WorldModel& world,
                                 const std::string& instance_id, const ModelLibrary& models,
                                 const RecognitionParams& params) {
  if (!(params.settle_distance_m > 0.0)) {
    return {X_WO, 0};
  }
  std::vector<FacePolygon> environment;
  for (const ObjectInstance& o : world.objects) {
    if (o.instance_id == instance_id) {
      continue;
    }
    for (FacePolygon& f : models.get(o.model_id).shape.faces_in_world(o.X_WO)) {
      environment.push_back(std::move(f));
    }
  }
  Pose X = X_WO;
  const std::vector<Contact> first = contacts(model, X, environment, params);
  if (first.empty()) {
    return {X, 0};
  }
  // The largest contact: the face turned parallel to the environment face's plane, then moved
  // onto it.
  const FacePolygon& e1 = *first[0].environment;
  {
    const FacePolygon f = model.shape.face_in_world(first[0].face, X);
    X = rotated_about(
        X, Eigen::Quaterniond::FromTwoVectors(f.normal_W, -e1.normal_W).toRotationMatrix(),
        pivot_W);
    const Eigen::Vector3d c1 = polygon_centroid(model.shape.face_in_world(first[0].face, X));
    X = Pose(Eigen::Translation3d(-(e1.normal_W.dot(c1) - e1.offset_m) * e1.normal_W)) * X;
  }
  // A second contact not parallel to it: turned about the first contact's normal, then moved
  // along the part of its normal perpendicular to the first, so the first stays.
  for (const Contact& c2 : contacts(model, X, environment, params)) {
    const FacePolygon& e2 = *c2.environment;
    const Eigen::Vector3d& n1 = e1.normal_W;
    if (std::abs(e2.normal_W.dot(n1)) > std::cos(0.5)) {
      continue;
    }
    const FacePolygon f = model.shape.face_in_world(c2.face, X);
    const Eigen::Vector3d a = (f.normal_W - f.normal_W.dot(n1) * n1).normalized();
    const Eigen::Vector3d b = (-e2.normal_W + e2.normal_W.dot(n1) * n1).normalized();
    const double angle = std::atan2(a.cross(b).dot(n1), a.dot(b));
    X = rotated_about(X, Eigen::AngleAxisd(angle, n1).toRotationMatrix(), pivot_W);
    const Eigen::Vector3d c = polygon_centroid(model.shape.face_in_world(c2.face, X));
    const Eigen::Vector3d m = (e2.normal_W - e2.normal_W.dot(n1) * n1);
    // Move along m so that e2.normal . c' = e2.offset: (n2 . m) t = offset - n2 . c.
    const double t = (e2.offset_m - e2.normal_W.dot(c)) / e2.normal_W.dot(m);
    X = Pose(Eigen::Translation3d(t * m)) * X;
    return {X, 2};
  }
  return {X, 1};
}

Pose closest_equivalent(const ObjectModel& model, const Pose& X_WO, const Pose& X_WO_reference) {
  const Eigen::Matrix3d R_ref_T = X_WO_reference.linear().transpose();
  Pose best = X_WO;
  double best_angle = rotation_angle(R_ref_T * X_WO.linear());
  for (const Eigen::Matrix3d& S : model.symmetries) {
    const Eigen::Matrix3d R = X_WO.linear() * S;
    if (const double angle = rotation_angle(R_ref_T * R); angle < best_angle - 1e-9) {
      best_angle = angle;
      best.linear() = R;
    }
  }
  return best;
}

Region merge_appeared(const std::vector<Region>& regions, double radius_m) {
  Region merged;
  if (regions.empty()) {
    return merged;
  }
  merged = regions[0];
  const Eigen::Vector3d c0 = centroid(regions[0]);
  for (std::size_t i = 1; i < regions.size(); ++i) {
    const Region& r = regions[i];
    if (r.kind != Region::Kind::kAppeared || (centroid(r) - c0).norm() > radius_m) {
      continue;
    }
    merged.pixels.insert(merged.pixels.end(), r.pixels.begin(), r.pixels.end());
    merged.points_W.insert(merged.points_W.end(), r.points_W.begin(), r.points_W.end());
    merged.normals_W.insert(merged.normals_W.end(), r.normals_W.begin(), r.normals_W.end());
    merged.area_px += r.area_px;
  }
  return merged;
}

Recognizer::Recognizer(const ModelLibrary& models, const Workcell& workcell, Fitter& fitter,
                       RecognizerConfig config)
    : models_(models), workcell_(workcell), fitter_(fitter), config_(std::move(config)) {
  for (const std::string& id : models_.ids()) {
    shapes_.emplace(id, std::make_unique<ModelShape>(models_.get(id)));
  }
}

const ModelShape& Recognizer::shape(const std::string& model_id) const {
  const auto it = shapes_.find(model_id);
  if (it == shapes_.end()) {
    throw InputError("unknown model '" + model_id + "'");
  }
  return *it->second;
}

void Recognizer::check_world(const WorldModel& world) const {
  const std::vector<std::string> problems = world.validate(models_);
  if (!problems.empty()) {
    throw InputError("world model of segment " + std::to_string(world.segment_id) + ": " +
                     problems.front());
  }
}

std::vector<std::string> Recognizer::check_initial(const DepthImage& initial,
                                                   const WorldModel& world) const {
  check_capture(initial, "initial");
  check_world(world);
  std::vector<PlacedShape> placed;
  for (const ObjectInstance& o : world.objects) {
    placed.push_back({&shape(o.model_id), o.X_WO});
  }
  std::vector<int> index;
  const std::vector<float> depth = render_depth(placed, initial.intrinsics, initial.X_WS, &index);
  std::vector<int> inliers(world.objects.size(), 0);
  std::vector<int> violations(world.objects.size(), 0);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (index[i] < 0 || !initial.is_return(static_cast<int>(i))) {
      continue;
    }
    const double z_m = depth[i];
    const double z_o = initial.depth_m[i];
    const double tau = 3.0 * config_.noise.sigma_m(z_m, initial.intrinsics.fx);
    if (std::abs(z_o - z_m) <= tau) {
      ++inliers[static_cast<std::size_t>(index[i])];
    } else if (z_o > z_m + tau) {
      ++violations[static_cast<std::size_t>(index[i])];
    }
  }
  std::vector<std::string> problems;
  for (std::size_t o = 0; o < world.objects.size(); ++o) {
    const int n = inliers[o] + violations[o];
    if (n < config_.recognition.min_visible_px) {
      continue;  // out of view or hidden
    }
    const double ratio = static_cast<double>(inliers[o]) / n;
    if (ratio < config_.recognition.min_inlier_ratio) {
      std::ostringstream s;
      s.precision(3);
      s << "the initial capture contradicts '" << world.objects[o].instance_id
        << "' at its a priori pose (inlier ratio " << ratio << " over " << n << " pixels)";
      problems.push_back(s.str());
    }
  }
  return problems;
}

std::vector<Candidate> Recognizer::candidates(const WorldModel& pre_world, const DepthImage& pre,
                                              const ChangeMask& mask) const {
  std::set<std::string, std::less<>> fixed;
  for (const PlacedObject& f : workcell_.fixed_objects) {
    fixed.insert(f.instance_id);
  }
  std::vector<Candidate> left;
  std::vector<Candidate> out_of_view;
  std::set<std::string, std::less<>> out_of_view_models;
  const CameraIntrinsics& k = pre.intrinsics;
  for (const ObjectInstance& o : pre_world.objects) {
    if (fixed.count(o.instance_id) != 0) {
      continue;
    }
    const ModelView view = render_model(shape(o.model_id), o.X_WO, k, pre.X_WS);
    int in_image = 0;
    int confirmed = 0;
    int vanished = 0;
    for (int v = view.v0; v < view.v0 + view.height; ++v) {
      for (int u = view.u0; u < view.u0 + view.width; ++u) {
        const float z_m = view.z_m[static_cast<std::size_t>(view.at(u, v))];
        if (std::isnan(z_m) || z_m < pre.min_depth_m || z_m > pre.max_depth_m) {
          continue;
        }
        ++in_image;
        const int i = v * k.width + u;
        if (!pre.is_return(i) || std::abs(pre.depth_m[static_cast<std::size_t>(i)] - z_m) >
                                     3.0 * config_.noise.sigma_m(z_m, k.fx)) {
          continue;
        }
        ++confirmed;
        if (mask.label[static_cast<std::size_t>(i)] == ChangeMask::kVanished) {
          ++vanished;
        }
      }
    }
    if (in_image < config_.recognition.min_visible_px) {
      // Out of view: any instance of a model will do, so the first one (in world order) stands
      // for all of them (the workcell lists parts in the order they are used).
      if (out_of_view_models.insert(o.model_id).second) {
        out_of_view.push_back({o.instance_id, o.model_id, false, 0});
      }
    } else if (confirmed > 0 && vanished >= config_.recognition.min_vanished_fraction * confirmed) {
      left.push_back({o.instance_id, o.model_id, true, vanished});
    }
  }
  std::stable_sort(left.begin(), left.end(), [](const Candidate& a, const Candidate& b) {
    return a.vanished_px > b.vanished_px;
  });
  // One candidate per model: an object that left its place before one out of view.
  std::vector<Candidate> result;
  std::set<std::string, std::less<>> models;
  for (const std::vector<Candidate>* list : {&left, &out_of_view}) {
    for (const Candidate& c : *list) {
      if (models.insert(c.model_id).second) {
        result.push_back(c);
      }
    }
  }
  return result;
}

Recognition Recognizer::recognize(std::uint64_t segment_id, const DepthImage& pre,
                                  const DepthImage& post, const WorldModel& pre_world) {
  check_capture(pre, "pre");
  check_capture(post, "post");
  check_same_sensor(pre, post);
  check_world(pre_world);

  Recognition r;
  const ChangeMask mask = change_mask(pre, post, config_.noise, config_.difference);
  std::vector<Region> regions = extract_regions(mask, pre, post, config_.noise, config_.difference);
  std::vector<Region> appeared;
  for (Region& region : regions) {
    if (region.kind == Region::Kind::kAppeared) {
      appeared.push_back(std::move(region));
    } else {
      ++r.vanished_regions;
    }
  }
  r.appeared_regions = static_cast<int>(appeared.size());
  r.candidates = candidates(pre_world, pre, mask);
  if (r.candidates.empty()) {
    r.error =
        "no movable object could have been manipulated (none out of view, none left its "
        "place)";
    return r;
  }
  if (appeared.empty()) {
    r.error = "nothing appeared in the post capture of segment " + std::to_string(segment_id) +
              " (" + std::to_string(r.vanished_regions) + " vanished regions)";
    return r;
  }
  double radius_m = 0.0;
  for (const Candidate& c : r.candidates) {
    const Eigen::AlignedBox3d b = models_.get(c.model_id).shape.bounds();
    radius_m = std::max(radius_m, (b.max() - b.min()).norm());
  }
  const Region region = merge_appeared(appeared, radius_m);

  std::optional<std::size_t> best;
  for (const Candidate& c : r.candidates) {
    const ObjectModel& model = models_.get(c.model_id);
    FitContext context;
    context.pre = &pre;
    context.post = &post;
    context.pre_world = &pre_world;
    context.instance_id = c.instance_id;
    if (const ObjectInstance* o = pre_world.find(c.instance_id)) {
      context.X_WO_pre = o->X_WO;
    }
    context.noise = config_.noise;
    context.seed = segment_id;
    const std::optional<FitResult> fit = fitter_.fit(region, model, context);
    if (!fit) {
      continue;
    }
    FitResult scored = score_pose(region, model, fit->X_WO, context);
    r.fits.push_back(scored);
    if (!best || scored.score > r.fits[*best].score) {
      best = r.fits.size() - 1;
    }
  }
  if (!best) {
    r.error = "no candidate model could be fitted to the appeared region (" +
              std::to_string(region.points_W.size()) + " points)";
    return r;
  }
  FitResult fit = r.fits[*best];
  if (fit.score < config_.recognition.min_score ||
      fit.inlier_ratio < config_.recognition.min_inlier_ratio) {
    r.error = "no candidate model explains the appeared region; best: " + describe(fit);
    return r;
  }
  const auto chosen = std::find_if(r.candidates.begin(), r.candidates.end(),
                                   [&](const Candidate& c) { return c.model_id == fit.model_id; });
  r.instance_id = chosen->instance_id;
  r.X_WO_fitted = fit.X_WO;
  {
    const ObjectModel& model = models_.get(fit.model_id);
    const auto [X_settled, n] = settle_pose(model, fit.X_WO, centroid(region), pre_world,
                                            r.instance_id, models_, config_.recognition);
    if (n > 0) {
      FitContext context;
      context.pre = &pre;
      context.post = &post;
      context.pre_world = &pre_world;
      context.noise = config_.noise;
      const FitResult settled = score_pose(region, model, X_settled, context);
      if (settled.score >= fit.score - config_.recognition.settle_score_tolerance) {
        fit = settled;
        r.settled_contacts = n;
      }
    }
  }
  if (const ObjectInstance* before = pre_world.find(r.instance_id); before != nullptr) {
    fit.X_WO = closest_equivalent(models_.get(fit.model_id), fit.X_WO, before->X_WO);
  }
  r.fit = fit;

  WorldModel world = pre_world;
  world.segment_id = segment_id;
  world.phase = WorldPhase::kPost;
  world.manipulated_instance_id = r.instance_id;
  for (ObjectInstance& o : world.objects) {
    o.observed = false;
    if (o.instance_id == r.instance_id) {
      // Exactly rigid, whatever rounding the fitter's rotation carries.
      o.X_WO = make_pose(fit.X_WO.translation(), Eigen::Quaterniond(fit.X_WO.linear()));
      o.fit_rms_m = fit.rms_m;
      o.fit_inlier_ratio = std::clamp(fit.inlier_ratio, 0.0, 1.0);
      o.observed = true;
    }
  }
  r.post = std::move(world);
  return r;
}

}  // namespace apo::recognizer

#include "apo/relation_classifier/identification.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <tuple>
#include <utility>

#include "apo/relation_classifier/polygon.hpp"
#include "face_pair.hpp"

namespace apo::relation_classifier {
namespace {

using detail::PlaneFrame;
using detail::Triangle2;
using Eigen::AlignedBox3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Distances below this are equal [m]; ends of touching intervals are merged within it.
constexpr double kLengthEpsilon = 1e-9;
// Candidate lateral directions closer than this cosine (0.5 deg) are one.
constexpr double kSameDirectionCosine = 0.99996;

// A contact's identity: which faces touch.
using ContactKey = std::tuple<int, std::string, int>;

ContactKey key_of(const ContactPair& c) {
  return {c.manipulated_face, c.environment_instance_id, c.environment_face};
}

std::set<ContactKey> keys_of(const std::vector<ContactPair>& contacts) {
  std::set<ContactKey> keys;
  for (const ContactPair& c : contacts) {
    keys.insert(key_of(c));
  }
  return keys;
}

std::string join(const std::vector<std::string>& parts) {
  std::string text;
  for (const std::string& p : parts) {
    text += (text.empty() ? "" : "; ") + p;
  }
  return text;
}

Pose translated(const Pose& X, const Vector3d& t) {
  Pose moved = X;
  moved.pretranslate(t);
  return moved;
}

// The interval of t for which t d lies in the interior of the convex counter-clockwise polygon
// `hull`; empty (lo >= hi) if none.
std::pair<double, double> ray_interval(const Polygon2& hull, const Vector2d& d) {
  double lo = -kInfinity;
  double hi = kInfinity;
  const std::size_t n = hull.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vector2d edge = hull[(i + 1) % n] - hull[i];
    // Inside: cross(edge, t d - h_i) > 0, i.e. t cross(edge, d) > cross(edge, h_i).
    const double a = edge.x() * d.y() - edge.y() * d.x();
    const double b = edge.x() * hull[i].y() - edge.y() * hull[i].x();
    if (std::abs(a) <= 1e-15) {
      if (b >= 0.0) {
        return {0.0, 0.0};
      }
      continue;
    }
    if (a > 0.0) {
      lo = std::max(lo, b / a);
    } else {
      hi = std::min(hi, b / a);
    }
  }
  return {lo, hi};
}

// Ranks a candidate motion by criterion 3 of Sec. III-C (what it keeps of the contacts it started
// with) and the tie-breaks after it. Contacts the motion makes on the way do not count as kept.
struct Score {
  std::size_t directions = 0;
  double area_m2 = 0.0;
  std::size_t pairs = 0;
  std::size_t new_pairs = 0;
  double travel_m = 0.0;

  // True if this keeps strictly more than `other` (or travels less for the same contacts).
  bool better_than(const Score& other) const {
    if (directions != other.directions) {
      return directions > other.directions;
    }
    const double area_tolerance = 1e-9 * std::max(area_m2, other.area_m2) + 1e-12;
    if (std::abs(area_m2 - other.area_m2) > area_tolerance) {
      return area_m2 > other.area_m2;
    }
    if (pairs != other.pairs) {
      return pairs > other.pairs;
    }
    if (new_pairs != other.new_pairs) {
      return new_pairs < other.new_pairs;
    }
    return travel_m < other.travel_m - kLengthEpsilon;
  }
};

struct Candidate {
  Vector3d direction = Vector3d::Zero();
  Pose X_WO = Pose::Identity();
  RelationState state;
  Score score;
};

class Simulator {
 public:
  Simulator(const Scene& scene, const IdentificationParams& params)
      : scene_(scene),
        params_(params),
        sin_angle_(std::sin(params.classifier.angle_tolerance_rad)),
        opposite_cosine_(std::cos(params.contacts.angle_tolerance_rad)) {}

  using Stop = std::function<bool(const RelationState&, const Pose&)>;

  // The best motion out of `state` at X, or nullopt. A candidate that reaches a state `stop`
  // accepts (the observed pre relation) wins over the others of its criterion.
  std::optional<Candidate> next(const RelationState& state, const Pose& X, const Stop& stop) const {
    std::optional<Candidate> best;
    bool best_stops = false;
    const auto consider = [&](std::optional<Candidate> c) {
      if (!c) {
        return;
      }
      const bool stops = stop && stop(c->state, c->X_WO);
      if (!best || (stops && !best_stops) ||
          (stops == best_stops && c->score.better_than(best->score))) {
        best = std::move(c);
        best_stops = stops;
      }
    };
    // Criterion 1: direct detach motions.
    for (const Vector3d& d : state.region.pure_detaching) {
      consider(detach(state, X, d));
    }
    if (best) {
      return best;
    }
    // Criterion 2: lateral motions along the maintaining directions.
    for (const Vector3d& d : lateral_directions(state, X)) {
      consider(lateral(state, X, d));
    }
    return best;
  }

 private:
  // Kept contacts are those the motion d slides along.
  bool slides_along(const ContactPair& c, const Vector3d& d) const {
    return c.normal_W.dot(d) <= sin_angle_;
  }

  std::optional<Candidate> detach(const RelationState& state, const Pose& X,
                                  const Vector3d& d) const {
    const double tolerance = params_.contacts.distance_tolerance_m;
    std::vector<ContactPair> kept;
    double min_push = kInfinity;
    for (const ContactPair& c : state.contacts) {
      if (slides_along(c, d)) {
        kept.push_back(c);
      } else {
        min_push = std::min(min_push, c.normal_W.dot(d));
      }
    }
    if (kept.size() == state.contacts.size()) {
      return std::nullopt;  // breaks nothing: not a detach motion
    }
    // Far enough that every broken contact is clearly beyond the distance tolerance.
    const double needed = 3.0 * tolerance / min_push;
    double kept_break = kInfinity;
    for (const ContactPair& c : kept) {
      kept_break = std::min(kept_break, break_distance(c, X, d));
    }
    const double reach = std::max(params_.path.detach_distance_m, needed);
    const double block = block_distance(X, d, reach + tolerance);
    double travel = std::min({params_.path.detach_distance_m, 0.5 * block, 0.5 * kept_break});
    travel = std::max(travel, needed);
    if (block <= travel) {
      return std::nullopt;
    }
    std::set<ContactKey> broken = keys_of(state.contacts);
    for (const ContactPair& c : kept) {
      broken.erase(key_of(c));
    }
    return finish(d, X, travel, kept, broken);
  }

  std::optional<Candidate> lateral(const RelationState& state, const Pose& X,
                                   const Vector3d& d) const {
    const double tolerance = params_.contacts.distance_tolerance_m;
    std::vector<double> breaks;
    std::vector<ContactPair> kept;
    for (const ContactPair& c : state.contacts) {
      if (!slides_along(c, d)) {
        return std::nullopt;  // a detach motion, handled by criterion 1
      }
      kept.push_back(c);
      breaks.push_back(break_distance(c, X, d));
    }
    if (breaks.empty()) {
      return std::nullopt;
    }
    const double first = *std::min_element(breaks.begin(), breaks.end());
    if (!(first <= params_.path.max_lateral_travel_m)) {
      return std::nullopt;
    }
    // Boundaries within the distance tolerance of the first one are crossed together (the
    // paper's "same coordinate along the translation direction").
    double group_end = first;
    double next_break = kInfinity;
    for (const double t : breaks) {
      if (t <= first + tolerance) {
        group_end = std::max(group_end, t);
      }
    }
    for (const double t : breaks) {
      if (t > group_end) {
        next_break = std::min(next_break, t);
      }
    }
    const double block =
        block_distance(X, d, group_end + params_.path.lateral_margin_m + tolerance);
    if (block <= group_end + kLengthEpsilon) {
      return std::nullopt;
    }
    const double next_event = std::min(next_break, block);
    const double travel =
        group_end + std::min(params_.path.lateral_margin_m, 0.5 * (next_event - group_end));
    return finish(d, X, travel, kept, {});
  }

  // Moves the object by travel along d and builds the candidate: the tracked contacts that still
  // overlap (their planes slide along each other), plus the contacts found at the new pose,
  // except the `broken` ones.
  Candidate finish(const Vector3d& d, const Pose& X, double travel,
                   const std::vector<ContactPair>& tracked,
                   const std::set<ContactKey>& broken) const {
    const Pose moved = translated(X, travel * d);
    std::vector<ContactPair> contacts;
    std::set<ContactKey> seen;
    std::vector<Vector3d> kept_normals;
    double kept_area = 0.0;
    for (ContactPair c : tracked) {
      const int index = scene_.environment.find(c.environment_instance_id);
      c.overlap_area_m2 =
          projected_overlap_area(*scene_.shape, moved, c.manipulated_face, scene_.environment,
                                 static_cast<std::size_t>(index), c.environment_face);
      if (c.overlap_area_m2 > params_.contacts.min_overlap_area_m2) {
        seen.insert(key_of(c));
        kept_normals.push_back(c.normal_W);
        kept_area += c.overlap_area_m2;
        contacts.push_back(std::move(c));
      }
    }
    const std::size_t kept_pairs = contacts.size();
    for (ContactPair& c :
         find_contacts(*scene_.shape, moved, scene_.environment, params_.contacts)) {
      const ContactKey key = key_of(c);
      if (seen.count(key) == 0 && broken.count(key) == 0) {
        seen.insert(key);
        contacts.push_back(std::move(c));
      }
    }
    const auto order = [&](const ContactPair& c) {
      return std::make_tuple(scene_.environment.find(c.environment_instance_id), c.manipulated_face,
                             c.environment_face);
    };
    std::sort(contacts.begin(), contacts.end(),
              [&](const ContactPair& a, const ContactPair& b) { return order(a) < order(b); });
    Candidate candidate;
    candidate.direction = d;
    candidate.X_WO = moved;
    candidate.score = {.directions = classify(kept_normals, params_.classifier).directions.size(),
                       .area_m2 = kept_area,
                       .pairs = kept_pairs,
                       .new_pairs = contacts.size() - kept_pairs,
                       .travel_m = travel};
    candidate.state = relation_state(std::move(contacts), params_.classifier);
    return candidate;
  }

  // How far the object moves along d before contact c no longer overlaps with positive area:
  // the end of the interval of t containing 0 on which t d (in c's plane) lies inside the
  // Minkowski difference of the two faces, computed exactly from their triangles.
  double break_distance(const ContactPair& c, const Pose& X, const Vector3d& d) const {
    const int index = scene_.environment.find(c.environment_instance_id);
    const FacePolygon& e =
        scene_.environment.face(static_cast<std::size_t>(index), c.environment_face);
    const FacePolygon m = scene_.shape->shape().face_in_world(c.manipulated_face, X);
    const PlaneFrame frame = detail::plane_frame(e);
    std::vector<Triangle2> mt;
    std::vector<Triangle2> et;
    detail::project_triangles(m, scene_.shape->triangles(c.manipulated_face), frame, mt);
    detail::project_triangles(e,
                              scene_.environment.object(static_cast<std::size_t>(index))
                                  .shape->triangles(c.environment_face),
                              frame, et);
    const Vector2d d2 = frame.project_direction(d);
    if (d2.norm() < 1e-12) {
      return kInfinity;
    }
    std::vector<std::pair<double, double>> intervals;
    std::vector<Vector2d> differences(9);
    for (const Triangle2& a : mt) {
      for (const Triangle2& b : et) {
        for (std::size_t i = 0; i < 3; ++i) {
          for (std::size_t j = 0; j < 3; ++j) {
            differences[3 * i + j] = b[j] - a[i];
          }
        }
        const Polygon2 hull = convex_hull_2d(differences);
        if (hull.size() < 3) {
          continue;
        }
        const auto [lo, hi] = ray_interval(hull, d2);
        if (lo < hi) {
          intervals.emplace_back(lo, hi);
        }
      }
    }
    double end = 0.0;
    for (bool grown = true; grown;) {
      grown = false;
      for (const auto& [lo, hi] : intervals) {
        if (lo <= end + kLengthEpsilon && hi > end) {
          end = hi;
          grown = true;
        }
      }
    }
    return end;
  }

  // The smallest t in [0, t_max] at which a face of the object, moving along d, comes onto an
  // environment face it moves toward (opposite normals, planes meeting, positive overlap);
  // infinity if none.
  double block_distance(const Pose& X, const Vector3d& d, double t_max) const {
    const double tolerance = params_.contacts.distance_tolerance_m;
    const Polyhedron& shape = scene_.shape->shape();
    AlignedBox3d swept = shape.bounds_in_world(X);
    swept.extend(shape.bounds_in_world(translated(X, t_max * d)));
    swept.min().array() -= tolerance;
    swept.max().array() += tolerance;
    std::vector<int> near;
    scene_.environment.query(swept, near);
    if (near.empty()) {
      return kInfinity;
    }
    const std::vector<FacePolygon> faces = shape.faces_in_world(X);
    double best = kInfinity;
    for (const int index : near) {
      const auto i = static_cast<std::size_t>(index);
      const std::size_t n_faces = scene_.environment.object(i).shape->shape().faces.size();
      for (std::size_t fm = 0; fm < faces.size(); ++fm) {
        const FacePolygon& m = faces[fm];
        Vector3d centroid = Vector3d::Zero();
        for (const Vector3d& p : m.vertices_W) {
          centroid += p;
        }
        centroid /= static_cast<double>(m.vertices_W.size());
        for (std::size_t fe = 0; fe < n_faces; ++fe) {
          const FacePolygon& e = scene_.environment.face(i, static_cast<int>(fe));
          if (m.normal_W.dot(e.normal_W) > -opposite_cosine_) {
            continue;
          }
          const double approach = -e.normal_W.dot(d);
          if (approach <= sin_angle_) {
            continue;
          }
          const double gap = e.normal_W.dot(centroid) - e.offset_m;
          if (gap < -tolerance) {
            continue;  // behind the face
          }
          const double t = std::max(0.0, gap / approach);
          if (t > t_max || t >= best) {
            continue;
          }
          const double area =
              projected_overlap_area(*scene_.shape, translated(X, t * d), static_cast<int>(fm),
                                     scene_.environment, i, static_cast<int>(fe));
          if (area > params_.contacts.min_overlap_area_m2) {
            best = t;
          }
        }
      }
    }
    return best;
  }

  // Candidate directions of lateral motions: both ways along a maintaining line; in a
  // maintaining plane, the in-plane directions of the contact faces' edges and their
  // perpendiculars (the ways a face boundary is crossed soonest; they turn with the scene, unlike
  // an arbitrary basis of the plane, which is only the fallback).
  std::vector<Vector3d> lateral_directions(const RelationState& state, const Pose& X) const {
    std::vector<Vector3d> directions;
    const auto add = [&](const Vector3d& d) {
      for (const Vector3d& known : directions) {
        if (known.dot(d) > kSameDirectionCosine) {
          return;
        }
      }
      directions.push_back(d);
    };
    const auto& maintaining = state.region.maintaining;
    if (maintaining.size() == 3 || maintaining.empty()) {
      return directions;  // S (nothing to do) or no maintaining motion
    }
    if (maintaining.size() == 2 && maintaining[0].dot(maintaining[1]) > -0.5) {
      const Vector3d u = maintaining[0];
      const Vector3d v = maintaining[1];
      const Vector3d n = u.cross(v).normalized();
      const auto add_edges = [&](const std::vector<Vector3d>& loop) {
        for (std::size_t i = 0; i < loop.size(); ++i) {
          Vector3d edge = loop[(i + 1) % loop.size()] - loop[i];
          edge -= edge.dot(n) * n;
          if (edge.norm() < 1e-9) {
            continue;
          }
          edge.normalize();
          const Vector3d side = n.cross(edge);
          add(edge);
          add(-edge);
          add(side);
          add(-side);
        }
      };
      for (const ContactPair& c : state.contacts) {
        add_edges(scene_.shape->shape().face_in_world(c.manipulated_face, X).vertices_W);
        const int index = scene_.environment.find(c.environment_instance_id);
        add_edges(scene_.environment.face(static_cast<std::size_t>(index), c.environment_face)
                      .vertices_W);
      }
      if (directions.empty()) {
        for (const Vector3d& b : {u, v}) {
          add(b);
          add(-b);
        }
      }
      return directions;
    }
    for (const Vector3d& d : maintaining) {  // a line: +e and -e
      add(d);
      add(-d);
    }
    return directions;
  }

  const Scene& scene_;
  const IdentificationParams& params_;
  double sin_angle_;
  double opposite_cosine_;
};

bool same_orientation(const Pose& a, const Pose& b, double tolerance_rad) {
  return pose_error(a, b).rotation_rad <= tolerance_rad;
}

Vector3d unit_or_zero(const Vector3d& v) {
  const double n = v.norm();
  return n > kLengthEpsilon ? Vector3d(v / n) : Vector3d::Zero();
}

// The assembly path of a disassembly: the steps reversed, each motion the negated disassembly
// motion into it. Steps [first, last] of `d` (indices into d.steps).
std::vector<PathStep> reversed_path(const Disassembly& d, std::size_t first, std::size_t last) {
  std::vector<PathStep> path;
  for (std::size_t k = last + 1; k-- > first;) {
    PathStep step;
    step.relation = d.steps[k].state.relation;
    step.X_WO = d.steps[k].X_WO;
    step.motion_W = k == first ? Vector3d::Zero() : Vector3d(-d.steps[k - 1].motion_W);
    path.push_back(step);
  }
  return path;
}

// A start place of the object in the workcell: by instance id, else by model id.
const PlacedObject* start_place(const Workcell* workcell, const std::string& instance_id,
                                const std::string& model_id) {
  if (workcell == nullptr) {
    return nullptr;
  }
  for (const PlacedObject& o : workcell->start_objects) {
    if (o.instance_id == instance_id) {
      return &o;
    }
  }
  for (const PlacedObject& o : workcell->start_objects) {
    if (o.model_id == model_id) {
      return &o;
    }
  }
  return nullptr;
}

// identify_relation with the world model named in its errors.
RelationState relation_in(const Scene& scene, const IdentificationParams& params,
                          const std::string& what) {
  try {
    return identify_relation(scene, params);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

void check_params(const IdentificationParams& params) {
  const PathParams& p = params.path;
  if (!(p.detach_distance_m > 0.0) || !(p.lateral_margin_m > 0.0) ||
      !(p.max_lateral_travel_m > 0.0) || p.max_steps < 1) {
    throw std::invalid_argument(
        "path params: detach_distance_m, lateral_margin_m and max_lateral_travel_m must be "
        "positive and max_steps at least 1");
  }
}

}  // namespace

Scene make_scene(const WorldModel& world, std::string_view instance_id, const ShapeLibrary& shapes,
                 std::string_view what) {
  const std::vector<std::string> problems = world.validate(shapes.models());
  if (!problems.empty()) {
    throw InputError(std::string(what) + ": " + join(problems));
  }
  const ObjectInstance* manipulated = world.find(instance_id);
  if (manipulated == nullptr) {
    throw InputError(std::string(what) + ": the manipulated object '" + std::string(instance_id) +
                     "' is not among its objects");
  }
  Scene scene;
  scene.instance_id = manipulated->instance_id;
  scene.model_id = manipulated->model_id;
  scene.shape = shapes.find(manipulated->model_id);
  scene.X_WO = manipulated->X_WO;
  std::vector<EnvironmentObject> others;
  others.reserve(world.objects.size());
  for (const ObjectInstance& o : world.objects) {
    if (o.instance_id != manipulated->instance_id) {
      others.push_back({o.instance_id, shapes.find(o.model_id), o.X_WO});
    }
  }
  scene.environment = Environment(std::move(others));
  return scene;
}

RelationState relation_state(std::vector<ContactPair> contacts, const ClassifierParams& params) {
  std::vector<Vector3d> normals;
  normals.reserve(contacts.size());
  for (const ContactPair& c : contacts) {
    normals.push_back(c.normal_W);
  }
  Classification classification = classify(normals, params);
  RelationState state;
  state.relation = classification.relation;
  state.dof = classification.dof;
  state.contacts = std::move(contacts);
  state.region = std::move(classification.region);
  return state;
}

RelationState identify_relation(const Scene& scene, const IdentificationParams& params) {
  if (const auto penetration = find_penetration(*scene.shape, scene.X_WO, scene.environment,
                                                params.contacts.distance_tolerance_m)) {
    throw InputError("'" + scene.instance_id + "' " + *penetration);
  }
  return relation_state(find_contacts(*scene.shape, scene.X_WO, scene.environment, params.contacts),
                        params.classifier);
}

Disassembly simulate_disassembly(
    const Scene& scene, const RelationState& initial, const IdentificationParams& params,
    const std::function<bool(const RelationState&, const Pose&)>& stop) {
  check_params(params);
  const Simulator simulator(scene, params);
  Disassembly result;
  result.steps.push_back({initial, scene.X_WO, Vector3d::Zero()});
  RelationState state = initial;
  Pose X_WO = scene.X_WO;
  for (int move = 0;; ++move) {
    if (stop && stop(state, X_WO)) {
      result.end = DisassemblyEnd::kStopped;
      return result;
    }
    if (state.relation == Relation::kS) {
      result.end = DisassemblyEnd::kFreeSpace;
      return result;
    }
    if (move >= params.path.max_steps) {
      result.reason = "no free space after " + std::to_string(move) + " motions";
      return result;
    }
    std::optional<Candidate> best = simulator.next(state, X_WO, stop);
    if (!best) {
      result.reason = std::string("no translation out of relation ") + to_letter(state.relation) +
                      " breaks a contact without running into the environment";
      return result;
    }
    result.steps.back().motion_W = best->direction;
    if (best->state.relation != result.steps.back().state.relation) {
      result.steps.push_back({best->state, best->X_WO, Vector3d::Zero()});
    }
    state = std::move(best->state);
    X_WO = best->X_WO;
  }
}

Transition identify_transition(const WorldModel* pre, const WorldModel& post,
                               const ShapeLibrary& shapes, const Workcell* workcell,
                               const IdentificationParams& params) {
  check_params(params);
  if (!post.manipulated_instance_id || post.manipulated_instance_id->empty()) {
    throw InputError("post world model of segment " + std::to_string(post.segment_id) +
                     ": no manipulated object is marked");
  }
  const std::string& id = *post.manipulated_instance_id;
  const Scene post_scene = make_scene(post, id, shapes, "post world model");

  Transition t;
  t.manipulated_instance_id = id;
  t.model_id = post_scene.model_id;
  t.X_WO_post = post_scene.X_WO;
  t.post = relation_in(post_scene, params, "post world model");

  // Where the object was before.
  std::optional<Scene> pre_scene;
  if (pre != nullptr) {
    const std::vector<std::string> problems = pre->validate(shapes.models());
    if (!problems.empty()) {
      throw InputError("pre world model: " + join(problems));
    }
    if (pre->find(id) != nullptr) {
      pre_scene = make_scene(*pre, id, shapes, "pre world model");
    }
  }
  if (pre_scene) {
    t.X_WO_pre = pre_scene->X_WO;
    t.pre = relation_in(*pre_scene, params, "pre world model");
    const bool at_warehouse =
        workcell != nullptr &&
        std::any_of(t.pre.contacts.begin(), t.pre.contacts.end(), [&](const ContactPair& c) {
          return c.environment_instance_id == workcell->warehouse_instance_id;
        });
    t.pre_in_scene = !at_warehouse;
  }
  if (!t.pre_in_scene) {
    t.pre = relation_state({}, params.classifier);
    const Disassembly d = simulate_disassembly(post_scene, t.post, params);
    if (d.end != DisassemblyEnd::kFreeSpace) {
      throw PathError("cannot disassemble '" + id + "' from its post configuration: " + d.reason);
    }
    t.path = reversed_path(d, 0, d.steps.size() - 1);
    if (!pre_scene) {
      const PlacedObject* start = start_place(workcell, id, post_scene.model_id);
      if (start == nullptr) {
        throw PathError("cannot tell where '" + id + "' came from: it is not in the pre world " +
                        "model and the workcell has no start place for it (model '" +
                        post_scene.model_id + "')");
      }
      t.X_WO_pre = start->X_WO;
    }
    return t;
  }

  // In the pre scene: stop where the disassembly reaches the pre contacts (a slide).
  const std::set<ContactKey> pre_keys = keys_of(t.pre.contacts);
  const bool aligned =
      same_orientation(t.X_WO_pre, t.X_WO_post, params.contacts.angle_tolerance_rad);
  const auto matches_pre = [&](const RelationState& s, const Pose&) {
    return aligned && s.relation == t.pre.relation && keys_of(s.contacts) == pre_keys;
  };
  const Disassembly d = simulate_disassembly(post_scene, t.post, params, matches_pre);
  if (d.end == DisassemblyEnd::kStopped) {
    const std::size_t last = d.steps.size() - 1;
    if (last == 0) {
      const Vector3d shift = t.X_WO_post.translation() - t.X_WO_pre.translation();
      const bool same_pose = shift.norm() <= params.contacts.distance_tolerance_m;
      if (same_pose) {
        t.path = {{t.post.relation, t.X_WO_post, Vector3d::Zero()}};
      } else {
        t.path = {{t.pre.relation, t.X_WO_pre, unit_or_zero(shift)},
                  {t.post.relation, t.X_WO_post, Vector3d::Zero()}};
      }
      return t;
    }
    t.path = {{t.pre.relation, t.X_WO_pre, Vector3d(-d.steps[last - 1].motion_W)}};
    const std::vector<PathStep> rest = reversed_path(d, 0, last - 1);
    t.path.insert(t.path.end(), rest.begin(), rest.end());
    return t;
  }
  if (d.end != DisassemblyEnd::kFreeSpace) {
    throw PathError("cannot disassemble '" + id + "' from its post configuration: " + d.reason);
  }
  // Taken from its pre place to free space, carried, and assembled.
  const Disassembly away = simulate_disassembly(*pre_scene, t.pre, params);
  if (away.end != DisassemblyEnd::kFreeSpace) {
    throw PathError("cannot detach '" + id + "' from its pre configuration: " + away.reason);
  }
  for (const DisassemblyStep& s : away.steps) {
    t.path.push_back({s.state.relation, s.X_WO, s.motion_W});
  }
  const std::vector<PathStep> rest = reversed_path(d, 0, d.steps.size() - 1);
  t.path.back().motion_W =
      unit_or_zero(rest.front().X_WO.translation() - t.path.back().X_WO.translation());
  t.path.insert(t.path.end(), rest.begin(), rest.end());
  return t;
}

}  // namespace apo::relation_classifier

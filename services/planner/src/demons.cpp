#include "apo/planner/demons.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "apo/planner/geometry.hpp"

namespace apo::planner {
namespace {

using Eigen::Vector3d;
using relation_classifier::to_letter;

// Below this length a vector has no direction.
constexpr double kMinLength = 1e-9;
// An observed motion counts along an axis when its unit vector has at least this component.
constexpr double kMinAxialComponent = 1e-3;
// Two contact directions are the same when closer than this angle (the classifier merges them
// at 3 degrees; directions of one scene differ by far less or far more).
constexpr double kSameDirectionCosine = 0.9986;  // cos(3 deg)

std::string name(const DemonInput& input) {
  return input.model != nullptr ? std::string(to_string(input.model->kind)) : "task model";
}

std::string relation_name(Relation r) { return std::string(1, to_letter(r)); }

// The projection of v onto the span of `basis` (any vectors; made orthonormal here).
Vector3d project_onto_span(const Vector3d& v, const std::vector<Vector3d>& basis) {
  std::vector<Vector3d> orthonormal;
  for (const Vector3d& b : basis) {
    Vector3d u = b;
    for (const Vector3d& o : orthonormal) {
      u -= u.dot(o) * o;
    }
    if (u.norm() > 1e-6) {
      orthonormal.push_back(u.normalized());
    }
  }
  Vector3d p = Vector3d::Zero();
  for (const Vector3d& o : orthonormal) {
    p += v.dot(o) * o;
  }
  return p;
}

Vector3d centroid(const std::vector<Vector3d>& points) {
  Vector3d c = Vector3d::Zero();
  for (const Vector3d& p : points) {
    c += p;
  }
  return points.empty() ? c : Vector3d(c / static_cast<double>(points.size()));
}

// Sum over the changed contacts of (centroid of the manipulated face at the goal - centroid of
// the environment face): where the manipulated faces stick out, i.e. the side the object came
// from.
Vector3d protrusion(const DemonInput& input, const Pose& goal_X_WO) {
  Vector3d s = Vector3d::Zero();
  if (input.object == nullptr) {
    return s;
  }
  for (const ContactFace& c : input.changed_contacts) {
    const FacePolygon m = input.object->shape.face_in_world(c.manipulated_face, goal_X_WO);
    s += centroid(m.vertices_W) - centroid(c.environment_W.vertices_W);
  }
  return s;
}

double lowest_point_offset(const ObjectModel* object, const Eigen::Matrix3d& R_WO) {
  if (object == nullptr || object->shape.vertices_O.empty()) {
    return 0.0;
  }
  double lowest = std::numeric_limits<double>::infinity();
  for (const Vector3d& v : object->shape.vertices_O) {
    lowest = std::min(lowest, (R_WO * v).z());
  }
  return lowest;
}

// The two via points of S-to-S: above the entry and above the goal, at the level where the
// object's lowest point is at the transport height (never below entry or goal).
std::vector<Pose> transport_vias(const DemonInput& input, const Pose& entry, const Pose& goal) {
  const double h = input.transport_height_m;
  const double level = std::max({h - lowest_point_offset(input.object, entry.linear()),
                                 h - lowest_point_offset(input.object, goal.linear()),
                                 entry.translation().z(), goal.translation().z()});
  Pose lift = entry;
  lift.translation().z() = level;
  Pose across = goal;
  across.translation().z() = level;
  return {lift, across};
}

}  // namespace

Pose translated(const Pose& X, const Vector3d& t) {
  Pose Y = X;
  Y.translation() += t;
  return Y;
}

Pose departure_configuration(const Pose& X_WO, const Vector3d& direction,
                             const PlannerParams& params) {
  return translated(X_WO, direction * (params.approach_offset_m + params.start_offset_m));
}

double fit_distance(const DemonInput& input, const Pose& goal_X_WO, const Vector3d& d) {
  double fit = 0.0;
  if (input.object == nullptr) {
    return fit;
  }
  for (const ContactFace& c : input.changed_contacts) {
    const FacePolygon m = input.object->shape.face_in_world(c.manipulated_face, goal_X_WO);
    fit = std::max(fit, slide_distance(m, c.environment_W, -d));
  }
  return fit;
}

// How far the object can back out of `goal_X_WO` along -d before one of the contacts it keeps
// would slide off.
double kept_contact_slide(const DemonInput& input, const Pose& goal_X_WO, const Vector3d& d) {
  double slide = std::numeric_limits<double>::infinity();
  if (input.object == nullptr) {
    return slide;
  }
  for (const ContactFace& c : input.kept_contacts) {
    const FacePolygon m = input.object->shape.face_in_world(c.manipulated_face, goal_X_WO);
    slide = std::min(slide, slide_distance(m, c.environment_W, -d));
  }
  return slide;
}

double offset_scale(const DemonInput& input, const Pose& goal_X_WO, const Vector3d& d,
                    double fit_m) {
  const PlannerParams& p = *input.params;
  double scale = 1.0;
  const double offsets = p.approach_offset_m + p.start_offset_m;
  // The back-off ends at most midway between where the new contacts' faces stop overlapping
  // (the fit) and where a kept contact would slide off: well inside the from relation, not on
  // the boundary of either (a stick backing out of a channel of 4 and 6 cm walls stops with its
  // bottom at 5 cm, not flush with the 4 cm walls' tops).
  const double limit = 0.5 * (fit_m + kept_contact_slide(input, goal_X_WO, d));
  if (offsets > 0.0 && fit_m + offsets > limit) {
    scale = std::clamp((limit - fit_m) / offsets, 0.0, 1.0);
  }
  if (input.entry_X_WO && p.approach_offset_m > 0.0) {
    const double available = d.dot(goal_X_WO.translation() - input.entry_X_WO->translation());
    if (fit_m + scale * p.approach_offset_m > available) {
      scale = std::clamp((available - fit_m) / p.approach_offset_m, 0.0, scale);
    }
  }
  return scale;
}

std::string goal_from_next(const DemonInput& input, PlanStep& step) {
  if (!input.goal_X_WO) {
    return name(input) + ": no goal configuration";
  }
  step.goal_X_WO = *input.goal_X_WO;
  return {};
}

std::string goal_departure(const DemonInput& input, PlanStep& step) {
  if (!input.entry_X_WO) {
    return name(input) + ": no start configuration to detach from";
  }
  PlanStep probe;
  if (std::string error = direction_detach(input, probe); !error.empty()) {
    return error;
  }
  step.goal_X_WO =
      departure_configuration(*input.entry_X_WO, probe.approach_direction_W, *input.params);
  return {};
}

std::string direction_attach_toward_new_contact(const DemonInput& input, PlanStep& step) {
  Vector3d n = Vector3d::Zero();
  for (const Vector3d& to : input.to.directions) {
    const bool kept =
        std::any_of(input.from.directions.begin(), input.from.directions.end(),
                    [&](const Vector3d& from) { return from.dot(to) > kSameDirectionCosine; });
    if (!kept) {
      n += to;
    }
  }
  if (n.norm() < kMinLength) {
    return name(input) + ": the " + relation_name(input.to.relation) +
           " relation adds no new contact direction to " + relation_name(input.from.relation);
  }
  const Vector3d p = project_onto_span(n, input.from.region.maintaining);
  if (p.norm() < 1e-6) {
    return name(input) +
           ": the new contact normal has no component along the maintaining "
           "motions of " +
           relation_name(input.from.relation);
  }
  // Adding zero turns the -0.0 of exact axes into 0.0 (for readable JSON).
  step.approach_direction_W = -p.normalized() + Vector3d::Zero();
  return {};
}

std::string direction_along_contact_plane(const DemonInput& input, PlanStep& step) {
  if (input.to.region.constraint.empty()) {
    return name(input) + ": the " + relation_name(input.to.relation) +
           " relation has no constraint axis";
  }
  const Vector3d a = input.to.region.constraint.front().normalized();
  const auto in_plane = [&](const Vector3d& v) { return Vector3d(v - v.dot(a) * a); };
  const Vector3d observed = in_plane(input.observed_motion_W);
  if (observed.norm() > kMinAxialComponent * std::max(input.observed_motion_W.norm(), 1.0)) {
    step.approach_direction_W = observed.normalized();
    return {};
  }
  const Vector3d s = in_plane(protrusion(input, step.goal_X_WO));
  if (s.norm() > kMinLength) {
    step.approach_direction_W = -s.normalized();
    return {};
  }
  step.approach_direction_W = a.unitOrthogonal();
  return {};
}

std::string direction_along_insert_axis(const DemonInput& input, PlanStep& step) {
  if (input.to.region.maintaining.empty()) {
    return name(input) + ": the " + relation_name(input.to.relation) +
           " relation has no insertion axis";
  }
  const Vector3d e = input.to.region.maintaining.front().normalized();
  const double along = input.observed_motion_W.dot(e);
  if (input.observed_motion_W.norm() > kMinLength &&
      std::abs(along) > kMinAxialComponent * input.observed_motion_W.norm()) {
    step.approach_direction_W = along > 0.0 ? e : Vector3d(-e);
    return {};
  }
  const double s = e.dot(protrusion(input, step.goal_X_WO));
  if (std::abs(s) > kMinLength) {
    step.approach_direction_W = s > 0.0 ? Vector3d(-e) : e;
    return {};
  }
  step.approach_direction_W = e.z() <= 0.0 ? e : Vector3d(-e);
  return {};
}

std::string direction_detach(const DemonInput& input, PlanStep& step) {
  if (input.from.relation != Relation::kA || input.from.region.pure_detaching.empty()) {
    return name(input) + ": detaching needs relation A with the support, found " +
           relation_name(input.from.relation);
  }
  step.approach_direction_W = input.from.region.pure_detaching.front().normalized();
  return {};
}

std::string direction_transport(const DemonInput& input, PlanStep& step) {
  if (!input.entry_X_WO || !input.goal_X_WO) {
    return name(input) + ": transport needs its departure and its goal";
  }
  const std::vector<Pose> vias = transport_vias(input, *input.entry_X_WO, *input.goal_X_WO);
  const Vector3d leg = input.goal_X_WO->translation() - vias.back().translation();
  step.approach_direction_W =
      leg.norm() > kMinLength ? Vector3d(leg.normalized()) : Vector3d(Vector3d::Zero());
  return {};
}

std::string approach_guarded(const DemonInput& input, PlanStep& step) {
  const Vector3d& d = step.approach_direction_W;
  const double scale = offset_scale(input, step.goal_X_WO, d, 0.0);
  const double back = scale * input.params->approach_offset_m;
  step.approach_X_WO = translated(step.goal_X_WO, -back * d);
  step.max_travel_m = back + input.params->overtravel_m;
  return {};
}

std::string approach_fitting(const DemonInput& input, PlanStep& step) {
  const Vector3d& d = step.approach_direction_W;
  const double fit = fit_distance(input, step.goal_X_WO, d);
  const double scale = offset_scale(input, step.goal_X_WO, d, fit);
  const double back = fit + scale * input.params->approach_offset_m;
  step.approach_X_WO = translated(step.goal_X_WO, -back * d);
  step.max_travel_m = back;
  return {};
}

std::string approach_detach(const DemonInput& input, PlanStep& step) {
  if (!input.entry_X_WO) {
    return name(input) + ": no start configuration to detach from";
  }
  step.approach_X_WO = *input.entry_X_WO;
  step.max_travel_m = (step.goal_X_WO.translation() - input.entry_X_WO->translation()).norm();
  return {};
}

std::string approach_transport(const DemonInput&, PlanStep& step) {
  step.approach_X_WO = step.goal_X_WO;
  step.max_travel_m = 0.0;
  return {};
}

std::string entry_before_approach(const DemonInput& input, PlanStep& step) {
  if (input.entry_X_WO) {
    step.entry_X_WO = *input.entry_X_WO;
    return {};
  }
  const Vector3d& d = step.approach_direction_W;
  const double fit = input.model != nullptr && input.model->macro == MotionMacro::kMoveToContact
                         ? 0.0
                         : fit_distance(input, step.goal_X_WO, d);
  const double scale = offset_scale(input, step.goal_X_WO, d, fit);
  step.entry_X_WO = translated(step.approach_X_WO, -scale * input.params->start_offset_m * d);
  return {};
}

std::string entry_given(const DemonInput& input, PlanStep& step) {
  if (!input.entry_X_WO) {
    return name(input) + ": no start configuration";
  }
  step.entry_X_WO = *input.entry_X_WO;
  return {};
}

std::string entry_transport(const DemonInput& input, PlanStep& step) {
  if (!input.entry_X_WO) {
    return name(input) + ": no departure configuration";
  }
  step.entry_X_WO = *input.entry_X_WO;
  step.via_X_WO = transport_vias(input, step.entry_X_WO, step.goal_X_WO);
  return {};
}

}  // namespace apo::planner

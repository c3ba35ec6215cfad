#include "plan_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <utility>

#include <Eigen/Geometry>

#include "apo/planner/task_model.hpp"

namespace apo::executor {
namespace {

using relation_classifier::ContactPair;

// A contact not seen for this many steps has ended (Bullet drops and re-adds manifold points).
constexpr int kEndAfterSteps = 3;
// A contact stops a guarded motion along d if its normal (toward the object) is within 60 degrees
// of -d.
constexpr double kFacingCos = 0.5;
// Steps simulated before the plan starts, for the initial contacts.
constexpr int kStartSteps = 4;
// A step simulated longer than this [s] fails (a runaway plan must not stall the service).
constexpr double kMaxStepSimulated = 600.0;
// At most this many contact events per step (the contract's limit).
constexpr std::size_t kMaxEventsPerStep = 1024;

SimulationSettings settings_from(const ExecutorParams& p) {
  return SimulationSettings{.time_step_s = p.time_step_s,
                            .solver_iterations = p.solver_iterations,
                            .collision_margin_m = p.collision_margin_m,
                            .friction = p.friction,
                            .gravity_m_s2 = p.gravity_m_s2};
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  Pose pose = Pose::Identity();
  pose.translation() = a.translation() + s * (b.translation() - a.translation());
  pose.linear() = Eigen::Quaterniond(a.linear())
                      .slerp(s, Eigen::Quaterniond(b.linear()))
                      .normalized()
                      .toRotationMatrix();
  return pose;
}

Pose with_rotation(const Eigen::Vector3d& p, const Eigen::Matrix3d& rotation) {
  Pose pose = Pose::Identity();
  pose.linear() = rotation;
  pose.translation() = p;
  return pose;
}

// Along the gripper's approach axis (G's z): negative backs away from the object.
Pose along_approach(const Pose& X_WG, double distance_m) {
  return X_WG * Eigen::Translation3d(0.0, 0.0, distance_m);
}

std::string mm(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f mm", metres * 1e3);
  return text;
}

std::string deg(double radians) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f deg", radians * 180.0 / 3.14159265358979323846);
  return text;
}

std::string vector_text(const Eigen::Vector3d& v) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.2f, %.2f, %.2f)", v.x() + 0.0, v.y() + 0.0, v.z() + 0.0);
  return text;
}

}  // namespace

double width_across_jaws(const ObjectModel& model, const Grasp& grasp) {
  const Pose X_GO = grasp.X_OG.inverse();
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const Eigen::Vector3d& p_O : model.shape.vertices_O) {
    const double y = (X_GO * p_O).y();
    lo = std::min(lo, y);
    hi = std::max(hi, y);
  }
  return hi > lo ? hi - lo : 0.0;
}

PlanRun::PlanRun(const ExecutorParams& params, const relation_classifier::ShapeLibrary& shapes,
                 const std::vector<ObjectInstance>& environment, const std::string& instance_id,
                 const ObjectModel& model, const Pose& X_WO_start, const Pose& plan_start_X_WO,
                 const Grasp& grasp, const Gripper& gripper)
    : params_(params), world_(settings_from(params)), grasp_(grasp) {
  std::vector<relation_classifier::EnvironmentObject> placed;
  for (const ObjectInstance& o : environment) {
    world_.add_environment(o.instance_id, shapes.models().get(o.model_id), o.X_WO);
    placed.push_back({o.instance_id, shapes.find(o.model_id), o.X_WO});
  }
  scene_.instance_id = instance_id;
  scene_.model_id = model.id;
  scene_.shape = shapes.find(model.id);
  scene_.X_WO = X_WO_start;
  scene_.environment = relation_classifier::Environment(std::move(placed));

  world_.add_object(model, X_WO_start);
  closed_opening_m_ = width_across_jaws(model, grasp);
  X_WG_command_ = along_approach(plan_start_X_WO * grasp.X_OG, -params.pregrasp_distance_m);
  world_.add_gripper(gripper, grasp.opening_m, X_WG_command_);
  // The contacts the scene starts with are not events (Bullet needs a few steps to report all
  // the points of compound pairs).
  for (int i = 0; i < kStartSteps; ++i) {
    world_.step();
    world_.contacts(params_.contact_distance_m, contacts_);
    track(world_.time_s());
  }
  begin_phase({});
}

bool PlanRun::run_step(const planner::PlanStep& step, bool first, bool last, StepReport& report) {
  report_ = &report;
  step_start_s_ = world_.time_s();
  report.index = step.index;
  report.contacts.clear();
  inserting_ = false;
  begin_phase({});

  Failure failure;
  if (first) {
    failure = grasp();
  }
  activity_ = "moving through the via points";
  for (std::size_t i = 0; !failure && i < step.via_X_WO.size(); ++i) {
    failure = move_object(step.via_X_WO[i], params_.move_speed_m_s, Phase::kTransit);
  }
  if (!failure) {
    failure = run_macro(step);
  }
  if (!failure) {
    failure = check_relation(step);
  }
  if (!failure && last) {
    failure = release();
  }
  report.duration_s = world_.time_s() - step_start_s_;
  report.status = failure ? StepStatus::kFailed : StepStatus::kSucceeded;
  report.reason = failure.value_or("");
  report_ = nullptr;
  return !failure;
}

PlanRun::Failure PlanRun::grasp() {
  activity_ = "grasping";
  const Pose X_WG = along_approach(X_WG_command_, params_.pregrasp_distance_m);
  if (Failure f = move_gripper(X_WG, params_.move_speed_m_s, Phase::kTransit)) {
    return f;
  }
  world_.set_gripper_opening(closed_opening_m_);
  X_GO_held_ = X_WG_command_.inverse() * world_.object_pose();
  world_.set_held(true);
  // The closed jaws must be clear as well.
  return tick(X_WG_command_, Phase::kTransit);
}

PlanRun::Failure PlanRun::release() {
  activity_ = "releasing";
  world_.set_held(false);
  world_.set_gripper_opening(grasp_.opening_m);
  const Pose X_WOr = world_.object_pose();  // r: at the release
  const double released_s = world_.time_s();
  if (Failure f = move_gripper(along_approach(X_WG_command_, -params_.pregrasp_distance_m),
                               params_.move_speed_m_s, Phase::kRelease)) {
    return f;
  }
  while (world_.time_s() - released_s < params_.settle_time_s - 1e-9) {
    if (Failure f = tick(X_WG_command_, Phase::kRelease)) {
      return f;
    }
  }
  const PoseError moved = pose_error(X_WOr, world_.object_pose());
  if (moved.translation_m > params_.release_tolerance_m ||
      moved.rotation_rad > params_.release_tolerance_rad) {
    return "the object moved " + mm(moved.translation_m) + " and " + deg(moved.rotation_rad) +
           " after the release (tolerance " + mm(params_.release_tolerance_m) + ", " +
           deg(params_.release_tolerance_rad) + ")";
  }
  return std::nullopt;
}

PlanRun::Failure PlanRun::run_macro(const planner::PlanStep& step) {
  switch (step.macro) {
    case planner::MotionMacro::kMove: {
      activity_ = "moving to the approach configuration";
      if (Failure f = move_object(step.approach_X_WO, params_.move_speed_m_s, Phase::kTransit)) {
        return f;
      }
      begin_phase(contacts_at(step.goal_X_WO), step.goal_X_WO);
      activity_ = "moving to the goal";
      return move_object(step.goal_X_WO, params_.guarded_speed_m_s, Phase::kMacro);
    }
    case planner::MotionMacro::kMoveToContact:
      return move_to_contact(step);
    case planner::MotionMacro::kInsertBetween:
    case planner::MotionMacro::kInsertInto:
      return insert(step);
  }
  return "unknown macro";
}

PlanRun::Failure PlanRun::move_to_contact(const planner::PlanStep& step) {
  activity_ = "moving to the approach configuration";
  if (Failure f = move_object(step.approach_X_WO, params_.move_speed_m_s, Phase::kTransit)) {
    return f;
  }
  const Eigen::Vector3d d = step.approach_direction_W.normalized();
  const Pose start = X_WG_command_ * grasp_.X_OG.inverse();
  const double planned = (step.goal_X_WO.translation() - start.translation()).dot(d);
  begin_phase(contacts_at(step.goal_X_WO), step.goal_X_WO);
  activity_ = "moving to contact";
  // Only a goal contact that faces the motion ends it: the object slides along a wall whose
  // contact comes and goes within the clearance (a stick lowered between walls onto the table).
  const auto touching = [&] {
    return std::any_of(tracked_.begin(), tracked_.end(), [&](const Tracked& c) {
      return c.target && c.normal_W.dot(d) < -kFacingCos;
    });
  };
  const double increment = params_.guarded_speed_m_s * world_.time_step_s();
  double travel = 0.0;
  while (!touching()) {
    if (travel >= step.max_travel_m) {
      return "no contact within the max travel of " + mm(step.max_travel_m) +
             " from the approach configuration";
    }
    travel = std::min(travel + increment, step.max_travel_m);
    const Pose X_WO = with_rotation(start.translation() + travel * d, start.linear());
    if (Failure f = tick(X_WO * grasp_.X_OG, Phase::kMacro)) {
      return f;
    }
  }
  const double off = travel - planned;
  if (std::abs(off) > params_.position_tolerance_m) {
    std::set<std::string> ids;
    for (const Tracked& c : tracked_) {
      if (c.target) {
        ids.insert(world_.environment_id(c.environment));
      }
    }
    std::string names;
    for (const std::string& id : ids) {
      names += (names.empty() ? "" : ", ") + id;
    }
    return "touched " + names + " " + mm(std::abs(off)) + (off < 0.0 ? " before" : " beyond") +
           " the goal configuration (tolerance " + mm(params_.position_tolerance_m) + ")";
  }
  return align_faces(d);
}

PlanRun::Failure PlanRun::align_faces(const Eigen::Vector3d& d) {
  activity_ = "aligning the faces";
  // The object's faces of the touched contacts (as the goal has them) and the directions they
  // must face: against the environment faces' normals.
  const Pose X_WO = world_.object_pose();
  const double cos_match = std::cos(params_.contact_match_angle_rad);
  Eigen::Vector3d from = Eigen::Vector3d::Zero();
  Eigen::Vector3d to = Eigen::Vector3d::Zero();
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  int touched = 0;
  for (const Tracked& c : tracked_) {
    if (!c.target || c.points == 0) {
      continue;
    }
    pivot += c.p_W;
    ++touched;
    for (const Expected& e : expected_) {
      if (e.environment == c.environment && e.normal_W.dot(c.normal_W) > cos_match &&
          e.manipulated_face >= 0) {
        from += X_WO.linear() * scene_.shape->shape().faces.at(e.manipulated_face).normal_O;
        to -= e.normal_W;
        break;
      }
    }
  }
  // The smallest rotation of the object's faces onto the environment's, about the touched
  // points; then pressed on along d.
  Pose turn = Pose::Identity();
  if (touched > 0 && from.norm() > 0.0 && to.norm() > 0.0) {
    pivot /= touched;
    turn.linear() = Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
    turn.translation() = pivot - turn.linear() * pivot;
  }
  Pose pressed = turn * X_WG_command_;
  pressed.translation() += params_.contact_preload_m * d;
  if (Failure f = move_gripper(pressed, params_.guarded_speed_m_s, Phase::kMacro)) {
    return f;
  }
  const double until = world_.time_s() + params_.align_time_s;
  while (world_.time_s() < until - 1e-9) {
    if (Failure f = tick(X_WG_command_, Phase::kMacro)) {
      return f;
    }
  }
  return std::nullopt;
}

PlanRun::Failure PlanRun::insert(const planner::PlanStep& step) {
  const bool into = step.macro == planner::MotionMacro::kInsertInto;
  const Eigen::Vector3d d = step.approach_direction_W.normalized();
  const Eigen::Vector3d p_goal = step.goal_X_WO.translation();
  const Eigen::Vector3d p_approach = step.approach_X_WO.translation();
  activity_ = "moving to the approach configuration";
  if (Failure f = move_object(step.approach_X_WO, params_.move_speed_m_s, Phase::kTransit)) {
    return f;
  }

  // The fit: the goal orientation, and the position on the insertion axis through the goal
  // (insert-into) or at the goal's place along the normals of the faces to fit between
  // (insert-between; free along them).
  const std::vector<Expected> at_goal = contacts_at(step.goal_X_WO);
  Eigen::Matrix3d fit_projector = Eigen::Matrix3d::Identity() - d * d.transpose();
  if (!into) {
    std::vector<Eigen::Vector3d> basis;
    for (const Expected& e : at_goal) {
      const bool kept = std::any_of(tracked_.begin(), tracked_.end(), [&](const Tracked& c) {
        return c.environment == e.environment &&
               c.normal_W.dot(e.normal_W) > std::cos(params_.contact_match_angle_rad);
      });
      Eigen::Vector3d n = e.normal_W - e.normal_W.dot(d) * d;
      for (const Eigen::Vector3d& b : basis) {
        n -= n.dot(b) * b;
      }
      if (!kept && n.norm() > 0.1) {
        basis.push_back(n.normalized());
      }
    }
    if (!basis.empty()) {
      fit_projector.setZero();
      for (const Eigen::Vector3d& b : basis) {
        fit_projector += b * b.transpose();
      }
    }
  }
  const Pose fitted =
      with_rotation(p_approach + fit_projector * (p_goal - p_approach), step.goal_X_WO.linear());
  activity_ = into ? "aligning with the insertion axis" : "fitting between the faces";
  if (Failure f = move_object(fitted, params_.guarded_speed_m_s, Phase::kTransit)) {
    return f;
  }
  const double length = (p_goal - fitted.translation()).dot(d);
  if (length > step.max_travel_m + params_.chain_tolerance_m) {
    return "the insertion is " + mm(length) + " long, beyond the max travel of " +
           mm(step.max_travel_m);
  }
  begin_phase(at_goal, step.goal_X_WO);
  activity_ = into ? "inserting along the axis" : "inserting between the faces";
  inserting_ = true;
  Failure f = move_object(step.goal_X_WO, params_.guarded_speed_m_s, Phase::kMacro);
  inserting_ = false;
  return f;
}

PlanRun::Failure PlanRun::move_object(const Pose& X_WO, double speed, Phase phase) {
  const Pose from = X_WG_command_ * grasp_.X_OG.inverse();
  const PoseError span = pose_error(from, X_WO);
  const double duration =
      std::max(span.translation_m / speed, span.rotation_rad / params_.rotation_speed_rad_s);
  const int steps = static_cast<int>(std::ceil(duration / world_.time_step_s() - 1e-9));
  for (int k = 1; k <= steps; ++k) {
    const Pose X_WOk = interpolate(from, X_WO, static_cast<double>(k) / steps);
    if (Failure f = tick(X_WOk * grasp_.X_OG, phase)) {
      return f;
    }
  }
  return std::nullopt;
}

PlanRun::Failure PlanRun::move_gripper(const Pose& X_WG, double speed, Phase phase) {
  const Pose from = X_WG_command_;
  const PoseError span = pose_error(from, X_WG);
  const double duration =
      std::max(span.translation_m / speed, span.rotation_rad / params_.rotation_speed_rad_s);
  const int steps = static_cast<int>(std::ceil(duration / world_.time_step_s() - 1e-9));
  for (int k = 1; k <= steps; ++k) {
    if (Failure f = tick(interpolate(from, X_WG, static_cast<double>(k) / steps), phase)) {
      return f;
    }
  }
  return std::nullopt;
}

PlanRun::Failure PlanRun::tick(const Pose& X_WG, Phase phase) {
  world_.set_gripper_pose(X_WG);
  X_WG_command_ = X_WG;
  const Pose X_WOt = X_WG * X_GO_held_;  // t: where the held object should be
  if (world_.held()) {
    world_.set_object_target(X_WOt);
  }
  world_.step();
  if (world_.time_s() - step_start_s_ > kMaxStepSimulated) {
    return "the step takes more than " + std::to_string(static_cast<int>(kMaxStepSimulated)) +
           " s of simulated time";
  }
  world_.contacts(params_.contact_distance_m, contacts_);
  // The kinematic gripper meets fixed bodies without forces: overlap is its collision.
  for (const BodyContact& c : contacts_) {
    if (c.gripper && c.distance_m < -params_.collision_depth_m) {
      return "the gripper touches " + world_.environment_id(c.environment_index) + " while " +
             activity_;
    }
  }
  track(world_.time_s());
  if (phase != Phase::kRelease) {
    // A contact that only grazes (an edge sliding along a coplanar face) is no collision.
    const double min_impulse = params_.collision_force_n * world_.time_step_s();
    for (const Tracked& c : tracked_) {
      if (!c.allowed &&
          (c.impulse_N_s > min_impulse || c.distance_m < -params_.collision_depth_m)) {
        return unexpected(c, X_WG * grasp_.X_OG.inverse());
      }
    }
  }
  if (world_.held()) {
    const PoseError lag = pose_error(world_.object_pose(), X_WOt);
    if (lag.translation_m > params_.jam_lag_m || lag.rotation_rad > params_.jam_angle_rad) {
      double impulse = 0.0;
      std::string against;
      for (const Tracked& c : tracked_) {
        impulse += c.impulse_N_s;
        against += (against.empty() ? "" : ", ") + describe(c.environment, c.normal_W);
      }
      char force[32];
      std::snprintf(force, sizeof force, "%.2f N", impulse / world_.time_step_s());
      return std::string(inserting_ ? "jammed" : "blocked") + " while " + activity_ +
             ": the object lags its commanded pose by " + mm(lag.translation_m) + " and " +
             deg(lag.rotation_rad) + ", held by " + (against.empty() ? "nothing" : against) +
             " with a contact force of " + force;
    }
  }
  return std::nullopt;
}

std::string PlanRun::unexpected(const Tracked& contact, const Pose& X_WO) const {
  std::string why = "unexpected contact with " + describe(contact.environment, contact.normal_W) +
                    " while " + activity_;
  if (goal_) {
    const Eigen::Vector3d to_goal = goal_->translation() - X_WO.translation();
    const double ahead = direction_.isZero() ? to_goal.norm() : to_goal.dot(direction_);
    why += ", " + mm(std::abs(ahead)) + (ahead >= 0.0 ? " before" : " beyond") +
           " the goal configuration";
    if (const std::optional<std::string> inside = relation_classifier::find_penetration(
            *scene_.shape, *goal_, scene_.environment,
            params_.identification.contacts.distance_tolerance_m)) {
      why += ", which " + *inside;
    }
  }
  return why;
}

void PlanRun::begin_phase(std::vector<Expected> expected, std::optional<Pose> goal) {
  expected_ = std::move(expected);
  goal_ = std::move(goal);
  direction_.setZero();
  if (goal_) {
    const Eigen::Vector3d span =
        goal_->translation() - (X_WG_command_ * grasp_.X_OG.inverse()).translation();
    if (span.norm() > 1e-9) {
      direction_ = span.normalized();
    }
  }
  // The contacts the phase starts with may also end and come back (a face sliding along).
  kept_.clear();
  for (Tracked& c : tracked_) {
    c.allowed = true;
    c.target = false;
    kept_.push_back({c.environment, c.normal_W});
  }
}

bool PlanRun::matches(const std::vector<Expected>& contacts, int environment,
                      const Eigen::Vector3d& normal_W) const {
  const double cos_match = std::cos(params_.contact_match_angle_rad);
  return std::any_of(contacts.begin(), contacts.end(), [&](const Expected& e) {
    return e.environment == environment && e.normal_W.dot(normal_W) > cos_match;
  });
}

void PlanRun::track(double time_s) {
  const double cos_match = std::cos(params_.contact_match_angle_rad);
  const auto event = [&](const Tracked& c, bool began) {
    if (report_ != nullptr && report_->contacts.size() < kMaxEventsPerStep) {
      report_->contacts.push_back(ContactEvent{
          time_s - step_start_s_, world_.environment_id(c.environment), c.normal_W, began});
    }
  };
  for (Tracked& c : tracked_) {
    c.seen = false;
    c.impulse_N_s = 0.0;
    c.distance_m = std::numeric_limits<double>::infinity();
    c.points = 0;
  }
  for (const BodyContact& b : contacts_) {
    if (b.gripper) {
      continue;
    }
    auto it = std::find_if(tracked_.begin(), tracked_.end(), [&](const Tracked& c) {
      return c.environment == b.environment_index && c.normal_W.dot(b.normal_W) > cos_match;
    });
    if (it == tracked_.end()) {
      Tracked c;
      c.environment = b.environment_index;
      c.normal_W = b.normal_W;
      const bool kept = matches(kept_, b.environment_index, b.normal_W);
      c.target = !kept && matches(expected_, b.environment_index, b.normal_W);
      c.allowed = kept || c.target;
      tracked_.push_back(c);
      event(c, true);
      it = tracked_.end() - 1;
    }
    it->seen = true;
    it->missed_steps = 0;
    it->impulse_N_s += b.impulse_N_s;
    it->distance_m = std::min(it->distance_m, b.distance_m);
    it->p_W = (it->p_W * it->points + b.p_W) / (it->points + 1);
    ++it->points;
  }
  for (auto it = tracked_.begin(); it != tracked_.end();) {
    if (!it->seen && ++it->missed_steps >= kEndAfterSteps) {
      event(*it, false);
      it = tracked_.erase(it);
    } else {
      ++it;
    }
  }
}

std::vector<PlanRun::Expected> PlanRun::contacts_at(const Pose& X_WO) const {
  std::vector<Expected> expected;
  for (const ContactPair& c : relation_classifier::find_contacts(
           *scene_.shape, X_WO, scene_.environment, params_.identification.contacts)) {
    const int index = scene_.environment.find(c.environment_instance_id);
    if (index >= 0) {
      expected.push_back({index, c.normal_W, c.manipulated_face});
    }
  }
  return expected;
}

PlanRun::Failure PlanRun::check_relation(const planner::PlanStep& step) {
  scene_.X_WO = world_.object_pose();
  try {
    const relation_classifier::RelationState state =
        relation_classifier::identify_relation(scene_, params_.identification);
    if (state.relation != step.to_relation) {
      return std::string("ended in relation ") + relation_classifier::to_letter(state.relation) +
             ", not " + relation_classifier::to_letter(step.to_relation) + " as planned";
    }
  } catch (const relation_classifier::InputError& e) {
    return std::string("ended penetrating the environment: ") + e.what();
  }
  return std::nullopt;
}

std::string PlanRun::describe(int environment, const Eigen::Vector3d& normal_W) const {
  return world_.environment_id(environment) + " (normal " + vector_text(normal_W) + ")";
}

}  // namespace apo::executor

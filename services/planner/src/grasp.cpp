#include "apo/planner/grasp.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>

namespace apo::planner {
namespace {

std::string waypoint_name(const PlanStep& step, std::size_t i) {
  if (i == 0) {
    return "entry";
  }
  if (i <= step.via_X_WO.size()) {
    return "via point " + std::to_string(i - 1);
  }
  return i == step.via_X_WO.size() + 1 ? "approach" : "goal";
}

Pose interpolate(const Pose& a, const Pose& b, double t) {
  const Eigen::Quaterniond qa(a.linear());
  const Eigen::Quaterniond qb(b.linear());
  Pose X = Pose::Identity();
  X.linear() = qa.slerp(t, qb).toRotationMatrix();
  X.translation() = (1.0 - t) * a.translation() + t * b.translation();
  return X;
}

std::string format_margin(double opening, double max_opening) {
  std::ostringstream s;
  s << "opening " << opening << " m exceeds the gripper's maximum " << max_opening << " m";
  return s.str();
}

}  // namespace

std::vector<Pose> step_waypoints(const PlanStep& step) {
  std::vector<Pose> waypoints;
  waypoints.reserve(step.via_X_WO.size() + 3);
  waypoints.push_back(step.entry_X_WO);
  waypoints.insert(waypoints.end(), step.via_X_WO.begin(), step.via_X_WO.end());
  waypoints.push_back(step.approach_X_WO);
  waypoints.push_back(step.goal_X_WO);
  return waypoints;
}

std::optional<std::string> find_gripper_collision(
    const Grasp& grasp, const Gripper& gripper, std::span<const PlanStep> steps,
    std::span<const std::vector<ConvexBody>* const> environments, const PlannerParams& params) {
  // The first body of `bodies` that the gripper at X_WG hits, or nullptr.
  const auto body_hit = [&](const Pose& X_WG,
                            const std::vector<ConvexBody>& bodies) -> const ConvexBody* {
    for (const OrientedBox& box : gripper_boxes(gripper, grasp.opening_m, X_WG)) {
      for (const ConvexBody& body : bodies) {
        if (intersects(box, body, params.collision_margin_m)) {
          return &body;
        }
      }
    }
    return nullptr;
  };
  const auto hit_text = [&](const ConvexBody& body, const std::string& where) {
    return "hits " + body.instance_id + " (part '" + body.part_name + "') " + where;
  };
  const auto environment = [&](std::size_t s) -> const std::vector<ConvexBody>* {
    const std::vector<ConvexBody>* bodies = s < environments.size() ? environments[s] : nullptr;
    return bodies != nullptr && !bodies->empty() ? bodies : nullptr;
  };
  const auto step_text = [&](std::size_t s) {
    return "step " + std::to_string(s) + " (" + std::string(to_string(steps[s].task_model)) + ")";
  };
  // The open gripper going `distance` back along its approach axis from the grasp on the object
  // at X_WO, sampled every sample_step_m.
  const auto check_retreat = [&](const Pose& X_WO, const std::vector<ConvexBody>& bodies,
                                 const std::string& what) -> std::optional<std::string> {
    const double distance = params.grasp_approach_m;
    const auto n =
        static_cast<std::size_t>(std::max(1.0, std::ceil(distance / params.sample_step_m)));
    for (std::size_t i = 0; i <= n; ++i) {
      const double back = distance * static_cast<double>(i) / static_cast<double>(n);
      const Pose X_WG = X_WO * grasp.X_OG * Eigen::Translation3d(0.0, 0.0, -back);
      if (const ConvexBody* body = body_hit(X_WG, bodies)) {
        return hit_text(*body, what);
      }
    }
    return std::nullopt;
  };

  if (!steps.empty() && params.grasp_approach_m > 0.0) {
    if (const std::vector<ConvexBody>* bodies = environment(0)) {
      if (auto hit =
              check_retreat(steps.front().entry_X_WO, *bodies,
                            "while reaching for the grasp at the entry of " + step_text(0))) {
        return hit;
      }
    }
  }
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const PlanStep& step = steps[s];
    const std::vector<ConvexBody>* bodies = environment(s);
    if (bodies == nullptr) {
      continue;
    }
    const std::vector<Pose> waypoints = step_waypoints(step);
    for (std::size_t w = 0; w + 1 < waypoints.size(); ++w) {
      const Pose& a = waypoints[w];
      const Pose& b = waypoints[w + 1];
      const double distance = (b.translation() - a.translation()).norm();
      const double angle = rotation_angle(a.linear().transpose() * b.linear());
      const auto n =
          static_cast<std::size_t>(std::max({1.0, std::ceil(distance / params.sample_step_m),
                                             std::ceil(angle / params.sample_step_rad)}));
      // The first segment includes its start; later ones start where the previous ended.
      for (std::size_t i = w == 0 ? 0 : 1; i <= n; ++i) {
        const double t = static_cast<double>(i) / static_cast<double>(n);
        const ConvexBody* body = body_hit(interpolate(a, b, t) * grasp.X_OG, *bodies);
        if (body == nullptr) {
          continue;
        }
        std::string where;
        if (i == n) {
          where = "at the " + waypoint_name(step, w + 1);
        } else if (i == 0) {
          where = "at the " + waypoint_name(step, w);
        } else {
          where =
              "between the " + waypoint_name(step, w) + " and the " + waypoint_name(step, w + 1);
        }
        return hit_text(*body, where + " of " + step_text(s));
      }
    }
  }
  if (!steps.empty() && params.grasp_approach_m > 0.0) {
    const std::size_t last = steps.size() - 1;
    if (const std::vector<ConvexBody>* bodies = environment(last)) {
      if (auto hit = check_retreat(steps.back().goal_X_WO, *bodies,
                                   "while retreating from the goal of " + step_text(last))) {
        return hit;
      }
    }
  }
  return std::nullopt;
}

GraspChoice choose_grasp(const ObjectModel& model, const Gripper& gripper,
                         std::span<const PlanStep> steps,
                         std::span<const std::vector<ConvexBody>* const> environments,
                         const PlannerParams& params) {
  GraspChoice choice;
  for (const Grasp& grasp : model.grasps) {
    if (grasp.opening_m > gripper.max_opening_m) {
      choice.rejected.push_back({grasp.id, format_margin(grasp.opening_m, gripper.max_opening_m)});
      continue;
    }
    if (auto hit = find_gripper_collision(grasp, gripper, steps, environments, params)) {
      choice.rejected.push_back({grasp.id, std::move(*hit)});
      continue;
    }
    choice.grasp = grasp;
    return choice;
  }
  return choice;
}

}  // namespace apo::planner

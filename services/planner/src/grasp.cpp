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
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const PlanStep& step = steps[s];
    const std::vector<ConvexBody>* bodies = s < environments.size() ? environments[s] : nullptr;
    if (bodies == nullptr || bodies->empty()) {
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
        const Pose X_WG = interpolate(a, b, t) * grasp.X_OG;
        for (const OrientedBox& box : gripper_boxes(gripper, grasp.opening_m, X_WG)) {
          for (const ConvexBody& body : *bodies) {
            if (!intersects(box, body, params.collision_margin_m)) {
              continue;
            }
            std::string where;
            if (i == n) {
              where = "at the " + waypoint_name(step, w + 1);
            } else if (i == 0) {
              where = "at the " + waypoint_name(step, w);
            } else {
              where = "between the " + waypoint_name(step, w) + " and the " +
                      waypoint_name(step, w + 1);
            }
            return "hits " + body.instance_id + " (part '" + body.part_name + "') " + where +
                   " of step " + std::to_string(s) + " (" +
                   std::string(to_string(step.task_model)) + ")";
          }
        }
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

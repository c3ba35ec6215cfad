#include "apo/planner/grasp.hpp"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/planner/demons.hpp"
#include "apo/planner/planner.hpp"
#include "scenes.hpp"

namespace apo::planner {
namespace {

using Eigen::Vector3d;
using testing::at;
using testing::Scene;
using testing::SceneBuilder;

constexpr double kPi = 3.14159265358979323846;

// The castle slides along the table into a wall under an overhang (A-to-C): the overhang is right
// above the goal, where every top grasp's palm would be; the fingers of side_+x would be in the
// wall.
SceneBuilder overhang() {
  return std::move(SceneBuilder()
                       .box("wall", {0.05, -0.1, 0.0}, {0.07, 0.1, 0.09})
                       .box("overhang", {-0.06, -0.1, 0.09}, {0.07, 0.1, 0.10}));
}

TEST(GraspChoice, TopGraspUnderAnOverhangGivesWayToASideGrasp) {
  const Scene scene =
      overhang().in_scene("castle-2", "castle", {at(-0.04, 0.0, 0.04), at(0.0, 0.0, 0.04)});
  ASSERT_EQ(scene.path_letters(), "AC");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  EXPECT_EQ(plan.grasp.id, "side_-x");
  ASSERT_EQ(plan.rejected_grasps.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NE(plan.rejected_grasps[i].reason.find("hits overhang"), std::string::npos)
        << plan.rejected_grasps[i].grasp_id << ": " << plan.rejected_grasps[i].reason;
  }
  EXPECT_EQ(plan.rejected_grasps[0].grasp_id, "top_center");
  EXPECT_NE(plan.rejected_grasps[0].reason.find("of step 0 (A-to-C)"), std::string::npos)
      << plan.rejected_grasps[0].reason;
  EXPECT_EQ(plan.rejected_grasps[3].grasp_id, "side_+x");
  EXPECT_NE(plan.rejected_grasps[3].reason.find("hits wall"), std::string::npos);
}

TEST(GraspChoice, NoCollisionFreeGraspFailsNamingTheObjectsHit) {
  const Scene scene =
      overhang()
          .box("post", {-0.15, -0.1, 0.0}, {-0.10, 0.1, 0.09})
          .in_scene("castle-2", "castle", {at(-0.04, 0.0, 0.04), at(0.0, 0.0, 0.04)});
  const TaskPlan plan = scene.plan();
  EXPECT_FALSE(plan.ok());
  EXPECT_EQ(plan.failure, PlanFailure::kNoGrasp);
  EXPECT_EQ(plan.rejected_grasps.size(), 5u);
  for (const char* name : {"castle-2", "overhang", "wall", "post", "side_-x"}) {
    EXPECT_NE(plan.reason.find(name), std::string::npos) << name << " in: " << plan.reason;
  }
  EXPECT_FALSE(plan.steps.empty());  // the chain is there; only the grasp is missing
}

TEST(GraspChoice, AGraspFromBelowHitsTheTable) {
  const ModelLibrary& models = testing::deploy_models();
  const PlacedModel table{"work-table", &models.get("work_table"), Pose::Identity()};
  const std::vector<ConvexBody> bodies = convex_bodies(table);
  PlanStep step;
  step.task_model = TaskModelKind::kSToA;
  step.entry_X_WO = at(0.0, 0.0, 0.08);
  step.approach_X_WO = at(0.0, 0.0, 0.07);
  step.goal_X_WO = at(0.0, 0.0, 0.04);
  Grasp below;
  below.id = "below";
  below.X_OG = at(0.0, 0.0, -0.03);  // G's z = O's z: the palm under the castle
  below.opening_m = 0.07;
  const std::vector<PlanStep> steps{step};
  const std::vector<const std::vector<ConvexBody>*> environments{&bodies};
  const Gripper gripper;
  const auto hit = find_gripper_collision(below, gripper, steps, environments, PlannerParams{});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NE(hit->find("hits work-table (part 'slab')"), std::string::npos) << *hit;
  EXPECT_NE(hit->find("of step 0 (S-to-A)"), std::string::npos) << *hit;
  Grasp above = models.get("castle").grasps.front();
  EXPECT_FALSE(find_gripper_collision(above, gripper, steps, environments, PlannerParams{}));
}

// The castle carried 10 cm along x at 4 cm (one S-to-A step) under a plate 13 to 14 cm high: the
// gripper's palm (up to 11.2 cm over the path) passes under it, but reaching down 3 cm for the
// grasp at the entry, or retreating as far after the release at the goal, it would hit the plate.
TEST(GraspChoice, TheApproachToTheGraspAndTheRetreatAreChecked) {
  const ModelLibrary& models = testing::deploy_models();
  PlanStep step;
  step.task_model = TaskModelKind::kSToA;
  step.entry_X_WO = at(-0.1, 0.0, 0.04);
  step.approach_X_WO = at(-0.05, 0.0, 0.04);
  step.goal_X_WO = at(0.0, 0.0, 0.04);
  const std::vector<PlanStep> steps{step};
  const Grasp top = models.get("castle").grasps.front();
  const Gripper gripper;
  const auto hit_with_plate_over = [&](double x_min, double x_max, double approach_m) {
    ObjectModel plate;
    plate.id = "plate";
    plate.convex_parts.push_back(
        make_box_part("slab", Vector3d(x_min, -0.1, 0.13), Vector3d(x_max, 0.1, 0.14)));
    const PlacedModel placed{"plate-1", &plate, Pose::Identity()};
    const std::vector<ConvexBody> bodies = convex_bodies(placed);
    const std::vector<const std::vector<ConvexBody>*> environments{&bodies};
    PlannerParams params;
    params.grasp_approach_m = approach_m;
    return find_gripper_collision(top, gripper, steps, environments, params);
  };
  const auto at_entry = hit_with_plate_over(-0.13, -0.07, 0.03);
  ASSERT_TRUE(at_entry.has_value());
  EXPECT_EQ(*at_entry,
            "hits plate-1 (part 'slab') while reaching for the grasp at the entry of step 0 "
            "(S-to-A)");
  const auto at_goal = hit_with_plate_over(-0.03, 0.03, 0.03);
  ASSERT_TRUE(at_goal.has_value());
  EXPECT_EQ(*at_goal,
            "hits plate-1 (part 'slab') while retreating from the goal of step 0 (S-to-A)");
  EXPECT_FALSE(hit_with_plate_over(-0.13, 0.03, 0.0).has_value());
  EXPECT_FALSE(hit_with_plate_over(-0.13, 0.03, 0.015).has_value());
}

TEST(GraspChoice, AGraspWiderThanTheGripperIsRejected) {
  ObjectModel castle = testing::deploy_models().get("castle");
  castle.grasps.resize(1);
  castle.grasps[0].opening_m = 0.09;
  const GraspChoice choice = choose_grasp(castle, Gripper{}, {}, {}, PlannerParams{});
  EXPECT_FALSE(choice.grasp.has_value());
  ASSERT_EQ(choice.rejected.size(), 1u);
  EXPECT_NE(choice.rejected[0].reason.find("exceeds the gripper"), std::string::npos);
}

// An independent check of a plan's grasp: points of the gripper's boxes (a 5 x 5 x 5 grid each)
// along every segment (1 cm steps) must lie outside every environmental object's polyhedron.
std::string point_collision(const Scene& scene, const TaskPlan& plan) {
  const std::string& id = scene.transition.manipulated_instance_id;
  for (const PlanStep& step : plan.steps) {
    const std::vector<Pose> waypoints = step_waypoints(step);
    for (std::size_t w = 0; w + 1 < waypoints.size(); ++w) {
      const Vector3d a = waypoints[w].translation();
      const Vector3d b = waypoints[w + 1].translation();
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
      for (int i = 0; i <= n; ++i) {
        const double t = static_cast<double>(i) / n;
        Pose X_WO = waypoints[w];
        X_WO.linear() = Eigen::Quaterniond(waypoints[w].linear())
                            .slerp(t, Eigen::Quaterniond(waypoints[w + 1].linear()))
                            .toRotationMatrix();
        X_WO.translation() = (1 - t) * a + t * b;
        for (const OrientedBox& box :
             gripper_boxes(scene.workcell.gripper, plan.grasp.opening_m, X_WO * plan.grasp.X_OG)) {
          for (int u = -2; u <= 2; ++u) {
            for (int v = -2; v <= 2; ++v) {
              for (int s = -2; s <= 2; ++s) {
                const Vector3d p = box.X_WB * Vector3d(box.half_size_m.x() * u / 2.0,
                                                       box.half_size_m.y() * v / 2.0,
                                                       box.half_size_m.z() * s / 2.0);
                for (const ObjectInstance& o : scene.post.objects) {
                  if (o.instance_id == id) {
                    continue;
                  }
                  const Polyhedron& shape = scene.models.get(o.model_id).shape;
                  if (shape.bounds_in_world(o.X_WO).contains(p) &&
                      shape.contains(o.X_WO.inverse() * p)) {
                    return o.instance_id + " at step " + std::to_string(step.index);
                  }
                }
              }
            }
          }
        }
      }
    }
  }
  return {};
}

TEST(GraspProperty, PlansNeverContainAGraspThatCollides) {
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int ok = 0;
  int no_grasp = 0;
  int other_grasp = 0;
  for (int n = 0; n < 40; ++n) {
    const double gx = -0.25 + 0.5 * unit(rng);
    const double gy = -0.15 + 0.3 * unit(rng);
    const double yaw = 2 * kPi * unit(rng);
    const Pose goal = at(gx, gy, 0.04, 0.0, 0.0, yaw);
    // The castle's footprint at the goal, kept 3 mm clear of the clutter.
    Eigen::AlignedBox3d keep_out =
        testing::deploy_models().get("castle").shape.bounds_in_world(goal);
    keep_out.min().array() -= 0.003;
    keep_out.max().array() += 0.003;
    SceneBuilder builder;
    const int boxes = 2 + static_cast<int>(unit(rng) * 5);
    for (int b = 0, placed = 0; placed < boxes && b < 100; ++b) {
      const Vector3d centre(gx - 0.12 + 0.24 * unit(rng), gy - 0.12 + 0.24 * unit(rng), 0.0);
      const Vector3d half(0.005 + 0.03 * unit(rng), 0.005 + 0.03 * unit(rng), 0.0);
      const bool floating = unit(rng) < 0.3;
      const double bottom = floating ? 0.05 + 0.1 * unit(rng) : 0.0;
      const double top = bottom + 0.02 + 0.13 * unit(rng);
      const Eigen::AlignedBox3d box(Vector3d(centre.x() - half.x(), centre.y() - half.y(), bottom),
                                    Vector3d(centre.x() + half.x(), centre.y() + half.y(), top));
      if (box.intersects(keep_out)) {
        continue;
      }
      builder.box("clutter-" + std::to_string(placed++), box.min(), box.max());
    }
    const Scene scene = builder.from_warehouse("castle-1", {translated(goal, {0, 0, 0.3}), goal});
    ASSERT_EQ(scene.path_letters(), "SA") << "scene " << n;
    const TaskPlan plan = scene.plan();
    if (plan.ok()) {
      ++ok;
      other_grasp += plan.rejected_grasps.empty() ? 0 : 1;
      EXPECT_EQ(point_collision(scene, plan), "") << "scene " << n << ", grasp " << plan.grasp.id;
    } else {
      ++no_grasp;
      EXPECT_EQ(plan.failure, PlanFailure::kNoGrasp) << "scene " << n << ": " << plan.reason;
    }
  }
  // Every outcome occurs, so the property is exercised: the first grasp, a later one, none.
  EXPECT_GT(ok - other_grasp, 0);
  EXPECT_GT(other_grasp, 0);
  EXPECT_GT(no_grasp, 0);
}

}  // namespace
}  // namespace apo::planner

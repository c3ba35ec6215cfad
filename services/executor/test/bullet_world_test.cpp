// The Bullet world: parts shrunk by the margin so face contacts are real and clearances stay,
// compounds for non-convex objects, the servo of the held object, the kinematic gripper.

#include "bullet_world.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::executor {
namespace {

using testing::at;

const ObjectModel& model(const char* id) { return testing::deploy_models().get(id); }

// Steps `world` for `seconds`.
void run(BulletWorld& world, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds / world.time_step_s()));
  for (int i = 0; i < steps; ++i) {
    world.step();
  }
}

TEST(ShrunkParts, AreTheModelsPartsMovedInByTheMargin) {
  const auto stick = shrunk_parts(model("stick"), 1e-4);
  ASSERT_EQ(stick.size(), 1u);
  ASSERT_EQ(stick[0].size(), 8u);
  for (const Eigen::Vector3d& p : stick[0]) {
    EXPECT_NEAR(std::abs(p.x()), 0.0097, 1e-12);
    EXPECT_NEAR(std::abs(p.y()), 0.0097, 1e-12);
    EXPECT_NEAR(std::abs(p.z()), 0.0499, 1e-12);
  }
  // The block with a hole: four walls; the castle: body and three merlons.
  EXPECT_EQ(shrunk_parts(model("block"), 1e-4).size(), 4u);
  EXPECT_EQ(shrunk_parts(model("castle"), 1e-4).size(), 4u);
}

TEST(ShrunkParts, WithoutPartsTheHullIsUsed) {
  ObjectModel m = model("stick");
  m.convex_parts.clear();
  const auto parts = shrunk_parts(m, 1e-4);
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].size(), 8u);
}

TEST(ShrunkParts, APartThinnerThanTwiceTheMarginIsAnError) {
  EXPECT_THROW(shrunk_parts(model("stick"), 0.01), std::invalid_argument);
}

TEST(BulletWorld, ACastleOnTheTableStaysWhereItIs) {
  BulletWorld world(SimulationSettings{});
  world.add_environment("work-table", model("work_table"), Pose::Identity());
  world.add_object(model("castle"), at(0.0, 0.0, 0.04));
  run(world, 1.0);
  const PoseError e = pose_error(world.object_pose(), at(0.0, 0.0, 0.04));
  EXPECT_LT(e.translation_m, 2e-5);
  EXPECT_LT(e.rotation_rad, 1e-3);
  std::vector<BodyContact> contacts;
  world.contacts(1e-4, contacts);
  ASSERT_FALSE(contacts.empty());
  for (const BodyContact& c : contacts) {
    EXPECT_FALSE(c.gripper);
    EXPECT_EQ(world.environment_id(c.environment_index), "work-table");
    EXPECT_GT(c.normal_W.z(), 0.999);
    EXPECT_NEAR(c.distance_m, 0.0, 2e-5);
  }
}

TEST(BulletWorld, AStickSlidesDownTheHoleWithoutTouchingItsWalls) {
  // 0.2 mm clearance on each side: with Bullet's default margins the stick would stick.
  BulletWorld world(SimulationSettings{});
  world.add_environment("work-table", model("work_table"), Pose::Identity());
  world.add_environment("block-1", model("block"), at(0.0, 0.0, 0.02));
  world.add_object(model("stick"), at(0.0, 0.0, 0.06));
  std::vector<BodyContact> contacts;
  for (int i = 0; i < 240; ++i) {
    world.step();
    world.contacts(1e-4, contacts);
    for (const BodyContact& c : contacts) {
      EXPECT_EQ(world.environment_id(c.environment_index), "work-table") << "at step " << i;
    }
  }
  EXPECT_NEAR(world.object_pose().translation().z(), 0.05, 2e-5);
  EXPECT_NEAR(world.object_pose().translation().x(), 0.0, 1e-5);
}

TEST(BulletWorld, TheHeldObjectFollowsItsTargetUntilAContactStopsIt) {
  BulletWorld world(SimulationSettings{});
  world.add_environment("work-table", model("work_table"), Pose::Identity());
  world.add_object(model("block"), at(0.0, 0.0, 0.05));
  world.set_held(true);
  // Free space: dead-beat, also with a rotation.
  world.set_object_target(at(0.001, 0.0, 0.05, 0.0, 0.0, 0.01));
  world.step();
  EXPECT_LT(pose_error(world.object_pose(), at(0.001, 0.0, 0.05, 0.0, 0.0, 0.01)).translation_m,
            1e-6);
  // A target 1 mm inside the table: the block stops on it and presses.
  for (int i = 0; i < 120; ++i) {
    world.set_object_target(at(0.001, 0.0, 0.02 - 0.001 * std::min(1.0, i / 60.0)));
    world.step();
  }
  EXPECT_NEAR(world.object_pose().translation().z(), 0.02, 5e-5);
  std::vector<BodyContact> contacts;
  world.contacts(1e-4, contacts);
  ASSERT_FALSE(contacts.empty());
  double impulse = 0.0;
  for (const BodyContact& c : contacts) {
    impulse += c.impulse_N_s;
  }
  EXPECT_GT(impulse, 0.0);
}

TEST(BulletWorld, TheGripperReportsItsContacts) {
  BulletWorld world(SimulationSettings{});
  world.add_environment("work-table", model("work_table"), Pose::Identity());
  world.add_object(model("block"), at(0.2, 0.0, 0.02));
  // Fingers 4 cm long pointing down (G's z is -z of the world), centred 1 cm above the table.
  const Pose X_WG = at(0.0, 0.0, 0.0301, 3.14159265358979323846, 0.0, 0.0);
  world.add_gripper(testing::paper_workcell().gripper, 0.07, X_WG);
  std::vector<BodyContact> contacts;
  world.step();
  world.contacts(1e-4, contacts);
  EXPECT_TRUE(std::none_of(contacts.begin(), contacts.end(),
                           [](const BodyContact& c) { return c.gripper; }));
  world.set_gripper_pose(at(0.0, 0.0, 0.0199, 3.14159265358979323846, 0.0, 0.0));
  world.step();
  world.contacts(1e-4, contacts);
  const auto gripper = std::find_if(contacts.begin(), contacts.end(),
                                    [](const BodyContact& c) { return c.gripper; });
  ASSERT_NE(gripper, contacts.end());
  EXPECT_EQ(world.environment_id(gripper->environment_index), "work-table");
  EXPECT_GT(gripper->normal_W.z(), 0.999);
}

}  // namespace
}  // namespace apo::executor

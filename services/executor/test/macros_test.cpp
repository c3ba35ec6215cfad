// Every macro on every assembly arc (Table II): scenes of low fixtures (curbs and channel walls
// below the fingertips of the paper's gripper, or beside fingers that close along them), planned
// by the planner's core from the relation classifier's transition, executed in Bullet and
// verified. With the paper's tasks they run all thirteen assembly task models of Fig. 10.

#include <array>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/executor/executor.hpp"
#include "apo/planner/task_model.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using planner::TaskModelKind;
using testing::at;
using testing::describe;

struct Box {
  std::string id;
  Eigen::Vector3d min_W;
  Eigen::Vector3d max_W;
};

struct FixtureScene {
  std::string name;
  std::vector<Box> boxes;
  std::string object;
  Pose goal;
  std::vector<TaskModelKind> assembly;  // the plan after A-to-S and S-to-S
};

constexpr double kCurb = 0.0008;  // below the block's fingertips (2 mm) less the planner's margin
constexpr double kWall = 0.03;    // beside the fingers of a grasp closing along it
constexpr double kTall = 0.010;   // below the stick's fingertips (12 mm)
constexpr double kShort = 0.005;

// Walls around a 2 x 2 cm channel at the origin, pinwheel fashion as in
// deploy/scenarios/channel_*.json, at -x, +y, +x, -y; `heights` in that order. Lifted out, the
// stick keeps the faces of the tall walls longest.
std::vector<Box> channel(const std::array<double, 4>& heights) {
  return {{"wall-mx", {-0.11, -0.005, 0.0}, {-0.01, 0.055, heights[0]}},
          {"wall-py", {-0.005, 0.01, 0.0}, {0.055, 0.07, heights[1]}},
          {"wall-px", {0.01, -0.055, 0.0}, {0.07, 0.005, heights[2]}},
          {"wall-my", {-0.055, -0.07, 0.0}, {0.005, -0.01, heights[3]}}};
}

std::vector<FixtureScene> fixture_scenes() {
  using K = TaskModelKind;
  const Pose stick_goal = at(0.0, 0.0, 0.05);
  return {
      {"corner",
       {{"curb-x", {-0.05, -0.1, 0.0}, {-0.03, 0.1, kCurb}},
        {"curb-y", {-0.03, -0.05, 0.0}, {0.1, -0.03, kCurb}}},
       "block-1",
       at(0.0, 0.0, 0.02),
       {K::kSToA, K::kAToC, K::kCToF}},
      // 0.2 mm clearance on each side between the walls.
      {"slot",
       {{"wall-left", {-0.0502, -0.1, 0.0}, {-0.0302, 0.1, kWall}},
        {"wall-right", {0.0302, -0.1, 0.0}, {0.0502, 0.1, kWall}},
        {"curb-end", {-0.0302, -0.05, 0.0}, {0.0302, -0.03, kCurb}}},
       "block-1",
       at(0.0, 0.0, 0.02),
       {K::kSToB, K::kBToD, K::kDToG}},
      {"channel_a",
       channel({kTall, kShort, kShort, kShort}),
       "stick-1",
       stick_goal,
       {K::kSToA, K::kAToE, K::kEToH}},
      {"channel_b",
       channel({kTall, kShort, kTall, kShort}),
       "stick-1",
       stick_goal,
       {K::kSToA, K::kAToB, K::kBToE, K::kEToH}},
      {"channel_c",
       channel({kTall, kTall, kShort, kShort}),
       "stick-1",
       stick_goal,
       {K::kSToA, K::kAToC, K::kCToE, K::kEToH}},
      {"channel_d",
       channel({kTall, kTall, kTall, kShort}),
       "stick-1",
       stick_goal,
       {K::kSToA, K::kAToB, K::kBToD, K::kDToE, K::kEToH}},
  };
}

struct Planned {
  ModelLibrary models;
  testing::Task task;
};

Planned plan_scene(const FixtureScene& scene) {
  ModelLibrary models = testing::deploy_models();
  WorldModel pre = initial_world_model(testing::paper_workcell());
  for (const Box& b : scene.boxes) {
    pre.objects.push_back(testing::add_box(models, b.id, b.min_W, b.max_W));
  }
  testing::Task task =
      testing::make_task(pre, scene.object, scene.goal, 1, testing::paper_workcell(), models);
  return {std::move(models), std::move(task)};
}

std::vector<TaskModelKind> assembly_kinds(const planner::TaskPlan& plan) {
  std::vector<TaskModelKind> kinds;
  for (const planner::PlanStep& s : plan.steps) {
    if (s.task_model != TaskModelKind::kAToS && s.task_model != TaskModelKind::kSToS) {
      kinds.push_back(s.task_model);
    }
  }
  return kinds;
}

std::string names(const std::vector<TaskModelKind>& kinds) {
  std::string text;
  for (TaskModelKind k : kinds) {
    text += (text.empty() ? "" : " ") + std::string(planner::to_string(k));
  }
  return text;
}

class LowFixtures : public ::testing::TestWithParam<FixtureScene> {};

TEST_P(LowFixtures, ArePlannedExecutedAndVerified) {
  const FixtureScene& scene = GetParam();
  const Planned p = plan_scene(scene);
  ASSERT_TRUE(p.task.plan.ok()) << p.task.plan.reason;
  EXPECT_EQ(names(assembly_kinds(p.task.plan)), names(scene.assembly))
      << "path " << p.task.path_letters();
  const ExecutionReport r = Executor(p.models, testing::paper_workcell())
                                .execute(p.task.plan, p.task.pre, p.task.observation());
  EXPECT_TRUE(r.verified()) << describe(r);
  EXPECT_EQ(r.achieved.relation, p.task.transition.post.relation);
}

INSTANTIATE_TEST_SUITE_P(Scenes, LowFixtures, ::testing::ValuesIn(fixture_scenes()),
                         [](const auto& info) { return info.param.name; });

TEST(LowFixtures, WithThePaperTasksCoverAllThirteenAssemblyTaskModels) {
  std::set<TaskModelKind> covered;
  for (const FixtureScene& scene : fixture_scenes()) {
    covered.insert(scene.assembly.begin(), scene.assembly.end());
  }
  for (const testing::Task& t : testing::paper_tasks()) {
    const std::vector<TaskModelKind> kinds = assembly_kinds(t.plan);
    covered.insert(kinds.begin(), kinds.end());
  }
  for (const planner::AbstractTaskModel& m : planner::task_models()) {
    if (m.assembly_arc) {
      EXPECT_EQ(covered.count(m.kind), 1u) << planner::to_string(m.kind);
    }
  }
}

}  // namespace
}  // namespace apo::executor

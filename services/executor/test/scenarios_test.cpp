// Ground-truth coverage of the shipped demonstration scenarios (deploy/scenarios), without sensing
// and without DDS: each scenario is loaded and validated by the sensor simulator's core, and its
// tasks are played on the world models the scenario implies (the workcell's initial scene, then
// after each task the previous world with the task's object at its goal). For every task the
// relation classifier's core identifies the transition from the true pre and post worlds, the
// planner's core instantiates the chain of task models, and the executor runs the plan in Bullet
// and verifies it. Every task must produce the scenario's expected relation path, be grasped by
// the robot as by the person's hand in the scenario, and be VERIFIED; together the scenarios must
// exercise exactly the thirteen task models of Table II.

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/common/world_model.hpp"
#include "apo/executor/executor.hpp"
#include "apo/planner/planner.hpp"
#include "apo/planner/task_model.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/sensor_sim/scenario.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using planner::TaskModelKind;

std::filesystem::path scenario_dir() {
  return std::filesystem::path(testing::source_dir()) / "deploy" / "scenarios";
}

std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(scenario_dir())) {
    if (entry.path().extension() == ".json") {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// What became of one task of a scenario.
struct TaskOutcome {
  std::string label;  // "paper/3 stick-1"
  std::string expected_path;
  std::string path;  // the transition's, e.g. "SEH"; empty if it could not be identified
  // The plan's task models in execution order (with A-to-S and S-to-S).
  std::vector<TaskModelKind> task_models;
  bool planned = false;
  std::string grasp;           // the plan's
  std::string scenario_grasp;  // the person's hand's (the scenario's, by default the first)
  Verdict verdict = Verdict::kRejected;
  // Why it is not verified (the classifier's, the planner's or the executor's reason).
  std::string problem;
  std::string details;  // the execution report, for failure messages
};

std::string path_letters(const relation_classifier::Transition& transition) {
  std::string letters;
  for (const auto& step : transition.path) {
    letters += relation_classifier::to_letter(step.relation);
  }
  return letters;
}

// Plays scenario `name` on its true world models.
std::vector<TaskOutcome> play(const std::string& name) {
  const sensor_sim::Scenario scenario =
      sensor_sim::load_scenario(scenario_dir() / (name + ".json"));
  const relation_classifier::ShapeLibrary shapes(scenario.models);
  const Executor executor(scenario.models, scenario.workcell);
  std::vector<TaskOutcome> outcomes;
  WorldModel world = initial_world_model(scenario.workcell);
  std::uint64_t segment = 1;
  for (const sensor_sim::ScenarioTask& task : scenario.tasks) {
    TaskOutcome& out = outcomes.emplace_back();
    out.label = name + "/" + std::to_string(segment) + " " + task.instance_id;
    out.expected_path = task.expected_path;
    out.scenario_grasp = task.grasp_id;

    WorldModel pre = world;
    pre.segment_id = segment;
    pre.phase = WorldPhase::kPre;
    pre.manipulated_instance_id.reset();
    WorldModel post = pre;
    post.phase = WorldPhase::kPost;
    post.manipulated_instance_id = task.instance_id;
    ObjectInstance* object = post.find(task.instance_id);
    if (object == nullptr) {
      out.problem = "no " + task.instance_id + " in the world";
      break;
    }
    object->X_WO = task.X_WO_goal;
    object->observed = true;
    world = post;
    ++segment;

    relation_classifier::Transition transition;
    try {
      transition = relation_classifier::identify_transition(&pre, post, shapes, &scenario.workcell);
    } catch (const std::exception& e) {
      out.problem = std::string("not identified: ") + e.what();
      continue;
    }
    out.path = path_letters(transition);
    const planner::TaskPlan plan =
        planner::plan_task(transition, pre, post, scenario.models, scenario.workcell);
    for (const planner::PlanStep& step : plan.steps) {
      out.task_models.push_back(step.task_model);
    }
    if (!plan.ok()) {
      out.problem = "no plan: " + plan.reason;
      continue;
    }
    out.planned = true;
    out.grasp = plan.grasp.id;
    const ExecutionReport report = executor.execute(plan, pre, observation_of(transition));
    out.verdict = report.verdict;
    out.problem = report.reason;
    out.details = testing::describe(report);
  }
  return outcomes;
}

std::string models_text(const std::vector<TaskModelKind>& kinds) {
  std::string text;
  for (const TaskModelKind kind : kinds) {
    text += (text.empty() ? "" : " ") + std::string(planner::to_string(kind));
  }
  return text;
}

class Scenario : public ::testing::TestWithParam<std::string> {};

TEST_P(Scenario, EveryTaskIsIdentifiedPlannedExecutedAndVerified) {
  const std::vector<TaskOutcome> outcomes = play(GetParam());
  ASSERT_FALSE(outcomes.empty());
  for (const TaskOutcome& t : outcomes) {
    EXPECT_EQ(t.path, t.expected_path) << t.label << ": the relation path is not the expected one";
    EXPECT_TRUE(t.planned) << t.label << " (path " << t.path << "): " << t.problem;
    if (t.planned) {
      // The scenario renders the person's hand where the robot's gripper will hold the part.
      EXPECT_EQ(t.grasp, t.scenario_grasp) << t.label << ": the robot grasps it otherwise";
      EXPECT_EQ(t.verdict, Verdict::kVerified)
          << t.label << " (path " << t.path << ", " << models_text(t.task_models) << "):\n"
          << t.details;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, Scenario, ::testing::ValuesIn(scenario_names()),
                         [](const auto& info) { return info.param; });

// The thirteen arcs of the procedure graph (Fig. 10, Table II) are each exercised by a verified
// task of some shipped scenario, and no scenario needs any other assembly model.
TEST(ShippedScenarios, TogetherCoverTheThirteenTaskModelsOfTableII) {
  std::map<TaskModelKind, std::vector<std::string>> verified_by;
  std::set<TaskModelKind> used;
  std::ostringstream table;
  table << std::left << std::setw(22) << "scenario/task" << std::setw(8) << "path" << std::setw(58)
        << "task models" << std::setw(12) << "grasp"
        << "verdict\n";
  for (const std::string& name : scenario_names()) {
    for (const TaskOutcome& t : play(name)) {
      const std::string verdict = !t.planned ? "no plan" : std::string(to_string(t.verdict));
      table << std::setw(22) << t.label << std::setw(8) << t.path << std::setw(58)
            << models_text(t.task_models) << std::setw(12) << t.grasp << verdict << "\n";
      for (const TaskModelKind kind : t.task_models) {
        if (!planner::task_model(kind).assembly_arc) {
          continue;
        }
        used.insert(kind);
        if (t.planned && t.verdict == Verdict::kVerified) {
          verified_by[kind].push_back(t.label);
        }
      }
    }
  }
  std::cout << table.str();
  std::set<TaskModelKind> arcs;
  for (const planner::AbstractTaskModel& model : planner::task_models()) {
    if (model.assembly_arc) {
      arcs.insert(model.kind);
    }
  }
  ASSERT_EQ(arcs.size(), 13u);
  const TaskModelKind table_ii[] = {
      TaskModelKind::kSToA, TaskModelKind::kSToB, TaskModelKind::kAToB, TaskModelKind::kAToC,
      TaskModelKind::kBToD, TaskModelKind::kSToE, TaskModelKind::kAToE, TaskModelKind::kBToE,
      TaskModelKind::kCToE, TaskModelKind::kDToE, TaskModelKind::kCToF, TaskModelKind::kDToG,
      TaskModelKind::kEToH};
  for (const TaskModelKind kind : table_ii) {
    EXPECT_TRUE(arcs.contains(kind)) << planner::to_string(kind);
    EXPECT_FALSE(verified_by[kind].empty())
        << planner::to_string(kind) << " is in no verified task of a shipped scenario";
  }
  EXPECT_EQ(used, arcs) << "the scenarios use assembly models outside Table II";
}

}  // namespace
}  // namespace apo::executor

// The shipped scenarios are physically right and together exercise all thirteen abstract task
// models of §III-D (the arcs of Fig. 10): each task's post configuration, replayed in order from
// the workcell's a priori scene, gives the relation path its scenario states (expected_path),
// as the relation classifier computes it.

#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/sensor_sim/scenario.hpp"
#include "test_paths.hpp"

namespace apo {
namespace {

using relation_classifier::ShapeLibrary;
using relation_classifier::Transition;

std::string letters(const Transition& t) {
  std::string s;
  for (const relation_classifier::PathStep& step : t.path) {
    s += relation_classifier::to_letter(step.relation);
  }
  return s;
}

// The task model arcs of a path: consecutive pairs of relations, without S-to-S transports.
std::set<std::string> arcs(const std::string& path) {
  std::set<std::string> out;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    if (path[i] != path[i + 1]) {
      out.insert(std::string{path[i], '-', path[i + 1]});
    }
  }
  return out;
}

// Replays a scenario: the path of every task.
std::vector<std::string> replay(const sensor_sim::Scenario& s) {
  const ShapeLibrary shapes(s.models);
  WorldModel state = initial_world_model(s.workcell);
  std::vector<std::string> paths;
  std::uint64_t segment = 1;
  for (const sensor_sim::ScenarioTask& task : s.tasks) {
    WorldModel pre = state;
    pre.segment_id = segment;
    pre.phase = WorldPhase::kPre;
    WorldModel post = state;
    post.segment_id = segment;
    post.phase = WorldPhase::kPost;
    post.find(task.instance_id)->X_WO = task.X_WO_goal;
    post.find(task.instance_id)->observed = true;
    post.manipulated_instance_id = task.instance_id;
    paths.push_back(
        letters(relation_classifier::identify_transition(&pre, post, shapes, &s.workcell)));
    post.manipulated_instance_id.reset();
    state = post;
    ++segment;
  }
  return paths;
}

TEST(ScenarioPathsTest, EveryTaskHasItsExpectedPath) {
  for (const std::string& name : sensing_test::shipped_scenarios()) {
    const sensor_sim::Scenario s = sensor_sim::load_scenario(sensing_test::scenario_file(name));
    const std::vector<std::string> paths = replay(s);
    ASSERT_EQ(paths.size(), s.tasks.size());
    for (std::size_t i = 0; i < paths.size(); ++i) {
      EXPECT_EQ(paths[i], s.tasks[i].expected_path)
          << name << " task " << i + 1 << " (" << s.tasks[i].instance_id << ")";
    }
  }
}

// The paper's demonstration (Figs. 14, 19, 20): the castle and the block are put on (S-to-A),
// the stick goes into the block's hole (S-to-E) and comes to stand on the crenel floor (E-to-H).
TEST(ScenarioPathsTest, PaperDemonstration) {
  const std::vector<std::string> paths =
      replay(sensor_sim::load_scenario(sensing_test::scenario_file("paper")));
  EXPECT_EQ(paths, (std::vector<std::string>{"SA", "SA", "SEH"}));
}

TEST(ScenarioPathsTest, ScenariosCoverTheThirteenTaskModels) {
  std::set<std::string> covered;
  for (const std::string& name : sensing_test::shipped_scenarios()) {
    for (const std::string& path :
         replay(sensor_sim::load_scenario(sensing_test::scenario_file(name)))) {
      const std::set<std::string> a = arcs(path);
      covered.insert(a.begin(), a.end());
    }
  }
  const std::set<std::string> fig10 = {"S-A", "S-B", "A-B", "A-C", "B-D", "S-E", "A-E",
                                       "B-E", "C-E", "D-E", "C-F", "D-G", "E-H"};
  EXPECT_EQ(covered, fig10);
}

}  // namespace
}  // namespace apo

#include "conversions.hpp"

#include <string>

#include <gtest/gtest.h>

#include "apo/msg/json.hpp"
#include "apo/msg/validate.hpp"
#include "scenes.hpp"

namespace apo::planner {
namespace {

using testing::at;
using testing::Scene;
using testing::SceneBuilder;

Scene castle_scene() {
  return SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
}

TEST(Conversions, PlanRoundTripsAndValidates) {
  const TaskPlan plan = castle_scene().plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  msg::TaskPlan m = to_msg(plan, 7);
  EXPECT_EQ(m.segment_id(), 7u);
  EXPECT_EQ(m.header().segment_id(), 7u);
  EXPECT_EQ(m.header().frame_id(), "world");
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  const TaskPlan back = from_msg(m);
  EXPECT_EQ(to_msg(back, 7), m);
  ASSERT_EQ(back.steps.size(), plan.steps.size());
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    EXPECT_EQ(back.steps[i].task_model, plan.steps[i].task_model);
    EXPECT_EQ(back.steps[i].macro, plan.steps[i].macro);
    EXPECT_LT(pose_error(back.steps[i].goal_X_WO, plan.steps[i].goal_X_WO).translation_m, 1e-12);
    EXPECT_EQ(back.steps[i].via_X_WO.size(), plan.steps[i].via_X_WO.size());
  }
  EXPECT_EQ(back.grasp.id, plan.grasp.id);
  // The JSON form names the enums as the IDL does.
  const nlohmann::json j = msg::to_json(m);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["goal_relation"], "A");
  EXPECT_EQ(j["steps"][2]["task_model"], "S-to-A");
  EXPECT_EQ(j["steps"][2]["macro"], "move-to-contact");
}

TEST(Conversions, FailedPlansCarryAReasonWithinTheLimit) {
  TaskPlan failed;
  failed.status = PlanStatus::kFailed;
  failed.reason = std::string(5000, 'x');
  const msg::TaskPlan m = to_msg(failed, 3);
  EXPECT_EQ(m.status(), msg::PLAN_FAILED);
  EXPECT_EQ(m.reason().size(), msg::Limits::kMaxTextLength);
  EXPECT_EQ(m.reason().substr(m.reason().size() - 3), "...");
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
}

// A failed plan's grasp is not validated, so it is not converted either: a zero quaternion there
// made from_msg throw on a valid sample (found by tests/fuzz: fuzz_cdr,
// regressions/cdr/failed-plan-invalid-grasp).
TEST(Conversions, AFailedPlansGraspIsIgnored) {
  msg::TaskPlan m;
  m.segment_id(1);
  m.header().segment_id(1);
  m.header().frame_id("world");
  m.status(msg::PLAN_FAILED);
  m.reason("no grasp fits");
  m.grasp().X_OG().orientation().w(0.0);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  const TaskPlan plan = from_msg(m);
  EXPECT_FALSE(plan.ok());
  EXPECT_EQ(plan.reason, "no grasp fits");
}

}  // namespace
}  // namespace apo::planner

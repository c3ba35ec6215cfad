#include "apo/planner/planner.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/planner/demons.hpp"
#include "scenes.hpp"

namespace apo::planner {
namespace {

using Eigen::Vector3d;
using relation_classifier::Relation;
using testing::at;
using testing::Scene;
using testing::SceneBuilder;

constexpr double kTol = 1e-9;
// Half the clearance of the stick in the block's hole (0.2 mm per side): the hole faces are the
// stick's faces moved out by this.
constexpr double kStickHalf = 0.0098;

::testing::AssertionResult near(const Pose& a, const Pose& b, double tol = 1e-9) {
  const PoseError e = pose_error(a, b);
  if (e.translation_m <= tol && e.rotation_rad <= tol) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "poses differ: [" << a.translation().transpose()
                                       << "] vs [" << b.translation().transpose() << "], "
                                       << e.translation_m << " m, " << e.rotation_rad << " rad";
}

::testing::AssertionResult near(const Vector3d& a, const Vector3d& b, double tol = 1e-9) {
  if ((a - b).norm() <= tol) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "[" << a.transpose() << "] vs [" << b.transpose() << "]";
}

std::vector<TaskModelKind> kinds(const TaskPlan& plan) {
  std::vector<TaskModelKind> k;
  for (const PlanStep& s : plan.steps) {
    k.push_back(s.task_model);
  }
  return k;
}

// Every plan: indices in order, each step starts where the previous ended (reverse
// instantiation: a model's goal is the next model's entry), the last ends at the post pose.
void expect_chained(const Scene& scene, const TaskPlan& plan) {
  ASSERT_FALSE(plan.steps.empty());
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    EXPECT_EQ(plan.steps[i].index, i);
    if (i > 0) {
      EXPECT_TRUE(near(plan.steps[i].entry_X_WO, plan.steps[i - 1].goal_X_WO)) << "step " << i;
    }
    const auto& model = task_model(plan.steps[i].task_model);
    EXPECT_EQ(plan.steps[i].macro, model.macro);
    EXPECT_EQ(plan.steps[i].from_relation, model.from_relation);
    EXPECT_EQ(plan.steps[i].to_relation, model.to_relation);
  }
  EXPECT_TRUE(near(plan.steps.back().goal_X_WO, scene.transition.X_WO_post));
}

// The slots of one assembly step, with the default offsets (3 cm approach, 1 cm start):
// approach = goal - d (fit + 3 cm); entry = `entry` if given, else approach - 1 cm d.
void expect_slots(const PlanStep& step, TaskModelKind kind, const Vector3d& d, double fit_m,
                  const Pose& goal, const std::optional<Pose>& entry = std::nullopt,
                  double offset_scale = 1.0) {
  EXPECT_EQ(step.task_model, kind) << to_string(step.task_model);
  EXPECT_TRUE(near(step.approach_direction_W, d));
  EXPECT_TRUE(near(step.goal_X_WO, goal));
  const double back = fit_m + 0.03 * offset_scale;
  EXPECT_TRUE(near(step.approach_X_WO, translated(goal, -back * d)));
  EXPECT_TRUE(
      near(step.entry_X_WO, entry ? *entry : translated(goal, -(back + 0.01 * offset_scale) * d)));
  if (step.macro == MotionMacro::kMoveToContact) {
    EXPECT_NEAR(step.max_travel_m, back + 0.01, kTol);
  } else {
    EXPECT_NEAR(step.max_travel_m, back, kTol);
  }
}

// --- The paper's three tasks (Sec. IV-D, Figs. 18-20) ---

TEST(PaperTasks, CastleOnTheTableIsAToSThenSToSThenSToA) {
  const Pose goal = at(0.0, 0.0, 0.04);
  const Scene scene = SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), goal});
  ASSERT_EQ(scene.path_letters(), "SA");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
  EXPECT_EQ(plan.steps[0].macro, MotionMacro::kMove);
  EXPECT_EQ(plan.steps[1].macro, MotionMacro::kMove);
  EXPECT_EQ(plan.steps[2].macro, MotionMacro::kMoveToContact);
  EXPECT_EQ(plan.goal_relation, Relation::kA);
  EXPECT_EQ(plan.grasp.id, "top_center");

  // S-to-A: pure attaching motion, the inverse of the table's normal; approach 3 cm above the
  // goal, start 1 cm further.
  expect_slots(plan.steps[2], TaskModelKind::kSToA, Vector3d(0, 0, -1), 0.0, goal);
  // A-to-S at the warehouse table: detach straight up from the a priori start place to the
  // departure 4 cm above it.
  const Pose start = at(0.68, -0.10, 0.04);
  const PlanStep& detach = plan.steps[0];
  EXPECT_TRUE(near(detach.entry_X_WO, start));
  EXPECT_TRUE(near(detach.approach_X_WO, start));
  EXPECT_TRUE(near(detach.goal_X_WO, at(0.68, -0.10, 0.08)));
  EXPECT_TRUE(near(detach.approach_direction_W, Vector3d(0, 0, 1)));
  EXPECT_NEAR(detach.max_travel_m, 0.04, kTol);
  // S-to-S: up until the castle's bottom is at the transport height (0.35 m), across, down.
  const PlanStep& transport = plan.steps[1];
  ASSERT_EQ(transport.via_X_WO.size(), 2u);
  EXPECT_TRUE(near(transport.via_X_WO[0], at(0.68, -0.10, 0.39)));
  EXPECT_TRUE(near(transport.via_X_WO[1], at(0.0, 0.0, 0.39)));
  EXPECT_TRUE(near(transport.goal_X_WO, at(0.0, 0.0, 0.08)));
  EXPECT_TRUE(near(transport.approach_X_WO, transport.goal_X_WO));
  EXPECT_TRUE(near(transport.approach_direction_W, Vector3d(0, 0, -1)));
}

TEST(PaperTasks, BlockOnTheCastleIsSToAOnTheMiddleMerlon) {
  const Pose goal = at(0.0, 0.0, 0.10);
  const Scene scene = SceneBuilder()
                          .object("castle-2", "castle", at(0.0, 0.0, 0.04))
                          .from_warehouse("block-1", {at(0.0, 0.0, 0.20), goal});
  ASSERT_EQ(scene.path_letters(), "SA");
  // The block's bottom is an annulus of four trapezoids around its hole: two of them lie on the
  // middle merlon; the outer merlons touch the block along an edge only.
  ASSERT_EQ(scene.transition.post.contacts.size(), 2u);
  for (const auto& contact : scene.transition.post.contacts) {
    EXPECT_EQ(contact.environment_instance_id, "castle-2");
  }
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
  expect_slots(plan.steps[2], TaskModelKind::kSToA, Vector3d(0, 0, -1), 0.0, goal);
}

// Block on the table with its hole at (0.1, 0, z); the stick fits with 0.2 mm per side.
SceneBuilder with_block() {
  return std::move(SceneBuilder().object("block-2", "block", at(0.1, 0.0, 0.02)));
}

TEST(PaperTasks, StickIntoTheHoleIsSToEInsertInto) {
  // Fig. 20: the stick ends inside the hole, 5 mm above the table.
  const Pose goal = at(0.1, 0.0, 0.055);
  const Scene scene = with_block().from_warehouse("stick-1", {at(0.1, 0.0, 0.15), goal});
  ASSERT_EQ(scene.path_letters(), "SE");
  EXPECT_EQ(scene.transition.post.contacts.size(), 4u);
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToE}));
  EXPECT_EQ(plan.steps[2].macro, MotionMacro::kInsertInto);
  // Along the insert axis, into the hole; the approach is 3 cm above the hole's mouth: the
  // stick's bottom (5 mm above the table) is 3.5 cm deep.
  expect_slots(plan.steps[2], TaskModelKind::kSToE, Vector3d(0, 0, -1), 0.035, goal);
  EXPECT_EQ(plan.grasp.id, "top_y");
}

// --- One test per task model of Table II ---

TEST(TableII, SToBInsertsBetweenTwoFacesAlongThem) {
  // Two walls 6 cm apart hold the block by its +-y faces; it is lowered between them.
  const Pose goal = at(0.0, 0.0, 0.15);
  const Scene scene = SceneBuilder()
                          .box("wall-a", {-0.1, -0.05, 0.10}, {0.1, -0.03, 0.20})
                          .box("wall-b", {-0.1, 0.03, 0.10}, {0.1, 0.05, 0.20})
                          .from_warehouse("block-1", {at(0.0, 0.0, 0.25), goal});
  ASSERT_EQ(scene.path_letters(), "SB");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 3u);
  EXPECT_EQ(plan.steps[2].macro, MotionMacro::kInsertBetween);
  // Fit: the faces overlap over 7 cm (block 0.13..0.17, walls up to 0.20).
  expect_slots(plan.steps[2], TaskModelKind::kSToB, Vector3d(0, 0, -1), 0.07, goal);
  // top_y would close its fingers into the walls.
  EXPECT_EQ(plan.grasp.id, "top_x");
  ASSERT_FALSE(plan.rejected_grasps.empty());
  EXPECT_EQ(plan.rejected_grasps[0].grasp_id, "top_y");
}

TEST(TableII, AToBMovesAlongTheConstraintPlane) {
  // The block slides down wall-a (relation A) until wall-b, which starts lower, also touches.
  const Pose pre = at(0.0, 0.0, 0.24);
  const Pose goal = at(0.0, 0.0, 0.15);
  const Scene scene = SceneBuilder()
                          .box("wall-a", {-0.1, -0.05, 0.10}, {0.1, -0.03, 0.30})
                          .box("wall-b", {-0.1, 0.03, 0.10}, {0.1, 0.05, 0.16})
                          .in_scene("block-2", "block", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "AB");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].macro, MotionMacro::kMove);
  // Fit: block 0.13..0.17 against wall-b up to 0.16.
  expect_slots(plan.steps[0], TaskModelKind::kAToB, Vector3d(0, 0, -1), 0.03, goal, pre);
}

TEST(TableII, AToCMovesToContactWithTheWall) {
  const Pose pre = at(-0.05, 0.0, 0.02);
  const Pose goal = at(0.02, 0.0, 0.02);
  const Scene scene = SceneBuilder()
                          .box("wall", {0.05, -0.1, 0.0}, {0.07, 0.1, 0.02})
                          .in_scene("block-2", "block", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "AC");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].macro, MotionMacro::kMoveToContact);
  // The inverse of the wall's normal (-x), within the table's plane.
  expect_slots(plan.steps[0], TaskModelKind::kAToC, Vector3d(1, 0, 0), 0.0, goal, pre);
}

TEST(TableII, BToDMovesToContactWithTheThirdFace) {
  // Between two walls (B) down onto the table (D).
  const Pose pre = at(0.0, 0.0, 0.08);
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = SceneBuilder()
                          .box("wall-a", {-0.1, -0.05, 0.0}, {0.1, -0.03, 0.20})
                          .box("wall-b", {-0.1, 0.03, 0.0}, {0.1, 0.05, 0.20})
                          .in_scene("block-2", "block", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "BD");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  expect_slots(plan.steps[0], TaskModelKind::kBToD, Vector3d(0, 0, -1), 0.0, goal, pre);
}

// Guides 4 mm thick standing on the block around its hole (x in [0.09, 0.11], y in [-0.01,
// 0.01]): they extend the hole's faces upward so the stick touches some of them before it enters.
constexpr double kGuideTop = 0.20;
SceneBuilder& guide_minus_x(SceneBuilder& b) {
  return b.box("guide-mx", {0.1 - kStickHalf - 0.004, -kStickHalf, 0.04},
               {0.1 - kStickHalf, kStickHalf, kGuideTop});
}
SceneBuilder& guide_plus_x(SceneBuilder& b) {
  return b.box("guide-px", {0.1 + kStickHalf, -kStickHalf, 0.04},
               {0.1 + kStickHalf + 0.004, kStickHalf, kGuideTop});
}
SceneBuilder& guide_minus_y(SceneBuilder& b) {
  return b.box("guide-my", {0.1 - kStickHalf, -kStickHalf - 0.004, 0.04},
               {0.1 + kStickHalf, -kStickHalf, kGuideTop});
}

// The stick enters the hole from above along a guide: the fit is the insertion depth (3.5 cm,
// the stick's bottom ending 5 mm above the table).
void expect_into_hole(const Scene& scene, const std::string& letters, TaskModelKind kind,
                      MotionMacro macro) {
  ASSERT_EQ(scene.path_letters(), letters);
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].macro, macro);
  expect_slots(plan.steps[0], kind, Vector3d(0, 0, -1), 0.035, scene.transition.X_WO_post,
               scene.transition.X_WO_pre);
  // The guides stand over the top grasps' palm.
  EXPECT_EQ(plan.grasp.id, "side_+x");
}

TEST(TableII, AToEInsertsBetweenAlongTheGuide) {
  SceneBuilder b = with_block();
  guide_minus_x(b);
  expect_into_hole(b.in_scene("stick-2", "stick", {at(0.1, 0.0, 0.13), at(0.1, 0.0, 0.055)}), "AE",
                   TaskModelKind::kAToE, MotionMacro::kInsertBetween);
}

TEST(TableII, BToEInsertsBetweenTwoGuides) {
  SceneBuilder b = with_block();
  guide_plus_x(guide_minus_x(b));
  expect_into_hole(b.in_scene("stick-2", "stick", {at(0.1, 0.0, 0.13), at(0.1, 0.0, 0.055)}), "BE",
                   TaskModelKind::kBToE, MotionMacro::kInsertBetween);
}

TEST(TableII, CToEMovesAlongTheCornerOfTwoGuides) {
  SceneBuilder b = with_block();
  guide_minus_y(guide_minus_x(b));
  expect_into_hole(b.in_scene("stick-2", "stick", {at(0.1, 0.0, 0.13), at(0.1, 0.0, 0.055)}), "CE",
                   TaskModelKind::kCToE, MotionMacro::kMove);
}

TEST(TableII, DToEMovesAlongAChannelOfThreeGuides) {
  SceneBuilder b = with_block();
  guide_minus_y(guide_plus_x(guide_minus_x(b)));
  expect_into_hole(b.in_scene("stick-2", "stick", {at(0.1, 0.0, 0.13), at(0.1, 0.0, 0.055)}), "DE",
                   TaskModelKind::kDToE, MotionMacro::kMove);
}

// A corner of two low walls on the table: wall-y (normal +y) along the block's -y face, and
// wall-x (normal +x) against the +y part of its -x face only. The block's top grasps reach down
// to 2 mm above the table: wall-x leaves room for the fingers of top_x, which close along x at
// |y| < 1 cm; top_y's fingers would stand on wall-y.
SceneBuilder corner() {
  return std::move(SceneBuilder()
                       .box("wall-y", {-0.05, -0.05, 0.0}, {0.2, -0.03, 0.02})
                       .box("wall-x", {-0.05, 0.012, 0.0}, {-0.03, 0.2, 0.02}));
}

TEST(TableII, CToFMovesAlongTheWallIntoTheCorner) {
  const Pose pre = at(0.03, 0.0, 0.02);
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = corner().in_scene("block-2", "block", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "CF");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].macro, MotionMacro::kMoveToContact);
  // Along C's line (x), toward wall-x.
  expect_slots(plan.steps[0], TaskModelKind::kCToF, Vector3d(-1, 0, 0), 0.0, goal, pre);
}

// A channel on the table (walls at |y| >= 0.03, `height` tall) closed by an end piece (normal +x)
// against the +y part of the block's -x face (room for top_x's fingers, as in corner()).
SceneBuilder channel(double height) {
  return std::move(SceneBuilder()
                       .box("side-a", {-0.05, -0.05, 0.0}, {0.2, -0.03, height})
                       .box("side-b", {-0.05, 0.03, 0.0}, {0.2, 0.05, height})
                       .box("end", {-0.07, 0.012, 0.0}, {-0.03, 0.03, 0.02}));
}

TEST(TableII, DToGMovesAlongTheChannelToTheEnd) {
  const Pose pre = at(0.03, 0.0, 0.02);
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = channel(0.02).in_scene("block-2", "block", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "DG");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  expect_slots(plan.steps[0], TaskModelKind::kDToG, Vector3d(-1, 0, 0), 0.0, goal, pre);
}

TEST(TableII, EToHMovesToContactWithTheHolesBottom) {
  // The block's through-hole on the table is a blind hole: the table is its bottom.
  const Pose pre = at(0.1, 0.0, 0.07);
  const Pose goal = at(0.1, 0.0, 0.05);
  const Scene scene = with_block().in_scene("stick-2", "stick", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "EH");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(plan.steps.size(), 1u);
  // The hole is only 4 cm deep: the offsets shrink so the approach stays inside it, keeping
  // half the overlap (2 cm back in all: 1.5 cm approach + 0.5 cm start).
  expect_slots(plan.steps[0], TaskModelKind::kEToH, Vector3d(0, 0, -1), 0.0, goal, pre, 0.5);
}

// --- Chains through the procedure graph ---

TEST(Chains, SToFGoesThroughAAndC) {
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = corner().from_warehouse("block-1", {at(0.0, 0.0, 0.10), goal});
  ASSERT_EQ(scene.path_letters(), "SF");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA,
                         TaskModelKind::kAToC, TaskModelKind::kCToF}));
  // Set down on the table first (supports first), then against wall-y, then along it into
  // wall-x. Instantiated from the goal back.
  const PlanStep& c_to_f = plan.steps[4];
  expect_slots(c_to_f, TaskModelKind::kCToF, Vector3d(-1, 0, 0), 0.0, goal);
  const PlanStep& a_to_c = plan.steps[3];
  expect_slots(a_to_c, TaskModelKind::kAToC, Vector3d(0, -1, 0), 0.0, c_to_f.entry_X_WO);
  const PlanStep& s_to_a = plan.steps[2];
  expect_slots(s_to_a, TaskModelKind::kSToA, Vector3d(0, 0, -1), 0.0, a_to_c.entry_X_WO);
  EXPECT_TRUE(near(s_to_a.entry_X_WO, at(0.04, 0.04, 0.06)));
}

TEST(Chains, SToFWithTheIntermediateRelationsOnThePath) {
  // The relation classifier's disassembly path: F -> C (leave wall-x) -> A (leave wall-y) -> S.
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = corner().from_warehouse(
      "block-1", {at(0.03, 0.03, 0.10), at(0.03, 0.03, 0.02), at(0.03, 0.0, 0.02), goal});
  ASSERT_EQ(scene.path_letters(), "SACF");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA,
                         TaskModelKind::kAToC, TaskModelKind::kCToF}));
  EXPECT_TRUE(near(plan.steps[3].approach_direction_W, Vector3d(0, -1, 0)));
  EXPECT_TRUE(near(plan.steps[4].approach_direction_W, Vector3d(-1, 0, 0)));
}

TEST(Chains, SToGGoesThroughBAndD) {
  // A deep channel (walls 15 cm) with a low end wall; the block is lowered in, set down and
  // pushed to the end.
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = channel(0.15).from_warehouse("block-1", {at(0.0, 0.0, 0.25), goal});
  ASSERT_EQ(scene.path_letters(), "SG");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToB,
                         TaskModelKind::kBToD, TaskModelKind::kDToG}));
  const PlanStep& d_to_g = plan.steps[4];
  expect_slots(d_to_g, TaskModelKind::kDToG, Vector3d(-1, 0, 0), 0.0, goal);
  const PlanStep& b_to_d = plan.steps[3];
  expect_slots(b_to_d, TaskModelKind::kBToD, Vector3d(0, 0, -1), 0.0, at(0.04, 0.0, 0.02));
  // Insert-between from above, the way the observed motion went; the faces overlap 11 cm at
  // its goal (block bottom at 0.04, walls up to 0.15).
  const PlanStep& s_to_b = plan.steps[2];
  expect_slots(s_to_b, TaskModelKind::kSToB, Vector3d(0, 0, -1), 0.11, at(0.04, 0.0, 0.06));
  EXPECT_EQ(plan.grasp.id, "top_x");
}

TEST(Chains, SToHGoesThroughE) {
  const Pose goal = at(0.1, 0.0, 0.05);
  const Scene scene = with_block().from_warehouse("stick-1", {at(0.1, 0.0, 0.15), goal});
  ASSERT_EQ(scene.path_letters(), "SH");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan), (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS,
                                      TaskModelKind::kSToE, TaskModelKind::kEToH}));
  // E-to-H backs off 2 cm (half the hole's depth), so S-to-E ends with the stick 2 cm deep.
  const PlanStep& e_to_h = plan.steps[3];
  expect_slots(e_to_h, TaskModelKind::kEToH, Vector3d(0, 0, -1), 0.0, goal, std::nullopt, 0.5);
  EXPECT_TRUE(near(e_to_h.entry_X_WO, at(0.1, 0.0, 0.07)));
  expect_slots(plan.steps[2], TaskModelKind::kSToE, Vector3d(0, 0, -1), 0.02, e_to_h.entry_X_WO);
}

TEST(Chains, AFittingMacroStartsMidwayBetweenTheFitAndTheEndOfTheKeptContact) {
  // A guide 2 cm tall on the block extends the hole's -x face: the stick comes against it above
  // the block (S-to-A), goes down along it into the hole (A-to-E) and onto the table (E-to-H).
  // A-to-E must start in A: above the hole (its fit is 2 cm up from E-to-H's entry) and below
  // the guide's top (that kept contact slides off 4 cm up). Its back-off ends midway, with the
  // stick's bottom 5 mm above the block rather than flush with its top, so S-to-A's horizontal
  // approach passes 5 mm above the block instead of sliding on it.
  SceneBuilder b = with_block();
  b.box("guide-mx", {0.1 - kStickHalf - 0.004, -kStickHalf, 0.04},
        {0.1 - kStickHalf, kStickHalf, 0.06});
  const Pose goal = at(0.1, 0.0, 0.05);
  const Scene scene = b.from_warehouse(
      "stick-1", {at(0.13, 0.0, 0.10), at(0.1, 0.0, 0.10), at(0.1, 0.0, 0.07), goal});
  ASSERT_EQ(scene.path_letters(), "SAEH");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA,
                         TaskModelKind::kAToE, TaskModelKind::kEToH}));
  const PlanStep& a_to_e = plan.steps[3];
  EXPECT_TRUE(near(a_to_e.goal_X_WO, at(0.1, 0.0, 0.07)));
  // 3 cm back in all: the 2 cm fit and a quarter of the approach and start offsets.
  expect_slots(a_to_e, TaskModelKind::kAToE, Vector3d(0, 0, -1), 0.02, a_to_e.goal_X_WO,
               std::nullopt, 0.25);
  EXPECT_TRUE(near(a_to_e.entry_X_WO, at(0.1, 0.0, 0.10)));
  EXPECT_TRUE(near(plan.steps[2].approach_direction_W, Vector3d(-1, 0, 0)));
}

// --- Objects already in the scene ---

TEST(InScene, PickedUpAndPutElsewhereIsDetachTransportAttach) {
  // The castle stood on the work table and is put on the block: its table contact is not kept.
  const Pose pre = at(-0.2, 0.0, 0.04);
  const Pose goal = at(0.1, 0.0, 0.08);
  const Scene scene = with_block().in_scene("castle-2", "castle", {pre, goal});
  ASSERT_EQ(scene.path_letters(), "AA");
  const TaskPlan plan = scene.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  expect_chained(scene, plan);
  ASSERT_EQ(kinds(plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
  EXPECT_TRUE(near(plan.steps[0].entry_X_WO, pre));
  EXPECT_TRUE(near(plan.steps[0].goal_X_WO, at(-0.2, 0.0, 0.08)));
  expect_slots(plan.steps[2], TaskModelKind::kSToA, Vector3d(0, 0, -1), 0.0, goal);
}

TEST(InScene, AnObjectThatDidNotMoveHasNothingToDo) {
  const Pose pose = at(0.0, 0.0, 0.02);
  const Scene scene = SceneBuilder().in_scene("block-2", "block", {pose});
  const TaskPlan plan = scene.plan();
  EXPECT_FALSE(plan.ok());
  EXPECT_EQ(plan.failure, PlanFailure::kNothingToDo);
  EXPECT_NE(plan.reason.find("block-2"), std::string::npos) << plan.reason;
  EXPECT_TRUE(plan.steps.empty());
}

// --- Failures are values with reasons ---

TEST(Failures, NoChainLeadsToI) {
  // A closed pocket: table, four walls and a lid hold the block in relation I.
  const Pose goal = at(0.0, 0.0, 0.02);
  const Scene scene = SceneBuilder()
                          .box("w1", {-0.05, -0.05, 0.0}, {-0.03, 0.05, 0.04})
                          .box("w2", {0.03, -0.05, 0.0}, {0.05, 0.05, 0.04})
                          .box("w3", {-0.03, -0.05, 0.0}, {0.03, -0.03, 0.04})
                          .box("w4", {-0.03, 0.03, 0.0}, {0.03, 0.05, 0.04})
                          .box("lid", {-0.05, -0.05, 0.04}, {0.05, 0.05, 0.05})
                          .from_warehouse("block-1", {at(0.0, 0.0, 0.2), goal});
  ASSERT_EQ(scene.path_letters(), "SI");
  const TaskPlan plan = scene.plan();
  EXPECT_FALSE(plan.ok());
  EXPECT_EQ(plan.failure, PlanFailure::kNoChain);
  EXPECT_NE(plan.reason.find("S-to-I"), std::string::npos) << plan.reason;
  EXPECT_NE(plan.reason.find("block-1"), std::string::npos) << plan.reason;
}

TEST(Failures, InconsistentInputNamesTheObjectAndTheProblem) {
  const Scene good =
      SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  {
    Scene s = good;
    s.transition.model_id = "dragon";
    const TaskPlan plan = s.plan();
    EXPECT_EQ(plan.failure, PlanFailure::kInvalidInput);
    EXPECT_NE(plan.reason.find("unknown model 'dragon'"), std::string::npos) << plan.reason;
  }
  {
    Scene s = good;
    s.post.objects.erase(s.post.objects.begin() + 2);  // castle-1
    const TaskPlan plan = s.plan();
    EXPECT_EQ(plan.failure, PlanFailure::kInvalidInput);
    EXPECT_NE(plan.reason.find("castle-1: not in the post world"), std::string::npos)
        << plan.reason;
  }
  {
    Scene s = good;
    s.transition.post.contacts[0].environment_instance_id = "ghost";
    const TaskPlan plan = s.plan();
    EXPECT_EQ(plan.failure, PlanFailure::kInvalidInput);
    EXPECT_NE(plan.reason.find("'ghost'"), std::string::npos) << plan.reason;
  }
  {
    Scene s = good;
    s.transition.post.relation = Relation::kC;
    s.transition.path.back().relation = Relation::kC;
    const TaskPlan plan = s.plan();
    EXPECT_EQ(plan.failure, PlanFailure::kInvalidInput);
    EXPECT_NE(plan.reason.find("form relation A"), std::string::npos) << plan.reason;
  }
  {
    Scene s = good;
    s.transition.path.front().relation = Relation::kB;
    const TaskPlan plan = s.plan();
    EXPECT_EQ(plan.failure, PlanFailure::kInvalidInput);
  }
}

// --- The classifier's corrections ---

// The recognizer saw a plate right above the castle's goal, where every top grasp's palm would
// be; the transition's corrected world puts it back where it is, out of the way. (Not a
// correction fine localization would make; it shows which poses the planner works with.)
TEST(CorrectedWorld, TheEnvironmentIsPlannedAtItsCorrectedPoses) {
  const Scene truth = SceneBuilder()
                          .box("plate", {-0.40, -0.1, 0.09}, {-0.27, 0.1, 0.10})
                          .from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  const TaskPlan expected = truth.plan();
  ASSERT_TRUE(expected.ok()) << expected.reason;
  ASSERT_EQ(expected.grasp.id, "top_center");

  Scene observed = truth;
  const Pose X_WP = truth.post.find("plate")->X_WO;
  const Pose X_WP_observed = at(0.005, 0.0, 0.095);
  for (WorldModel* w : {&observed.pre, &observed.post}) {
    w->find("plate")->X_WO = X_WP_observed;
  }
  const TaskPlan uncorrected = observed.plan();
  ASSERT_FALSE(uncorrected.rejected_grasps.empty());
  EXPECT_EQ(uncorrected.rejected_grasps[0].grasp_id, "top_center");
  EXPECT_NE(uncorrected.rejected_grasps[0].reason.find("hits plate"), std::string::npos)
      << uncorrected.rejected_grasps[0].reason;

  relation_classifier::CorrectedObject plate;
  plate.instance_id = "plate";
  plate.model_id = "fixture_plate";
  plate.X_WO_observed = X_WP_observed;
  plate.X_WO = X_WP;
  observed.transition.world.push_back(plate);
  const TaskPlan plan = observed.plan();
  ASSERT_TRUE(plan.ok()) << plan.reason;
  EXPECT_EQ(plan.grasp.id, "top_center");
  EXPECT_TRUE(plan.rejected_grasps.empty());
  ASSERT_EQ(kinds(plan), kinds(expected));
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    EXPECT_TRUE(near(plan.steps[i].goal_X_WO, expected.steps[i].goal_X_WO)) << i;
  }
}

TEST(CorrectedWorld, AFailedTransitionIsNotPlanned) {
  Scene scene = SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  scene.transition.status = relation_classifier::TransitionStatus::kFailed;
  scene.transition.reason = "the contacts admit no consistent configuration";
  const TaskPlan plan = scene.plan();
  EXPECT_FALSE(plan.ok());
  EXPECT_EQ(plan.failure, PlanFailure::kTransitionFailed);
  EXPECT_EQ(plan.reason, "transition failed: the contacts admit no consistent configuration");
  EXPECT_TRUE(plan.steps.empty());
  EXPECT_EQ(plan.manipulated_instance_id, "castle-1");
}

TEST(Params, OffsetsAreConfigurable) {
  const Pose goal = at(0.0, 0.0, 0.04);
  const Scene scene = SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), goal});
  PlannerParams params;
  params.approach_offset_m = 0.05;
  params.start_offset_m = 0.02;
  params.transport_height_m = 0.5;
  const TaskPlan plan = scene.plan(params);
  ASSERT_TRUE(plan.ok()) << plan.reason;
  EXPECT_TRUE(near(plan.steps[2].approach_X_WO, at(0.0, 0.0, 0.09)));
  EXPECT_TRUE(near(plan.steps[2].entry_X_WO, at(0.0, 0.0, 0.11)));
  EXPECT_TRUE(near(plan.steps[0].goal_X_WO, at(0.68, -0.10, 0.11)));
  EXPECT_TRUE(near(plan.steps[1].via_X_WO[1], at(0.0, 0.0, 0.54)));
}

}  // namespace
}  // namespace apo::planner

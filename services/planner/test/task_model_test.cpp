#include "apo/planner/task_model.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/planner/demons.hpp"

namespace apo::planner {
namespace {

using Eigen::Vector3d;
using K = TaskModelKind;
using M = MotionMacro;
using R = Relation;

struct Row {
  K kind;
  R from;
  R to;
  M macro;
};

// Table II, the arcs of Fig. 10, and the two task models of Sec. IV-D.
constexpr Row kTableII[] = {
    {K::kSToA, R::kS, R::kA, M::kMoveToContact}, {K::kSToB, R::kS, R::kB, M::kInsertBetween},
    {K::kAToB, R::kA, R::kB, M::kMove},          {K::kAToC, R::kA, R::kC, M::kMoveToContact},
    {K::kBToD, R::kB, R::kD, M::kMoveToContact}, {K::kSToE, R::kS, R::kE, M::kInsertInto},
    {K::kAToE, R::kA, R::kE, M::kInsertBetween}, {K::kBToE, R::kB, R::kE, M::kInsertBetween},
    {K::kCToE, R::kC, R::kE, M::kMove},          {K::kDToE, R::kD, R::kE, M::kMove},
    {K::kCToF, R::kC, R::kF, M::kMoveToContact}, {K::kDToG, R::kD, R::kG, M::kMoveToContact},
    {K::kEToH, R::kE, R::kH, M::kMoveToContact}, {K::kAToS, R::kA, R::kS, M::kMove},
    {K::kSToS, R::kS, R::kS, M::kMove},
};

TEST(TaskModels, FramesMatchTableII) {
  ASSERT_EQ(task_models().size(), std::size(kTableII));
  for (const Row& row : kTableII) {
    const AbstractTaskModel& m = task_model(row.kind);
    SCOPED_TRACE(std::string(to_string(row.kind)));
    EXPECT_EQ(m.kind, row.kind);
    EXPECT_EQ(m.from_relation, row.from);
    EXPECT_EQ(m.to_relation, row.to);
    EXPECT_EQ(m.macro, row.macro);
    EXPECT_EQ(m.assembly_arc, row.kind != K::kAToS && row.kind != K::kSToS);
    EXPECT_EQ(find_task_model(row.from, row.to), &m);
    EXPECT_FALSE(m.rationale.empty());
    EXPECT_NE(m.goal_demon, nullptr);
    EXPECT_NE(m.approach_direction_demon, nullptr);
    EXPECT_NE(m.approach_demon, nullptr);
    EXPECT_NE(m.entry_demon, nullptr);
  }
}

TEST(TaskModels, NamesAreThoseOfTheIdl) {
  EXPECT_EQ(to_string(K::kSToA), "S-to-A");
  EXPECT_EQ(to_string(K::kEToH), "E-to-H");
  EXPECT_EQ(to_string(K::kSToS), "S-to-S");
  EXPECT_EQ(to_string(M::kMoveToContact), "move-to-contact");
  EXPECT_EQ(to_string(M::kInsertBetween), "insert-between");
  EXPECT_EQ(to_string(M::kInsertInto), "insert-into");
  EXPECT_EQ(to_string(M::kMove), "move");
}

TEST(ProcedureGraph, PairsWithoutAnArcHaveNoModel) {
  EXPECT_EQ(find_task_model(R::kS, R::kF), nullptr);
  EXPECT_EQ(find_task_model(R::kS, R::kC), nullptr);
  EXPECT_EQ(find_task_model(R::kB, R::kA), nullptr);
  EXPECT_EQ(find_task_model(R::kH, R::kI), nullptr);
}

TEST(ProcedureGraph, ChainsForGoalsThatNeedSeveralModels) {
  using Chain = std::vector<K>;
  EXPECT_EQ(find_chains(R::kS, R::kF), (std::vector<Chain>{Chain{K::kSToA, K::kAToC, K::kCToF}}));
  EXPECT_EQ(find_chains(R::kS, R::kG),
            (std::vector<Chain>{Chain{K::kSToB, K::kBToD, K::kDToG},
                                Chain{K::kSToA, K::kAToB, K::kBToD, K::kDToG}}));
  EXPECT_EQ(find_chains(R::kS, R::kC), (std::vector<Chain>{Chain{K::kSToA, K::kAToC}}));
  EXPECT_EQ(find_chains(R::kS, R::kD).front(), (Chain{K::kSToB, K::kBToD}));
  // S to H: via E directly first, then via A, B, C, D (the four paths of Sec. IV-D).
  const auto to_h = find_chains(R::kS, R::kH);
  ASSERT_FALSE(to_h.empty());
  EXPECT_EQ(to_h.front(), (Chain{K::kSToE, K::kEToH}));
  EXPECT_EQ(find_chains(R::kS, R::kE).front(), (Chain{K::kSToE}));
  // Every path of Fig. 10 from S to E: direct; via A; via B; via A, B; via A, C; via B, D; via
  // A, B, D.
  EXPECT_EQ(find_chains(R::kS, R::kE).size(), 7u);
  EXPECT_EQ(find_chains(R::kA, R::kA), (std::vector<Chain>{Chain{}}));
  EXPECT_TRUE(find_chains(R::kE, R::kF).empty());
  for (R r : relation_classifier::kAllRelations) {
    EXPECT_TRUE(r == R::kI || find_chains(r, R::kI).empty());
  }
  for (const auto& chains : {find_chains(R::kS, R::kH), find_chains(R::kA, R::kE)}) {
    for (std::size_t i = 1; i < chains.size(); ++i) {
      EXPECT_LE(chains[i - 1].size(), chains[i].size());
    }
  }
}

// --- The approach-direction demons against Table II, with plain normals ---

DemonInput input_for(K kind, const std::vector<Vector3d>& from, const std::vector<Vector3d>& to,
                     const Vector3d& observed = Vector3d::Zero()) {
  static const PlannerParams params;
  DemonInput in;
  in.model = &task_model(kind);
  in.params = &params;
  in.from = relation_classifier::classify(from);
  in.to = relation_classifier::classify(to);
  in.observed_motion_W = observed;
  in.goal_X_WO = Pose::Identity();
  return in;
}

Vector3d direction(const DemonInput& in) {
  PlanStep step;
  EXPECT_EQ(in.model->approach_direction_demon(in, step), "");
  return step.approach_direction_W;
}

TEST(Demons, MoveToContactIsThePureAttachingMotion) {
  const Vector3d x = Vector3d::UnitX(), y = Vector3d::UnitY(), z = Vector3d::UnitZ();
  // S-to-A: the inverse of the contact normal, whatever its direction.
  const Vector3d n = Vector3d(1, 2, 3).normalized();
  EXPECT_TRUE(direction(input_for(K::kSToA, {}, {n})).isApprox(-n, 1e-12));
  // A-to-C: within A's plane, perpendicular to the line where the two planes meet.
  const Vector3d slanted = Vector3d(-1, 0, 1).normalized();
  EXPECT_TRUE(direction(input_for(K::kAToC, {z}, {z, slanted})).isApprox(x, 1e-12));
  // B-to-D: within the plane of the B faces, toward the third face.
  EXPECT_TRUE(direction(input_for(K::kBToD, {y, -y}, {y, -y, z})).isApprox(-z, 1e-12));
  // C-to-F: along C's line, toward the new face, even a slanted one.
  EXPECT_TRUE(
      direction(input_for(K::kCToF, {z, y}, {z, y, Vector3d(0.8, 0.6, 0)})).isApprox(-x, 1e-12));
  // D-to-G and E-to-H: along the line of D / the insert axis of E.
  EXPECT_TRUE(direction(input_for(K::kDToG, {z, y, -y}, {z, y, -y, x})).isApprox(-x, 1e-12));
  EXPECT_TRUE(
      direction(input_for(K::kEToH, {x, -x, y, -y}, {x, -x, y, -y, z})).isApprox(-z, 1e-12));
}

TEST(Demons, LateralMacrosFollowTheObservedMotion) {
  const Vector3d x = Vector3d::UnitX(), y = Vector3d::UnitY(), z = Vector3d::UnitZ();
  // S-to-B and A-to-B: the observed motion within the plane of the B faces.
  EXPECT_TRUE(direction(input_for(K::kSToB, {}, {y, -y}, Vector3d(1, 1, 0).normalized()))
                  .isApprox(x, 1e-12));
  EXPECT_TRUE(direction(input_for(K::kAToB, {y}, {y, -y}, -z)).isApprox(-z, 1e-12));
  // ?-to-E: the insert axis, signed by the observation.
  EXPECT_TRUE(direction(input_for(K::kSToE, {}, {x, -x, y, -y}, Vector3d(0.1, 0, 1).normalized()))
                  .isApprox(z, 1e-12));
  EXPECT_TRUE(direction(input_for(K::kCToE, {x, y}, {x, -x, y, -y}, -z)).isApprox(-z, 1e-12));
  // Without an observation or faces to go by: downward.
  EXPECT_TRUE(direction(input_for(K::kSToE, {}, {x, -x, y, -y})).isApprox(-z, 1e-12));
}

TEST(Demons, UnfillableSlotsSayWhy) {
  const Vector3d z = Vector3d::UnitZ();
  PlanStep step;
  // Move-to-contact needs a new direction; A-to-S needs relation A.
  const DemonInput same = input_for(K::kSToA, {z}, {z});
  EXPECT_NE(direction_attach_toward_new_contact(same, step).find("no new contact direction"),
            std::string::npos);
  const DemonInput not_a = input_for(K::kAToS, {z, -z}, {});
  EXPECT_NE(direction_detach(not_a, step).find("found B"), std::string::npos);
  DemonInput no_goal = input_for(K::kSToA, {}, {z});
  no_goal.goal_X_WO.reset();
  EXPECT_NE(goal_from_next(no_goal, step).find("no goal"), std::string::npos);
}

}  // namespace
}  // namespace apo::planner

#include "apo/relation_classifier/identification.hpp"

#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes
using Eigen::Vector3d;

std::string letters(const std::vector<PathStep>& path) {
  std::string s;
  for (const PathStep& p : path) {
    s += to_letter(p.relation);
  }
  return s;
}

RelationState relation_of(const WorldModel& w) {
  return identify_relation(make_scene(w, *w.manipulated_instance_id, shapes()));
}

Transition transition_of(const WorldModel& post, const WorldModel* pre = nullptr) {
  return identify_transition(pre, post, shapes(), &workcell());
}

struct NamedScene {
  std::string name;
  std::function<WorldModel()> make;
  Relation relation;
  std::string path;  // assembly path from S (the object came from the warehouse)
};

std::vector<NamedScene> scenes() {
  return {
      {"castle on table", castle_on_table, Relation::kA, "SA"},
      {"block on castle", block_on_castle, Relation::kA, "SA"},
      {"stick into block", stick_into_block, Relation::kE, "SE"},
      {"block between walls", block_between_walls, Relation::kB, "SB"},
      {"block between uneven walls", block_between_uneven_walls, Relation::kB, "SAB"},
      {"block in corner", block_in_corner, Relation::kC, "SAC"},
      {"block in slot", block_in_slot, Relation::kD, "SBD"},
      {"bar in slot", [] { return bar_in_slot(); }, Relation::kD, "SBD"},
      {"stick into blind hole", stick_into_blind_hole, Relation::kH, "SEH"},
      {"block in three-wall corner", block_in_three_wall_corner, Relation::kF, "SACF"},
      {"block in slot with end wall", block_in_slot_with_end_wall, Relation::kG, "SBDG"},
      {"bar in slot against end", bar_in_slot_against_end, Relation::kG, "SBDG"},
      {"cube enclosed", cube_enclosed, Relation::kI, ""},
      {"castle in the air", castle_in_the_air, Relation::kS, "S"},
  };
}

TEST(relation_identification, TheTenRelationsFromThePapersObjects) {
  for (const NamedScene& s : scenes()) {
    const RelationState state = relation_of(s.make());
    EXPECT_EQ(to_letter(state.relation), to_letter(s.relation)) << s.name;
    EXPECT_EQ(state.dof, paper_dof(s.relation)) << s.name;
  }
}

TEST(relation_identification, AssemblyPathsFromFreeSpace) {
  for (const NamedScene& s : scenes()) {
    if (s.path.empty()) {
      continue;
    }
    const Transition t = transition_of(s.make());
    EXPECT_EQ(letters(t.path), s.path) << s.name;
    EXPECT_FALSE(t.pre_in_scene) << s.name;
    EXPECT_EQ(t.pre.relation, Relation::kS) << s.name;
    EXPECT_EQ(t.path.back().relation, t.post.relation) << s.name;
    EXPECT_TRUE(t.path.back().X_WO.isApprox(t.X_WO_post)) << s.name;
    EXPECT_TRUE(t.path.back().motion_W.isZero()) << s.name;
    for (std::size_t i = 0; i + 1 < t.path.size(); ++i) {
      EXPECT_NEAR(t.path[i].motion_W.norm(), 1.0, 1e-9) << s.name << " step " << i;
    }
  }
}

TEST(relation_identification, StickIntoBlockIsSToEDirectly) {
  // Fig. 20: all the contact faces' boundary vertices end at the same coordinate along the
  // insertion axis, so the four contacts break at once when the stick is pulled out.
  const Transition t = transition_of(stick_into_block());
  ASSERT_EQ(letters(t.path), "SE");
  EXPECT_EQ(t.post.contacts.size(), 4u);
  EXPECT_TRUE(t.path[0].motion_W.isApprox(-Vector3d::UnitZ(), 1e-9));
  // The S configuration is straight above, just clear of the hole (the stick's bottom leaves the
  // block's top at 4 cm plus the lateral margin).
  const Vector3d start = t.path[0].X_WO.translation();
  EXPECT_NEAR(start.x(), 0.0, 1e-9);
  EXPECT_NEAR(start.y(), 0.0, 1e-9);
  EXPECT_NEAR(start.z() - 0.05, 0.04 + 0.005, 1e-6);
  // X_WO_pre is the stick's start place on the warehouse table.
  EXPECT_TRUE(t.X_WO_pre.translation().isApprox(Vector3d(0.86, 0, 0.05)));
}

TEST(relation_identification, BlindHoleIsEToH) {
  const Transition t = transition_of(stick_into_blind_hole());
  ASSERT_EQ(letters(t.path), "SEH");
  EXPECT_TRUE(t.path[1].motion_W.isApprox(-Vector3d::UnitZ(), 1e-9));  // E-to-H: down the axis
  EXPECT_EQ(t.path[1].X_WO.translation().x(), 0.0);
}

TEST(relation_identification, CornerPathsAToCThenCToF) {
  const Transition c = transition_of(block_in_corner());
  ASSERT_EQ(letters(c.path), "SAC");
  // A-to-C slides toward the wall (-x) on the table; S-to-A comes down onto the table.
  EXPECT_TRUE(c.path[0].motion_W.isApprox(-Vector3d::UnitZ(), 1e-9));
  EXPECT_TRUE(c.path[1].motion_W.isApprox(-Vector3d::UnitX(), 1e-9));
  const Transition f = transition_of(block_in_three_wall_corner());
  ASSERT_EQ(letters(f.path), "SACF");
  EXPECT_NEAR(f.path[2].motion_W.z(), 0.0, 1e-9);  // C-to-F keeps the table contact
}

TEST(relation_identification, BlockSlidIntoACornerOnTheTable) {
  // Pre: the block on the table (A); post: in the corner (C), then (next task) against the
  // second wall too (F).
  const WorldModel pre = world(
      {table(), wall_minus_x(), wall_minus_y(), object("block-1", "block", at(0.1, 0.05, 0.02))},
      "", WorldPhase::kPre);
  // Against the west wall only (y from 2 to 8 cm; the wall ends at 3 cm).
  const WorldModel in_corner = world(
      {table(), wall_minus_x(), wall_minus_y(), object("block-1", "block", at(0, 0.05, 0.02))},
      "block-1");
  ASSERT_EQ(relation_of(in_corner).relation, Relation::kC);
  const Transition a_to_c = transition_of(in_corner, &pre);
  EXPECT_TRUE(a_to_c.pre_in_scene);
  EXPECT_EQ(a_to_c.pre.relation, Relation::kA);
  ASSERT_EQ(letters(a_to_c.path), "AC");
  EXPECT_TRUE(a_to_c.path[0].X_WO.isApprox(pre.objects.back().X_WO));
  EXPECT_TRUE(a_to_c.path[0].motion_W.isApprox(-Vector3d::UnitX(), 1e-9));

  WorldModel pre_f = in_corner;
  pre_f.phase = WorldPhase::kPre;
  const Transition c_to_f = transition_of(block_in_three_wall_corner(), &pre_f);
  ASSERT_EQ(letters(c_to_f.path), "CF");
  EXPECT_TRUE(c_to_f.path[0].motion_W.isApprox(-Vector3d::UnitY(), 1e-9));
}

TEST(relation_identification, BarSlidAlongTheSlotIntoTheEndWall) {
  WorldModel pre = bar_in_slot(-0.02);
  pre.objects.insert(pre.objects.begin() + 3, bar_in_slot_against_end().objects[3]);
  pre.phase = WorldPhase::kPre;
  const Transition t = transition_of(bar_in_slot_against_end(), &pre);
  EXPECT_EQ(t.pre.relation, Relation::kD);
  ASSERT_EQ(letters(t.path), "DG");  // D-to-G: move-to-contact along the slot
  EXPECT_TRUE(t.path[0].motion_W.isApprox(Vector3d::UnitY(), 1e-9));
}

TEST(relation_identification, BarIntoASlot) {
  const Transition t = transition_of(bar_in_slot());
  ASSERT_EQ(letters(t.path), "SBD");  // S-to-B (insert-between), B-to-D (move-to-contact)
  EXPECT_TRUE(t.path[1].motion_W.isApprox(-Vector3d::UnitZ(), 1e-9));
}

TEST(relation_identification, ObjectMovedOnTheTableIsALateralMove) {
  const WorldModel pre =
      world({table(), object("castle-1", "castle", at(0.1, 0, 0.04))}, "", WorldPhase::kPre);
  const Transition t = transition_of(castle_on_table(), &pre);
  EXPECT_TRUE(t.pre_in_scene);
  ASSERT_EQ(letters(t.path), "AA");
  EXPECT_TRUE(t.path[0].motion_W.isApprox(-Vector3d::UnitX(), 1e-9));
  // No motion at all: one step.
  WorldModel same = castle_on_table();
  same.phase = WorldPhase::kPre;
  EXPECT_EQ(letters(transition_of(castle_on_table(), &same).path), "A");
}

TEST(relation_identification, ObjectMovedFromTheTableOntoTheCastle) {
  // The block was on the table; now it is on the castle: detach, transport, put on.
  const WorldModel pre = world({table(), object("castle-1", "castle", at(0, 0, 0.04)),
                                object("block-1", "block", at(0.2, 0, 0.02))},
                               "", WorldPhase::kPre);
  const Transition t = transition_of(block_on_castle(), &pre);
  ASSERT_EQ(letters(t.path), "ASSA");
  EXPECT_TRUE(t.path[0].motion_W.isApprox(Vector3d::UnitZ(), 1e-9));   // A-to-S: lift
  EXPECT_TRUE(t.path[2].motion_W.isApprox(-Vector3d::UnitZ(), 1e-9));  // S-to-A: put down
}

TEST(relation_identification, TheInitialSceneCountsAsNotInTheScene) {
  // Segment 1's pre world is the a priori scene: the block rests on the warehouse table, which
  // the system does not observe, so the pre relation is S.
  WorldModel pre = initial_world_model(workcell());
  WorldModel post = pre;
  post.phase = WorldPhase::kPost;
  post.manipulated_instance_id = "castle-1";
  post.find("castle-1")->X_WO = at(0, 0, 0.04);
  const Transition t = transition_of(post, &pre);
  EXPECT_FALSE(t.pre_in_scene);
  EXPECT_EQ(t.pre.relation, Relation::kS);
  EXPECT_TRUE(t.X_WO_pre.translation().isApprox(Vector3d(0.68, -0.10, 0.04)));
  EXPECT_EQ(letters(t.path), "SA");
}

TEST(relation_identification, EnclosedObjectHasNoPath) {
  EXPECT_THROW(transition_of(cube_enclosed()), PathError);
  const Disassembly d = simulate_disassembly(make_scene(cube_enclosed(), "cube-1", shapes()),
                                             relation_of(cube_enclosed()));
  EXPECT_EQ(d.end, DisassemblyEnd::kStuck);
  EXPECT_NE(d.reason.find("relation I"), std::string::npos) << d.reason;
}

TEST(relation_identification, UnknownStartPlaceIsAPathError) {
  EXPECT_THROW(transition_of(world({table(), object("cube-1", "cube", at(0, 0, 0.02))}, "cube-1")),
               PathError);
}

TEST(relation_identification, BadInputIsAnInputErrorNamingTheProblem) {
  const auto message = [](const WorldModel& w) -> std::string {
    try {
      transition_of(w);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  WorldModel unknown = castle_on_table();
  unknown.objects[0].model_id = "no_such_model";
  EXPECT_NE(message(unknown).find("no_such_model"), std::string::npos) << message(unknown);

  WorldModel nan = castle_on_table();
  nan.objects[1].X_WO(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(nan).find("castle-1"), std::string::npos) << message(nan);

  WorldModel unmarked = castle_on_table();
  unmarked.manipulated_instance_id.reset();
  EXPECT_NE(message(unmarked).find("no manipulated object"), std::string::npos);

  const WorldModel sunk = world({table(), object("block-1", "block", at(0, 0, 0.015))}, "block-1");
  const std::string m = message(sunk);
  EXPECT_NE(m.find("'block-1' penetrates 'work-table'"), std::string::npos) << m;
}

TEST(relation_identification, RigidMotionOfTheSceneChangesNothing) {
  std::mt19937 rng(1994);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> offset(-2.0, 2.0);
  for (const NamedScene& s : scenes()) {
    const WorldModel original = s.make();
    const RelationState reference = relation_of(original);
    for (int trial = 0; trial < 6; ++trial) {
      const Pose X_NW = make_pose_rpy({offset(rng), offset(rng), offset(rng)}, angle(rng),
                                      angle(rng), angle(rng));
      const WorldModel w = moved(original, X_NW);
      const RelationState state = relation_of(w);
      EXPECT_EQ(to_letter(state.relation), to_letter(s.relation)) << s.name << " trial " << trial;
      EXPECT_EQ(state.dof.maintaining + state.dof.detaching + state.dof.constraining, 3);
      EXPECT_EQ(state.contacts.size(), reference.contacts.size()) << s.name;
      if (s.path.empty()) {
        continue;
      }
      // The path's relations too; the workcell's start place does not move with the scene but
      // is only X_WO_pre.
      const Transition t = transition_of(w);
      EXPECT_EQ(letters(t.path), s.path) << s.name << " trial " << trial;
    }
  }
}

TEST(relation_identification, SmallPoseNoiseKeepsTheRelation) {
  // Recognition noise: every object moved by up to 0.2 mm and turned by up to 0.3 deg.
  std::mt19937 rng(20);
  std::uniform_real_distribution<double> shift(-0.0002, 0.0002);
  std::uniform_real_distribution<double> turn(-0.3 * kPi / 180, 0.3 * kPi / 180);
  for (const NamedScene& s : scenes()) {
    for (int trial = 0; trial < 4; ++trial) {
      WorldModel w = s.make();
      for (ObjectInstance& o : w.objects) {
        if (o.model_id == "work_table") {
          continue;
        }
        o.X_WO =
            make_pose_rpy({shift(rng), shift(rng), shift(rng)}, turn(rng), turn(rng), turn(rng)) *
            o.X_WO;
      }
      EXPECT_EQ(to_letter(relation_of(w).relation), to_letter(s.relation))
          << s.name << " trial " << trial;
    }
  }
}

TEST(relation_identification, DisassemblyStopsWhereThePredicateSays) {
  const WorldModel w = block_in_three_wall_corner();
  const Scene scene = make_scene(w, "block-1", shapes());
  const Disassembly d = simulate_disassembly(
      scene, identify_relation(scene), {},
      [&](const RelationState& s, const Pose&) { return s.relation == Relation::kC; });
  EXPECT_EQ(d.end, DisassemblyEnd::kStopped);
  ASSERT_EQ(d.steps.size(), 2u);
  EXPECT_EQ(d.steps.back().state.relation, Relation::kC);
}

}  // namespace
}  // namespace apo::relation_classifier

// Fine localization, the operation dependency list and the wrong-relation repair, on the paper's
// objects: poses observed with errors are corrected onto their face contacts.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/relation_classifier/fine_localization.hpp"
#include "apo/relation_classifier/observation_correction.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT: the scene builders
using Eigen::Vector3d;

constexpr double kDeg = kPi / 180.0;

Pose tilted(const Pose& X, double roll_rad, double pitch_rad, double yaw_rad) {
  Pose out = X;
  out.linear() = rotation_from_rpy(roll_rad, pitch_rad, yaw_rad) * X.linear();
  return out;
}

Pose shifted(const Pose& X, double dx, double dy, double dz) {
  Pose out = X;
  out.translation() += Vector3d(dx, dy, dz);
  return out;
}

const CorrectedObject& corrected(const Transition& t, const std::string& id) {
  for (const CorrectedObject& o : t.world) {
    if (o.instance_id == id) {
      return o;
    }
  }
  throw std::out_of_range("no corrected object " + id);
}

CorrectedTask run(const WorldModel& pre, const WorldModel& post, const CorrectionState& before,
                  const FineLocalizationParams& params = {}) {
  return correct_task(&pre, post, before, shapes(), &workcell(), IdentificationParams{}, params);
}

// The post world `post` with the manipulated object observed at X_WO.
WorldModel observed(WorldModel post, const Pose& X_WO) {
  post.find(*post.manipulated_instance_id)->X_WO = X_WO;
  return post;
}

WorldModel without_manipulated(WorldModel w) {
  std::erase_if(w.objects,
                [&](const ObjectInstance& o) { return o.instance_id == *w.manipulated_instance_id; });
  w.manipulated_instance_id.reset();
  return w;
}

TEST(FineLocalization, ABlockOnTheTableKeepsItsObservedXYAndYaw) {
  const WorldModel truth = world({table(), object("block-1", "block", at(0.1, -0.05, 0.02, 0.3))},
                                 "block-1");
  const Pose X_obs = tilted(shifted(truth.find("block-1")->X_WO, 4e-4, -3e-4, 6e-4), 0.01,
                            -0.012, 0.004);
  const WorldModel post = observed(truth, X_obs);
  const CorrectedTask task = run(without_manipulated(post), post, initial_correction_state(workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  const Pose& X = task.transition.X_WO_post;
  // Constrained: z and the tilt. Maintaining: x, y, yaw as observed.
  EXPECT_NEAR(X.translation().z(), 0.02, 1e-6);
  EXPECT_NEAR((X.linear() * Vector3d::UnitZ()).dot(Vector3d::UnitZ()), 1.0, 1e-10);
  EXPECT_NEAR(X.translation().x(), X_obs.translation().x(), 2e-4);  // the tilt's lever arm only
  EXPECT_NEAR(X.translation().y(), X_obs.translation().y(), 2e-4);
  const double yaw_obs = rpy_from_rotation(X_obs.linear()).z();
  EXPECT_NEAR(rpy_from_rotation(X.linear()).z(), yaw_obs, 1e-4);
  // Observed and corrected side by side.
  const CorrectedObject& block = corrected(task.transition, "block-1");
  EXPECT_TRUE(block.X_WO_observed.isApprox(X_obs));
  EXPECT_TRUE(block.X_WO.isApprox(X));
  EXPECT_EQ(block.placed_in_segment, 1u);
  EXPECT_TRUE(block.depends_on.empty());  // put against the fixed table only
  EXPECT_FALSE(block.contacts.empty());
}

TEST(FineLocalization, AStickInTheHoleIsCentredInTheClearance) {
  const WorldModel truth = stick_into_block();
  // Observed 0.15 mm toward +x and 0.1 mm toward -y, turned 0.3 deg: still within the clearance.
  const Pose X_obs = tilted(shifted(truth.find("stick-1")->X_WO, 1.5e-4, -1e-4, 0), 0, 0,
                            0.3 * kDeg);
  const WorldModel post = observed(truth, X_obs);
  const CorrectedTask task =
      run(without_manipulated(post), post, observed_correction_state(post, &workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kE);
  // Centred in the hole and turned with it; the block, observed as well, took its share.
  const Pose X = corrected(task.transition, "block-1").X_WO.inverse() * task.transition.X_WO_post;
  EXPECT_NEAR(X.translation().x(), 0.0, 1e-6);
  EXPECT_NEAR(X.translation().y(), 0.0, 1e-6);
  EXPECT_NEAR(rpy_from_rotation(X.linear()).z(), 0.0, 1e-5);
  // Along the hole the contacts leave it free: as observed.
  EXPECT_NEAR(task.transition.X_WO_post.translation().z(), X_obs.translation().z(), 1e-6);
}

// The paper's Fig. 19-20 layout: the block's hole over the right crenel, the stick through the
// hole onto the crenel floor. The hole and the crenel are held by the same planes; the block was
// observed 0.5 mm off in x, so no stick pose fits both until the block is corrected (the ODL).
TEST(FineLocalization, TheStickThroughTheHoleIntoTheCrenelCorrectsTheBlock) {
  const Pose X_castle_true = at(0, 0, 0.04);
  const Pose X_block_true = at(0.02, 0, 0.10);
  const Pose X_stick_true = at(0.02, 0, 0.11);
  CorrectionState state = initial_correction_state(workcell());

  // Task 1: the castle, observed slightly high and tilted.
  WorldModel post1 = world({table(), object("castle-1", "castle",
                                            tilted(shifted(X_castle_true, 2e-4, -1e-4, 4e-4),
                                                   0.003, 0, 0.002))},
                           "castle-1");
  CorrectedTask t1 = run(without_manipulated(post1), post1, state);
  ASSERT_EQ(t1.transition.status, TransitionStatus::kOk) << t1.transition.reason;
  EXPECT_NEAR(t1.transition.X_WO_post.translation().z(), 0.04, 1e-6);
  state = t1.after;

  // Task 2: the block onto the castle, 0.5 mm off in x (wrong by more than the clearance).
  WorldModel post2 = post1;
  post2.objects.push_back(object("block-1", "block", shifted(X_block_true, 5e-4, 2e-4, 5e-4)));
  post2.manipulated_instance_id = "block-1";
  CorrectedTask t2 = run(post1, post2, state);
  ASSERT_EQ(t2.transition.status, TransitionStatus::kOk) << t2.transition.reason;
  EXPECT_EQ(t2.transition.post.relation, Relation::kA);
  EXPECT_EQ(corrected(t2.transition, "block-1").depends_on, "castle-1");
  state = t2.after;
  const Pose X_block_before = corrected(t2.transition, "block-1").X_WO;

  // Task 3: the stick, observed off the hole's middle.
  WorldModel post3 = post2;
  post3.objects.push_back(object("stick-1", "stick", shifted(X_stick_true, -1e-4, 1e-4, 3e-4)));
  post3.manipulated_instance_id = "stick-1";
  CorrectedTask t3 = run(post2, post3, state);
  ASSERT_EQ(t3.transition.status, TransitionStatus::kOk) << t3.transition.reason;
  EXPECT_EQ(t3.transition.post.relation, Relation::kH);
  const Pose& castle = corrected(t3.transition, "castle-1").X_WO;
  const Pose& block = corrected(t3.transition, "block-1").X_WO;
  const Pose& stick = t3.transition.X_WO_post;
  // The hole lines up with the crenel: the block moved in x relative to the castle; its own
  // contact (on the merlons) holds; the castle stayed.
  const Vector3d hole_in_castle = castle.inverse() * block.translation();
  EXPECT_NEAR(hole_in_castle.x(), 0.02, 2e-6);
  EXPECT_NEAR(hole_in_castle.z(), 0.06, 2e-6);
  EXPECT_GT(std::abs(block.translation().x() - X_block_before.translation().x()), 3e-4);
  // The castle may take a share of the stick's observation along what the table leaves free.
  const Pose& castle_before = corrected(t2.transition, "castle-1").X_WO;
  EXPECT_LT((castle.translation() - castle_before.translation()).norm(), 2e-4);
  EXPECT_NEAR(castle.translation().z(), 0.04, 1e-6);
  // The stick is centred in both and stands on the crenel floor.
  const Vector3d stick_in_castle = castle.inverse() * stick.translation();
  EXPECT_NEAR(stick_in_castle.x(), 0.02, 2e-6);
  EXPECT_NEAR(stick_in_castle.z(), 0.07, 2e-6);
  const Vector3d stick_in_block = block.inverse() * stick.translation();
  EXPECT_NEAR(stick_in_block.y(), 0.0, 2e-6);
  // Nothing observed is lost.
  EXPECT_TRUE(corrected(t3.transition, "block-1")
                  .X_WO_observed.isApprox(post3.find("block-1")->X_WO));
  EXPECT_EQ(t3.after.objects.at("block-1").depends_on, "castle-1");
}

TEST(FineLocalization, AMovedParentCarriesItsDependents) {
  // The block over the left crenel, 0.4 mm off; a cube on the block beside the hole; then a
  // stick through the hole into the crenel: the block is corrected and the cube moves with it.
  CorrectionState state = initial_correction_state(workcell());
  WorldModel w = world({table(), object("castle-1", "castle", at(0, 0, 0.04))}, "castle-1");
  state = run(without_manipulated(w), w, state).after;
  w.objects.push_back(object("cube-1", "cube", at(0.2, 0.2, 0.02)));  // waiting on the table
  WorldModel w2 = w;
  w2.objects.push_back(object("block-1", "block", at(-0.02 + 4e-4, 0, 0.10)));
  w2.manipulated_instance_id = "block-1";
  CorrectedTask t2 = run(w, w2, state);
  ASSERT_EQ(t2.transition.status, TransitionStatus::kOk) << t2.transition.reason;
  WorldModel w3 = w2;
  w3.find("cube-1")->X_WO = at(-0.02 + 4e-4, 0.035, 0.14);
  w3.manipulated_instance_id = "cube-1";
  CorrectedTask t3 = run(w2, w3, t2.after);
  ASSERT_EQ(t3.transition.status, TransitionStatus::kOk) << t3.transition.reason;
  EXPECT_EQ(corrected(t3.transition, "cube-1").depends_on, "block-1");
  const Pose cube_before = corrected(t3.transition, "cube-1").X_WO;
  WorldModel w4 = w3;
  w4.objects.push_back(object("stick-1", "stick", at(-0.02 + 1e-4, 0, 0.11)));
  w4.manipulated_instance_id = "stick-1";
  const CorrectedTask t4 = run(w3, w4, t3.after);
  ASSERT_EQ(t4.transition.status, TransitionStatus::kOk) << t4.transition.reason;
  const Pose& castle = corrected(t4.transition, "castle-1").X_WO;
  const Pose& block = corrected(t4.transition, "block-1").X_WO;
  const Pose& cube = corrected(t4.transition, "cube-1").X_WO;
  EXPECT_NEAR((castle.inverse() * block).translation().x(), -0.02, 2e-6);
  // Carried: the cube keeps its pose on the block.
  const Pose cube_on_block_before = corrected(t3.transition, "block-1").X_WO.inverse() * cube_before;
  EXPECT_TRUE((block.inverse() * cube).isApprox(cube_on_block_before, 1e-9));
  EXPECT_GT((cube.translation() - cube_before.translation()).norm(), 2e-4);
}

TEST(FineLocalization, AFloatingObjectGetsItsMissedSupport) {
  // Observed 2 mm above the table: beyond the contact tolerance, so no contact at all.
  const WorldModel truth = castle_on_table();
  const WorldModel post = observed(truth, shifted(truth.find("castle-1")->X_WO, 0, 0, 2e-3));
  const CorrectedTask task =
      run(without_manipulated(post), post, initial_correction_state(workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  ASSERT_EQ(task.transition.repairs.size(), 1u);
  EXPECT_TRUE(task.transition.repairs[0].added);
  EXPECT_EQ(task.transition.repairs[0].contact.environment_instance_id, "work-table");
  EXPECT_NE(task.transition.repairs[0].reason.find("gravity"), std::string::npos)
      << task.transition.repairs[0].reason;
  EXPECT_NEAR(task.transition.X_WO_post.translation().z(), 0.04, 1e-6);
}

// An outlier: the stick in the blind hole (H) observed 2.5 mm into the hole's -x wall and tilted
// 2.5 deg. The walls leave 0.2 mm of clearance, so the contacts found there (the table only) are
// no start for a repair of one or two changes; pushed out of the walls first, it is H again,
// centred in the hole and on the table.
TEST(FineLocalization, AnObservationInsideTheWallsIsPushedOutAndRepaired) {
  const WorldModel truth = stick_into_blind_hole();
  const Pose X_true = truth.find("stick-1")->X_WO;
  const Pose X_obs = tilted(shifted(X_true, -2.5e-3, 0.0, 0.0), 0, 2.5 * kDeg, 0);
  const WorldModel post = observed(truth, X_obs);
  const CorrectedTask task =
      run(without_manipulated(post), post, initial_correction_state(workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kH);
  EXPECT_FALSE(task.transition.repairs.empty());
  for (const ContactRepair& r : task.transition.repairs) {
    EXPECT_NE(r.reason.find("pushed out"), std::string::npos) << r.reason;
  }
  // Upright on the table and centred in the hole; the block, observed as well, took its share.
  const Pose& X = task.transition.X_WO_post;
  EXPECT_NEAR((X.linear() * Vector3d::UnitZ()).z(), 1.0, 1e-9);
  EXPECT_NEAR(X.translation().z(), X_true.translation().z(), 1e-6);
  const Pose X_BS = corrected(task.transition, "block-1").X_WO.inverse() * X;
  EXPECT_NEAR(X_BS.translation().x(), 0.0, 1e-6);
  EXPECT_NEAR(X_BS.translation().y(), 0.0, 1e-6);
  EXPECT_NEAR(rpy_from_rotation(X_BS.linear()).z(), 0.0, 1e-5);
}

TEST(FineLocalization, AContradictingContactIsDropped) {
  // A cube on the table beside a plate leaning 1.2 deg: observed half-way between, both faces
  // look like contacts, but no cube lies flat on both. The plate contact goes: the table
  // supports the cube.
  const double lean = 1.2 * kDeg;
  const WorldModel post = world(
      // The plate's face passes 0.5 mm from the cube's at the cube's mid-height.
      {table(),
       object("plate-1", "plate",
              tilted(at(0, 0.0205 + 0.01 - 0.09 * std::sin(lean), 0.11), lean, 0, 0)),
       object("cube-1", "cube", tilted(at(0, 0, 0.0201), lean / 2, 0, 0))},
      "cube-1");
  CorrectionState state = observed_correction_state(post, &workcell());
  state.objects["plate-1"].fixed = true;
  WorldModel pre = post;
  pre.find("cube-1")->X_WO = at(0.2, 0.2, 0.02);
  pre.manipulated_instance_id.reset();
  const CorrectedTask task = run(pre, post, state);
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  ASSERT_EQ(task.transition.repairs.size(), 1u);
  EXPECT_FALSE(task.transition.repairs[0].added);
  EXPECT_EQ(task.transition.repairs[0].contact.environment_instance_id, "plate-1");
  EXPECT_NE(task.transition.repairs[0].reason.find("contradict"), std::string::npos)
      << task.transition.repairs[0].reason;
  EXPECT_NEAR(task.transition.X_WO_post.translation().z(), 0.02, 1e-6);
}

TEST(FineLocalization, ACorrectionBeyondTheBoundIsAWrongObservation) {
  const WorldModel truth = castle_on_table();
  const WorldModel post = observed(truth, shifted(truth.find("castle-1")->X_WO, 0, 0, 8e-4));
  FineLocalizationParams params;
  params.max_correction_m = 5e-4;
  params.max_repair_changes = 0;
  const CorrectedTask task =
      run(without_manipulated(post), post, initial_correction_state(workcell()), params);
  EXPECT_EQ(task.transition.status, TransitionStatus::kFailed);
  EXPECT_NE(task.transition.reason.find("wrong observation"), std::string::npos)
      << task.transition.reason;
  EXPECT_NE(task.transition.reason.find("castle-1"), std::string::npos);
  // Nothing observed is overwritten: the state keeps the observation.
  EXPECT_TRUE(task.after.objects.at("castle-1").X_WO.isApprox(post.find("castle-1")->X_WO));
}

TEST(FineLocalization, BadProblemsAreNamed) {
  const ShapeLibrary& lib = shapes();
  LocalizationProblem p;
  p.objects.push_back({"a", lib.find("block"), at(0, 0, 0.02), true, 1});
  p.objects.push_back({"b", lib.find("block"), at(0, 0, 0.06), true, 0});
  try {
    localize(p);
    FAIL() << "no error for a cycle";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dependency cycle a -> b -> a"), std::string::npos)
        << e.what();
  }
  p.objects[0].parent = -1;
  p.objects[1].parent = -1;
  p.contacts.push_back({0, 99, 1, 0});
  EXPECT_THROW(localize(p), std::invalid_argument);
  p.contacts.clear();
  p.start = {at(0, 0, 0.02)};  // one start pose for two objects
  EXPECT_THROW(localize(p), std::invalid_argument);
  p.start.push_back(at(0, 0, 0.06));
  p.start[1].translation().z() = std::nan("");
  try {
    localize(p);
    FAIL() << "no error for a non-finite start";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'b' has a non-finite start pose"), std::string::npos)
        << e.what();
  }
  p.start.clear();
  p.objects[0].X_WO.translation().x() = std::nan("");
  EXPECT_THROW(localize(p), std::invalid_argument);
}

// A solve started elsewhere (the solution of a neighbouring problem) ends where one started at
// the observation does: the start changes the path, not the objective.
TEST(FineLocalization, TheStartChangesThePathNotTheSolution) {
  const ShapeLibrary& lib = shapes();
  LocalizationProblem p;
  p.objects.push_back({"work-table", lib.find("work_table"), Pose::Identity(), false, -1});
  p.objects.push_back(
      {"block-1", lib.find("block"), tilted(at(0.01, 0.02, 0.0203, 0.2), 0.004, -0.003, 0), true,
       -1});
  // The block's bottom (its four trapezoids) on the table top.
  const Polyhedron& block = lib.find("block")->shape();
  for (std::size_t f = 0; f < block.faces.size(); ++f) {
    if (block.faces[f].normal_O.z() < -0.99) {
      p.contacts.push_back({1, static_cast<int>(f), 0, 5});
    }
  }
  const LocalizationResult from_observation = localize(p);
  p.start = {Pose::Identity(), tilted(at(0.0105, 0.0195, 0.0199, 0.2), -0.002, 0.001, 0.001)};
  const LocalizationResult from_elsewhere = localize(p);
  const PoseError e = pose_error(from_observation.X_WO[1], from_elsewhere.X_WO[1]);
  EXPECT_LT(e.translation_m, 1e-8);
  EXPECT_LT(e.rotation_rad, 1e-8);
  EXPECT_NEAR(from_observation.deviation_cost, from_elsewhere.deviation_cost, 1e-6);
  EXPECT_NEAR(from_elsewhere.X_WO[1].translation().z(), 0.02, 1e-6);
}

TEST(FineLocalization, AContactWithoutOverlapOnlyAlignsTheNormals) {
  const ShapeLibrary& lib = shapes();
  LocalizationProblem p;
  p.objects.push_back({"table", lib.find("work_table"), Pose::Identity(), false, -1});
  // A cube far off the table's edge but "in contact" with its top: only parallel faces follow.
  p.objects.push_back({"cube", lib.find("cube"), tilted(at(3.0, 0, 0.05), 0.01, 0, 0), true, -1});
  const int bottom = lib.find("cube")->shape().find_face("bottom");
  const int top = lib.find("work_table")->shape().find_face("top");
  ASSERT_GE(bottom, 0);
  ASSERT_GE(top, 0);
  p.contacts.push_back({1, bottom, 0, top});
  const LocalizationResult r = localize(p);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR((r.X_WO[1].linear() * Vector3d::UnitZ()).z(), 1.0, 1e-9);
  EXPECT_NEAR(r.X_WO[1].translation().z(), 0.05, 1e-6);  // not pulled onto the plane
}

// The objective localize() minimizes, written out from its definition: per contact the normal
// mismatch, the flatness of the overlap on the partner plane and its mean gap (for a clearance
// pair, named by `pair`, the difference of the two mean gaps and any negative one), over the
// constraint sigmas; per variable its deviation from the observation relative to its parent's
// correction, over the observation sigmas.
struct Objective {
  double contacts = 0.0;
  double deviation = 0.0;
  double total() const { return contacts + deviation; }
};

Objective objective(const LocalizationProblem& p, const std::vector<int>& pair,
                    const std::vector<Pose>& X, const FineLocalizationParams& params = {}) {
  const double wd = 1.0 / params.constraint_sigma_m;
  const double wa = 1.0 / params.constraint_sigma_rad;
  std::vector<std::vector<double>> gaps;
  for (const ContactConstraint& c : p.contacts) {
    const LocalizedObject& o = p.objects[static_cast<std::size_t>(c.object)];
    const LocalizedObject& q = p.objects[static_cast<std::size_t>(c.other)];
    const Face& partner = q.shape->shape().faces[static_cast<std::size_t>(c.other_face)];
    const Vector3d n_W = X[static_cast<std::size_t>(c.other)].linear() * partner.normal_O;
    const double d_W =
        partner.offset_m + n_W.dot(X[static_cast<std::size_t>(c.other)].translation());
    std::vector<double> g;
    for (const Vector3d& p_O :
         overlap_vertices_O(*o.shape, o.X_WO, c.face, *q.shape, q.X_WO, c.other_face)) {
      g.push_back(n_W.dot(X[static_cast<std::size_t>(c.object)] * p_O) - d_W);
    }
    gaps.push_back(std::move(g));
  }
  const auto mean = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) {
      s += x;
    }
    return s / static_cast<double>(v.size());
  };
  Objective cost;
  for (std::size_t i = 0; i < p.contacts.size(); ++i) {
    const ContactConstraint& c = p.contacts[i];
    const Vector3d n_O = X[static_cast<std::size_t>(c.object)].linear() *
                         p.objects[static_cast<std::size_t>(c.object)]
                             .shape->shape()
                             .faces[static_cast<std::size_t>(c.face)]
                             .normal_O;
    const Vector3d n_P = X[static_cast<std::size_t>(c.other)].linear() *
                         p.objects[static_cast<std::size_t>(c.other)]
                             .shape->shape()
                             .faces[static_cast<std::size_t>(c.other_face)]
                             .normal_O;
    cost.contacts += (wa * (n_O + n_P)).squaredNorm();
    const std::vector<double>& g = gaps[i];
    if (g.empty()) {
      continue;
    }
    const double m = mean(g);
    for (double gi : g) {
      cost.contacts += std::pow(wd * (gi - m), 2);
    }
    const double count = static_cast<double>(g.size());
    if (pair[i] < 0) {
      cost.contacts += std::pow(wd * m, 2) * count;
      continue;
    }
    const std::vector<double>& h = gaps[static_cast<std::size_t>(pair[i])];
    if (static_cast<std::size_t>(pair[i]) > i) {
      cost.contacts +=
          std::pow(wd * (m - mean(h)), 2) * 0.5 * (count + static_cast<double>(h.size()));
    }
    cost.contacts += std::pow(wd * std::min(0.0, m), 2) * count;
  }
  for (std::size_t i = 0; i < p.objects.size(); ++i) {
    const LocalizedObject& o = p.objects[i];
    if (!o.variable) {
      continue;
    }
    Eigen::Matrix3d dR_parent = Eigen::Matrix3d::Identity();
    Vector3d carried = o.X_WO.translation();
    if (o.parent >= 0) {
      const auto k = static_cast<std::size_t>(o.parent);
      dR_parent = X[k].linear() * p.objects[k].X_WO.linear().transpose();
      carried =
          dR_parent * (o.X_WO.translation() - p.objects[k].X_WO.translation()) + X[k].translation();
    }
    const Eigen::AngleAxisd turn(dR_parent.transpose() * X[i].linear() *
                                 o.X_WO.linear().transpose());
    cost.deviation += std::pow(turn.angle() / params.observation_sigma_rad, 2) +
                      ((X[i].translation() - carried) / params.observation_sigma_m).squaredNorm();
  }
  return cost;
}

ContactConstraint contact(const LocalizationProblem& p, int object, const std::string& face,
                          int other, const std::string& other_face) {
  const int f = p.objects[static_cast<std::size_t>(object)].shape->shape().find_face(face);
  const int g = p.objects[static_cast<std::size_t>(other)].shape->shape().find_face(other_face);
  if (f < 0 || g < 0) {
    throw std::out_of_range("no face " + face + " or " + other_face);
  }
  return {object, f, other, g};
}

// The solution is a minimum of the objective: no variable turned (about its origin) or moved by
// 1e-7 rad or m, alone or together with the objects that depend on it (which keeps their contacts
// with it), lowers it by more than rounding. A solver stopped short of the minimum, or following
// a wrong derivative, leaves a slope along the directions the contacts leave free.
void expect_minimum(const LocalizationProblem& p, const std::vector<int>& pair) {
  const LocalizationResult r = localize(p);
  ASSERT_TRUE(r.converged);
  EXPECT_LT(r.max_distance_m, 1e-8);
  EXPECT_LT(r.max_angle_rad, 1e-7);  // acos near 1 resolves no better
  const Objective at_solution = objective(p, pair, r.X_WO);
  EXPECT_NEAR(at_solution.deviation, r.deviation_cost, 1e-12 * r.deviation_cost);
  // The contacts hold to a few nm: nearly all of the cost is the deviation.
  EXPECT_LT(at_solution.contacts, 1e-4 * at_solution.deviation);
  const double cost = at_solution.total();
  const auto depends_on = [&](std::size_t j, std::size_t i) {
    for (int k = static_cast<int>(j); k >= 0; k = p.objects[static_cast<std::size_t>(k)].parent) {
      if (static_cast<std::size_t>(k) == i) {
        return true;
      }
    }
    return false;
  };
  for (std::size_t i = 0; i < p.objects.size(); ++i) {
    if (!p.objects[i].variable) {
      continue;
    }
    for (bool carry : {false, true}) {
      for (int axis = 0; axis < 6; ++axis) {
        for (double step : {1e-7, -1e-7}) {
          Vector3d d = Vector3d::Zero();
          d[axis % 3] = step;
          const Vector3d w = axis < 3 ? d : Vector3d::Zero();
          const Vector3d v = axis < 3 ? Vector3d::Zero() : d;
          const Eigen::Matrix3d turn =
              axis < 3 ? Eigen::AngleAxisd(step, w.normalized()).toRotationMatrix()
                       : Eigen::Matrix3d::Identity();
          const Vector3d origin = r.X_WO[i].translation();
          std::vector<Pose> X = r.X_WO;
          for (std::size_t j = 0; j < X.size(); ++j) {
            if (j == i || (carry && depends_on(j, i))) {
              X[j].linear() = turn * X[j].linear();
              X[j].translation() = origin + turn * (X[j].translation() - origin) + v;
            }
          }
          EXPECT_GE(objective(p, pair, X).total(), cost * (1.0 - 1e-9))
              << p.objects[i].instance_id << (carry ? " with its dependents" : "") << " axis "
              << axis << " step " << step;
        }
      }
    }
  }
}

TEST(FineLocalization, TheSolutionIsAMinimumOfTheObjective) {
  const ShapeLibrary& lib = shapes();
  const auto table_object = [&] {
    return LocalizedObject{"table", lib.find("work_table"), Pose::Identity(), false, -1};
  };
  {
    // A cube on the table, observed tilted and off the plane.
    LocalizationProblem p;
    p.objects.push_back(table_object());
    p.objects.push_back({"cube", lib.find("cube"),
                         tilted(at(0.1, -0.05, 0.0204, 0.3), 0.008, -0.006, 0.0), true, -1});
    p.contacts.push_back(contact(p, 1, "bottom", 0, "top"));
    SCOPED_TRACE("cube on the table");
    expect_minimum(p, {-1});
  }
  {
    // A stick in the block's hole (0.2 mm clearance per side), both observed off: the hole's
    // opposite walls are clearance pairs.
    LocalizationProblem p;
    p.objects.push_back(table_object());
    p.objects.push_back(
        {"block", lib.find("block"), tilted(at(2e-4, -1e-4, 0.0202), 0.002, 0.0, 0.003), true, -1});
    p.objects.push_back({"stick", lib.find("stick"),
                         tilted(at(1.2e-4, -0.8e-4, 0.06, 0.2 * kDeg), 0.001, -0.0015, 0.0), true,
                         -1});
    for (const char* face : {"bottom_-y", "bottom_+x", "bottom_+y", "bottom_-x"}) {
      p.contacts.push_back(contact(p, 1, face, 0, "top"));
    }
    p.contacts.push_back(contact(p, 2, "-x", 1, "hole_-x"));
    p.contacts.push_back(contact(p, 2, "+x", 1, "hole_+x"));
    p.contacts.push_back(contact(p, 2, "-y", 1, "hole_-y"));
    p.contacts.push_back(contact(p, 2, "+y", 1, "hole_+y"));
    SCOPED_TRACE("stick in the hole");
    expect_minimum(p, {-1, -1, -1, -1, 5, 4, 7, 6});
  }
  {
    // The paper's crenel layout with the ODL: the castle on the table, the block on its merlons
    // (measured against the castle), the stick through the hole into the crenel (measured against
    // the block). The block is observed 0.3 mm off the crenel: it must move on the castle.
    LocalizationProblem p;
    p.objects.push_back(table_object());
    p.objects.push_back({"castle", lib.find("castle"),
                         tilted(at(2e-4, -1e-4, 0.0403), 0.002, 0.0, 0.004), true, -1});
    p.objects.push_back(
        {"block", lib.find("block"), tilted(at(0.0203, 1e-4, 0.1003), 0.0, 0.002, 0.0), true, 1});
    p.objects.push_back(
        {"stick", lib.find("stick"), at(0.0199, 1e-4, 0.1102, 0.1 * kDeg), true, 2});
    p.contacts.push_back(contact(p, 1, "bottom", 0, "top"));
    p.contacts.push_back(contact(p, 2, "bottom_-x", 1, "merlon_center_top"));
    p.contacts.push_back(contact(p, 2, "bottom_+x", 1, "merlon_right_top"));
    p.contacts.push_back(contact(p, 3, "bottom", 1, "crenel_right_floor"));
    p.contacts.push_back(contact(p, 3, "-x", 2, "hole_-x"));
    p.contacts.push_back(contact(p, 3, "+x", 2, "hole_+x"));
    p.contacts.push_back(contact(p, 3, "-y", 2, "hole_-y"));
    p.contacts.push_back(contact(p, 3, "+y", 2, "hole_+y"));
    p.contacts.push_back(contact(p, 3, "-x", 1, "merlon_center_right"));
    p.contacts.push_back(contact(p, 3, "+x", 1, "merlon_right_inner"));
    SCOPED_TRACE("castle, block and stick");
    expect_minimum(p, {-1, -1, -1, -1, 5, 4, 7, 6, 9, 8});
  }
}

}  // namespace
}  // namespace apo::relation_classifier

namespace apo::relation_classifier {
namespace {

TEST(FineLocalization, DisabledLeavesTheObservationAsItIs) {
  using namespace testing;  // NOLINT: the scene builders
  const WorldModel truth = castle_on_table();
  WorldModel post = truth;
  post.find("castle-1")->X_WO.translation().z() += 4e-4;
  WorldModel pre = post;
  pre.objects.pop_back();
  pre.manipulated_instance_id.reset();
  FineLocalizationParams params;
  params.enabled = false;
  const CorrectedTask task = correct_task(&pre, post, initial_correction_state(workcell()), shapes(),
                                          &workcell(), IdentificationParams{}, params);
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  EXPECT_TRUE(task.transition.X_WO_post.isApprox(post.find("castle-1")->X_WO));
  EXPECT_TRUE(task.transition.repairs.empty());
}

}  // namespace
}  // namespace apo::relation_classifier

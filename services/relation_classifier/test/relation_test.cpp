#include "apo/relation_classifier/relation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <gtest/gtest.h>

// Test suites are named relation_* so that `ctest -R relation` selects them.
namespace apo::relation_classifier {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Normals = std::vector<Vector3d>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kTrials = 200;
constexpr unsigned kSeed = 19940601;

const Vector3d ex = Vector3d::UnitX();
const Vector3d ey = Vector3d::UnitY();
const Vector3d ez = Vector3d::UnitZ();

// The paper's configurations. Normals point from the environment toward the manipulated object;
// the floor is z = 0 with the object above it.
Normals box_on_table() { return {ez, ez, ez, ez}; }  // four patches, one direction
Normals between_parallel_walls() { return {ey, -ey}; }
Normals corner_floor_wall() { return {ez, ey}; }
Normals slot() { return {ez, ey, -ey}; }
Normals peg_in_through_hole() { return {ex, -ex, ey, -ey}; }
Normals three_orthogonal_walls() { return {ex, ey, ez}; }
Normals slot_with_end_wall() { return {ez, ey, -ey, -ex}; }
Normals blind_hole() { return {ex, -ex, ey, -ey, ez}; }
Normals enclosed() { return {ex, -ex, ey, -ey, ez, -ez}; }

struct Config {
  std::string name;
  Normals normals;
  Relation expected;
};

std::vector<Config> all_configs() {
  return {
      {"no contact", {}, Relation::kS},
      {"box on table", box_on_table(), Relation::kA},
      {"between parallel walls", between_parallel_walls(), Relation::kB},
      {"corner", corner_floor_wall(), Relation::kC},
      {"slot", slot(), Relation::kD},
      {"peg in through hole", peg_in_through_hole(), Relation::kE},
      {"three walls", three_orthogonal_walls(), Relation::kF},
      {"slot with end wall", slot_with_end_wall(), Relation::kG},
      {"blind hole", blind_hole(), Relation::kH},
      {"enclosed", enclosed(), Relation::kI},
      {"fig5b coplanar wedge", {ez, (ey + ez).normalized(), ey}, Relation::kC},
      {"fig5c coplanar poles",
       {ex, Vector3d(std::cos(2 * kPi / 3), std::sin(2 * kPi / 3), 0),
        Vector3d(std::cos(4 * kPi / 3), std::sin(4 * kPi / 3), 0)},
       Relation::kE},
      {"fig7a tetra-angular",
       {Vector3d(1, 0, 1).normalized(), Vector3d(-1, 0, 1).normalized(),
        Vector3d(0, 1, 1).normalized(), Vector3d(0, -1, 1).normalized()},
       Relation::kF},
      {"fig7b edge opposed", {ex, ey, ez, -ey}, Relation::kG},
      {"fig7c vertex prohibited", {ex, ey, ez, Vector3d(-1, -1, 0).normalized()}, Relation::kH},
      {"fig6 admitting", {ex, ey, ez, Vector3d(1, 1, 1).normalized()}, Relation::kF},
      {"fig6 prohibiting", {ex, ey, ez, Vector3d(-1, -1, -1).normalized()}, Relation::kI},
      {"two opposing pairs", {ez, -ez, ey, -ey}, Relation::kE},
      {"blind hole with duplicates", {ez, ex, -ex, ey, -ey, ez, ex, -ey, ez}, Relation::kH},
  };
}

Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
  return q.normalized().toRotationMatrix();
}

// n turned by `angle` about a random axis perpendicular to it.
Vector3d perturbed(const Vector3d& n, double angle, std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Vector3d axis;
  do {
    axis = n.cross(Vector3d(gauss(rng), gauss(rng), gauss(rng)));
  } while (axis.norm() < 1e-3);
  return Eigen::AngleAxisd(angle, axis.normalized()) * n;
}

Normals transformed(const Normals& normals, const Matrix3d& rotation) {
  Normals out;
  for (const Vector3d& n : normals) {
    out.push_back(rotation * n);
  }
  return out;
}

// The orthogonal projector onto the span of the vectors.
Matrix3d span_projector(const std::vector<Vector3d>& vectors) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> m(3, vectors.size());
  for (std::size_t i = 0; i < vectors.size(); ++i) {
    m.col(static_cast<Eigen::Index>(i)) = vectors[i];
  }
  if (vectors.empty()) {
    return Matrix3d::Zero();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeFullU);
  Matrix3d projector = Matrix3d::Zero();
  for (Eigen::Index i = 0; i < svd.singularValues().size(); ++i) {
    if (svd.singularValues()(i) > 0.5) {
      projector += svd.matrixU().col(i) * svd.matrixU().col(i).transpose();
    }
  }
  return projector;
}

// Same multiset of unit directions, each matched within the angle.
bool same_directions(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b, double angle) {
  if (a.size() != b.size()) {
    return false;
  }
  std::vector<bool> used(b.size(), false);
  for (const Vector3d& u : a) {
    bool found = false;
    for (std::size_t j = 0; j < b.size() && !found; ++j) {
      if (!used[j] && u.dot(b[j]) >= std::cos(angle)) {
        used[j] = true;
        found = true;
      }
    }
    if (!found) {
      return false;
    }
  }
  return true;
}

// Region `actual` equals `expected` rotated: same subspaces and the same extreme rays.
::testing::AssertionResult region_matches(const AdmissibleRegion& expected,
                                          const AdmissibleRegion& actual, const Matrix3d& rotation,
                                          double angle) {
  const double projector_tolerance = 2.0 * std::sin(angle);
  const auto rotate = [&](const std::vector<Vector3d>& v) { return transformed(v, rotation); };
  if (expected.empty != actual.empty) {
    return ::testing::AssertionFailure() << "empty flag differs";
  }
  if (expected.maintaining.size() != actual.maintaining.size() ||
      !(span_projector(rotate(expected.maintaining)) - span_projector(actual.maintaining))
           .isZero(projector_tolerance)) {
    return ::testing::AssertionFailure() << "maintaining set differs";
  }
  if (expected.constraint.size() != actual.constraint.size() ||
      !(span_projector(rotate(expected.constraint)) - span_projector(actual.constraint))
           .isZero(projector_tolerance)) {
    return ::testing::AssertionFailure() << "constraint set differs";
  }
  if (!same_directions(rotate(expected.pure_detaching), actual.pure_detaching, angle)) {
    return ::testing::AssertionFailure() << "pure detaching rays differ";
  }
  return ::testing::AssertionSuccess();
}

// --- The ten relations, Sec. III-B and Fig. 8 ---

// No face contact is S.
TEST(relation_taxonomy, NoContactIsS) { EXPECT_EQ(classify({}).relation, Relation::kS); }

// A box resting on a table with several patches of one direction is A (Fig. 3).
TEST(relation_taxonomy, BoxOnTableIsA) {
  const Classification result = classify(box_on_table());
  EXPECT_EQ(result.relation, Relation::kA);
  EXPECT_EQ(result.directions.size(), 1u);
}

// An object between two parallel walls is B (Fig. 4(b)).
TEST(relation_taxonomy, BetweenParallelWallsIsB) {
  EXPECT_EQ(classify(between_parallel_walls()).relation, Relation::kB);
}

// An object in the corner of a floor and a wall is C (Fig. 4(a)).
TEST(relation_taxonomy, CornerOfFloorAndWallIsC) {
  EXPECT_EQ(classify(corner_floor_wall()).relation, Relation::kC);
}

// An object in a slot (floor and two opposite walls) is D (Fig. 5(d)).
TEST(relation_taxonomy, SlotIsD) { EXPECT_EQ(classify(slot()).relation, Relation::kD); }

// A square peg in a through hole (four side normals) is E.
TEST(relation_taxonomy, SquarePegInThroughHoleIsE) {
  EXPECT_EQ(classify(peg_in_through_hole()).relation, Relation::kE);
}

// Three mutually orthogonal walls are F (Fig. 5(a)).
TEST(relation_taxonomy, ThreeOrthogonalWallsIsF) {
  EXPECT_EQ(classify(three_orthogonal_walls()).relation, Relation::kF);
}

// A slot closed by an end wall is G (Fig. 7(b)).
TEST(relation_taxonomy, SlotWithEndWallIsG) {
  EXPECT_EQ(classify(slot_with_end_wall()).relation, Relation::kG);
}

// A peg in a blind square hole (four sides and the bottom) is H (Fig. 7(c)).
TEST(relation_taxonomy, BlindSquareHoleIsH) {
  EXPECT_EQ(classify(blind_hole()).relation, Relation::kH);
}

// An object enclosed by the six faces of a box is I.
TEST(relation_taxonomy, FullyEnclosedIsI) {
  EXPECT_EQ(classify(enclosed()).relation, Relation::kI);
}

// Three coplanar normals whose admissible region is a crescent are C (Fig. 5(b)).
TEST(relation_taxonomy, ThreeCoplanarNormalsFormingCrescentIsC) {
  const Normals normals = {ez, Vector3d(0, std::sin(kPi / 6), std::cos(kPi / 6)),
                           Vector3d(0, std::sin(kPi / 3), std::cos(kPi / 3))};
  EXPECT_EQ(classify(normals).relation, Relation::kC);
}

// Three coplanar normals not within any half-plane leave only the two poles: E (Fig. 5(c)).
TEST(relation_taxonomy, ThreeCoplanarNormalsSurroundingAnAxisIsE) {
  const Normals normals = {ex, Vector3d(std::cos(2 * kPi / 3), std::sin(2 * kPi / 3), 0),
                           Vector3d(std::cos(4 * kPi / 3), std::sin(4 * kPi / 3), 0)};
  EXPECT_EQ(classify(normals).relation, Relation::kE);
}

// A fourth plane cutting one vertex off the triangle leaves a tetragon: F (Fig. 7(a)).
TEST(relation_taxonomy, FourthPlaneCuttingOffOneVertexIsTetraAngularF) {
  const Normals normals = {ex, ey, ez, Vector3d(1, 1, -1).normalized()};
  const Classification result = classify(normals);
  EXPECT_EQ(result.relation, Relation::kF);
  EXPECT_EQ(result.region.pure_detaching.size(), 4u);
}

// A four-sided pyramidal cone is F with four extreme rays (Fig. 7(a)).
TEST(relation_taxonomy, FourSidedConeIsF) {
  const Normals normals = {Vector3d(1, 0, 1).normalized(), Vector3d(-1, 0, 1).normalized(),
                           Vector3d(0, 1, 1).normalized(), Vector3d(0, -1, 1).normalized()};
  const Classification result = classify(normals);
  EXPECT_EQ(result.relation, Relation::kF);
  EXPECT_EQ(result.region.pure_detaching.size(), 4u);
}

// A fourth plane cutting two vertices off the triangle leaves a triangle: F (Fig. 7(a)).
TEST(relation_taxonomy, FourthPlaneCuttingOffTwoVerticesIsTriangularF) {
  const Normals normals = {ex, ey, ez, Vector3d(-1, -1, 3).normalized()};
  const Classification result = classify(normals);
  EXPECT_EQ(result.relation, Relation::kF);
  EXPECT_EQ(result.region.pure_detaching.size(), 3u);
}

// A fourth normal opposite an edge's normal reduces the triangle to that edge's arc: G.
TEST(relation_taxonomy, FourthNormalOpposingAnEdgeIsG) {
  EXPECT_EQ(classify(Normals{ex, ey, ez, -ey}).relation, Relation::kG);
}

// A fourth plane through a vertex with the triangle on its detaching side changes nothing: F.
TEST(relation_taxonomy, FourthPlaneThroughVertexAdmittingTriangleIsF) {
  EXPECT_EQ(classify(Normals{ex, ey, ez, Vector3d(1, 1, 0).normalized()}).relation, Relation::kF);
}

// A fourth plane through a vertex with the triangle on its prohibited side leaves the vertex: H.
TEST(relation_taxonomy, FourthPlaneThroughVertexProhibitingTriangleIsH) {
  EXPECT_EQ(classify(Normals{ex, ey, ez, Vector3d(-1, -1, 0).normalized()}).relation, Relation::kH);
}

// A fourth plane missing the triangle, triangle on its detaching side: F (Fig. 6).
TEST(relation_taxonomy, NonIntersectingFourthPlaneAdmittingIsF) {
  EXPECT_EQ(classify(Normals{ex, ey, ez, Vector3d(1, 1, 1).normalized()}).relation, Relation::kF);
}

// A fourth plane missing the triangle, triangle on its prohibited side: I (Fig. 6).
TEST(relation_taxonomy, NonIntersectingFourthPlaneProhibitingIsI) {
  EXPECT_EQ(classify(Normals{ex, ey, ez, Vector3d(-1, -1, -1).normalized()}).relation,
            Relation::kI);
}

// Two coplanar opposing pairs leave the pole points: E (Sec. III-B-5, case 3).
TEST(relation_taxonomy, TwoCoplanarOpposingPairsIsE) {
  EXPECT_EQ(classify(Normals{ez, ey, -ey, -ez}).relation, Relation::kE);
}

// A half great circle cut by a non-coplanar fourth normal is an arc: G (Sec. III-B-5, case 3).
TEST(relation_taxonomy, HalfGreatCircleCutByFourthNormalIsG) {
  EXPECT_EQ(classify(Normals{ez, ey, -ey, Vector3d(1, 0, 1).normalized()}).relation, Relation::kG);
}

// Redundant patches (bottom, four walls and repeats) do not change the blind hole's H.
TEST(relation_taxonomy, BlindHoleWithRepeatedPatchesIsH) {
  const Classification result = classify(Normals{ez, ex, -ex, ey, -ey, ez, ex, -ey, ez, -ex});
  EXPECT_EQ(result.relation, Relation::kH);
  EXPECT_EQ(result.directions.size(), 5u);
}

// Many patches around a polygonal hole (an octagonal peg) with a bottom are H.
TEST(relation_taxonomy, OctagonalBlindHoleIsH) {
  Normals normals = {ez};
  for (int k = 0; k < 8; ++k) {
    normals.emplace_back(std::cos(k * kPi / 4), std::sin(k * kPi / 4), 0.0);
  }
  EXPECT_EQ(classify(normals).relation, Relation::kH);
}

// --- Region contents ---

// S: every direction maintains; nothing detaches or is constrained.
TEST(relation_region, SMaintainsEverything) {
  const AdmissibleRegion region = classify({}).region;
  EXPECT_TRUE(span_projector(region.maintaining).isApprox(Matrix3d::Identity()));
  EXPECT_TRUE(region.pure_detaching.empty());
  EXPECT_TRUE(region.constraint.empty());
  EXPECT_FALSE(region.empty);
}

// A: the maintaining equator is the table plane; the pure detaching motion is N1.
TEST(relation_region, ADetachesAlongN1) {
  const AdmissibleRegion region = classify(box_on_table()).region;
  EXPECT_TRUE(
      span_projector(region.maintaining).isApprox(Matrix3d::Identity() - ez * ez.transpose()));
  ASSERT_EQ(region.pure_detaching.size(), 1u);
  EXPECT_TRUE(region.pure_detaching[0].isApprox(ez));
  EXPECT_TRUE(region.constraint.empty());
}

// B: the great circle between the walls maintains; the constraint axis is +-N1.
TEST(relation_region, BConstrainsTheWallAxis) {
  const AdmissibleRegion region = classify(between_parallel_walls()).region;
  EXPECT_TRUE(
      span_projector(region.maintaining).isApprox(Matrix3d::Identity() - ey * ey.transpose()));
  EXPECT_TRUE(region.pure_detaching.empty());
  ASSERT_EQ(region.constraint.size(), 2u);
  EXPECT_TRUE(region.constraint[0].isApprox(ey));
  EXPECT_TRUE(region.constraint[1].isApprox(-ey));
}

// C: the crescent's vertices +-x maintain; the pure detaching arc runs from N1 to N2.
TEST(relation_region, CDetachesAlongTheArcBetweenTheNormals) {
  const AdmissibleRegion region = classify(corner_floor_wall()).region;
  EXPECT_TRUE(same_directions(region.maintaining, {ex, -ex}, 1e-9));
  EXPECT_TRUE(same_directions(region.pure_detaching, {ez, ey}, 1e-9));
  EXPECT_TRUE(region.constraint.empty());
}

// C with an obtuse corner: the wedge's boundary rays are perpendicular to the normals, not the
// normals themselves (N2 would violate N1 . dT >= 0).
TEST(relation_region, ObtuseCornerDetachingRaysArePerpendicularToTheNormals) {
  const Vector3d n2(0, std::sin(2 * kPi / 3), std::cos(2 * kPi / 3));
  const AdmissibleRegion region = classify(Normals{ez, n2}).region;
  EXPECT_TRUE(same_directions(region.pure_detaching,
                              {ey, Vector3d(0, std::sin(kPi / 6), std::cos(kPi / 6))}, 1e-9));
  EXPECT_LT(ez.dot(n2), 0.0);
}

// D: the half circle's end points +-x maintain, the floor normal detaches, the walls constrain.
TEST(relation_region, DDetachesAlongTheFloorNormal) {
  const AdmissibleRegion region = classify(slot()).region;
  EXPECT_TRUE(same_directions(region.maintaining, {ex, -ex}, 1e-9));
  EXPECT_TRUE(same_directions(region.pure_detaching, {ez}, 1e-9));
  ASSERT_EQ(region.constraint.size(), 2u);
  EXPECT_TRUE(region.constraint[0].isApprox(ey));
  EXPECT_TRUE(region.constraint[1].isApprox(-ey));
}

// E: the poles +-axis of the hole maintain; the plane of the walls is constrained.
TEST(relation_region, EMaintainsAlongTheHoleAxis) {
  const AdmissibleRegion region = classify(peg_in_through_hole()).region;
  EXPECT_TRUE(same_directions(region.maintaining, {ez, -ez}, 1e-9));
  EXPECT_TRUE(region.pure_detaching.empty());
  EXPECT_TRUE(
      span_projector(region.constraint).isApprox(Matrix3d::Identity() - ez * ez.transpose()));
  EXPECT_TRUE(region.constraint[0].isApprox(ex));
}

// F: the vertices of the admissible triangle are the three wall normals.
TEST(relation_region, FDetachesWithinTheTriangle) {
  const AdmissibleRegion region = classify(three_orthogonal_walls()).region;
  EXPECT_TRUE(region.maintaining.empty());
  EXPECT_TRUE(same_directions(region.pure_detaching, {ex, ey, ez}, 1e-9));
  EXPECT_TRUE(region.constraint.empty());
}

// G: the arc runs from the floor normal to the end wall's; the side walls' axis is constrained.
TEST(relation_region, GDetachesAlongTheArc) {
  const AdmissibleRegion region = classify(slot_with_end_wall()).region;
  EXPECT_TRUE(region.maintaining.empty());
  EXPECT_TRUE(same_directions(region.pure_detaching, {ez, -ex}, 1e-9));
  ASSERT_EQ(region.constraint.size(), 2u);
  EXPECT_TRUE(region.constraint[0].isApprox(ey));
  EXPECT_TRUE(region.constraint[1].isApprox(-ey));
}

// H: out of the blind hole along its axis only; the wall plane is constrained.
TEST(relation_region, HDetachesOutOfTheHole) {
  const AdmissibleRegion region = classify(blind_hole()).region;
  EXPECT_TRUE(region.maintaining.empty());
  EXPECT_TRUE(same_directions(region.pure_detaching, {ez}, 1e-9));
  EXPECT_TRUE(
      span_projector(region.constraint).isApprox(Matrix3d::Identity() - ez * ez.transpose()));
}

// I: nothing is admissible; every direction is constrained.
TEST(relation_region, IIsEmpty) {
  const AdmissibleRegion region = classify(enclosed()).region;
  EXPECT_TRUE(region.empty);
  EXPECT_TRUE(region.maintaining.empty());
  EXPECT_TRUE(region.pure_detaching.empty());
  EXPECT_TRUE(span_projector(region.constraint).isApprox(Matrix3d::Identity()));
}

// --- Degrees of freedom ---

// paper_dof reproduces the three digits of Fig. 8.
TEST(relation_dof, PaperDofMatchesFig8) {
  const std::vector<std::pair<Relation, Dof>> fig8 = {
      {Relation::kS, {3, 0, 0}}, {Relation::kA, {2, 1, 0}}, {Relation::kB, {2, 0, 1}},
      {Relation::kC, {1, 2, 0}}, {Relation::kD, {1, 1, 1}}, {Relation::kE, {1, 0, 2}},
      {Relation::kF, {0, 3, 0}}, {Relation::kG, {0, 2, 1}}, {Relation::kH, {0, 1, 2}},
      {Relation::kI, {0, 0, 3}}};
  for (const auto& [relation, dof] : fig8) {
    EXPECT_EQ(paper_dof(relation), dof) << to_letter(relation);
  }
}

// The DOF derived from each configuration's region equals Fig. 8 and sums to three.
TEST(relation_dof, DerivedDofEqualsPaperDof) {
  for (const Config& config : all_configs()) {
    const Classification result = classify(config.normals);
    ASSERT_EQ(result.relation, config.expected) << config.name;
    EXPECT_EQ(result.dof, paper_dof(result.relation)) << config.name;
    EXPECT_EQ(result.dof.maintaining + result.dof.detaching + result.dof.constraining, 3);
  }
}

// For random normal sets, the derived DOF equals Fig. 8 and the region is consistent with the
// constraints: maintaining directions keep every contact, pure detaching rays are admissible.
TEST(relation_dof, RandomNormalSetsGiveConsistentRegions) {
  std::mt19937 rng(kSeed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_int_distribution<int> count(1, 12);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // Group means of admissible rays may exceed the per-ray slack by a factor 1/cos(tolerance/2).
  const double slack = 1.01 * std::sin(ClassifierParams{}.angle_tolerance_rad);
  std::vector<int> seen(10, 0);
  for (int trial = 0; trial < 20 * kTrials; ++trial) {
    Normals normals;
    const int n = count(rng);
    for (int i = 0; i < n; ++i) {
      // Mostly axis-aligned normals, so that the degenerate relations occur too.
      if (uniform(rng) < 0.25) {
        normals.emplace_back(gauss(rng), gauss(rng), gauss(rng));
      } else {
        const int axis = std::uniform_int_distribution<int>(0, 5)(rng);
        normals.push_back((axis % 2 == 0 ? 1.0 : -1.0) * Matrix3d::Identity().col(axis / 2));
      }
    }
    const Classification result = classify(normals);
    ++seen[static_cast<std::size_t>(result.relation)];
    ASSERT_EQ(result.dof, paper_dof(result.relation));
    const AdmissibleRegion& region = result.region;
    for (const Vector3d& d : region.maintaining) {
      for (const Vector3d& n : result.directions) {
        EXPECT_LE(std::abs(n.dot(d)), slack);
      }
    }
    for (const Vector3d& d : region.pure_detaching) {
      for (const Vector3d& n : result.directions) {
        EXPECT_GE(n.dot(d), -slack);
      }
      EXPECT_NEAR(d.norm(), 1.0, 1e-9);
    }
    EXPECT_EQ(region.empty, result.relation == Relation::kI);
  }
  // The mix reaches every relation except S (which needs no normals).
  for (Relation relation : kAllRelations) {
    if (relation != Relation::kS) {
      EXPECT_GT(seen[static_cast<std::size_t>(relation)], 0) << to_letter(relation);
    }
  }
}

// --- Robustness properties ---

// 200 random rotations of each configuration give the same relation and the rotated region.
TEST(relation_property, RotationsKeepRelationAndRotateRegion) {
  std::mt19937 rng(kSeed);
  for (const Config& config : all_configs()) {
    const Classification reference = classify(config.normals);
    for (int trial = 0; trial < kTrials; ++trial) {
      const Matrix3d rotation = random_rotation(rng);
      const Classification result = classify(transformed(config.normals, rotation));
      ASSERT_EQ(result.relation, config.expected) << config.name;
      ASSERT_TRUE(region_matches(reference.region, result.region, rotation, 1e-6)) << config.name;
      ASSERT_EQ(result.directions.size(), reference.directions.size()) << config.name;
    }
  }
}

// Turning every normal by 1 deg in a random direction (on top of a random rotation) keeps the
// relation, and the region moves by no more than a few degrees.
TEST(relation_property, OneDegreePerturbationKeepsRelation) {
  std::mt19937 rng(kSeed + 1);
  for (const Config& config : all_configs()) {
    const Classification reference = classify(config.normals);
    for (int trial = 0; trial < kTrials; ++trial) {
      const Matrix3d rotation = random_rotation(rng);
      Normals normals = transformed(config.normals, rotation);
      for (Vector3d& n : normals) {
        n = perturbed(n, 1.0 * kDeg, rng);
      }
      const Classification result = classify(normals);
      ASSERT_EQ(result.relation, config.expected) << config.name << " trial " << trial;
      ASSERT_EQ(result.dof, paper_dof(result.relation));
      if (config.expected != Relation::kF) {  // F's vertex count may change with noise
        ASSERT_TRUE(region_matches(reference.region, result.region, rotation, 4.0 * kDeg))
            << config.name << " trial " << trial;
      }
    }
  }
}

// Duplicated and near-duplicated (0.5 deg) normals, in shuffled order, change neither the
// relation nor the region.
TEST(relation_property, DuplicatedNormalsKeepResult) {
  std::mt19937 rng(kSeed + 2);
  std::uniform_int_distribution<int> copies(0, 3);
  for (const Config& config : all_configs()) {
    const Classification reference = classify(config.normals);
    for (int trial = 0; trial < kTrials; ++trial) {
      Normals normals = config.normals;
      for (const Vector3d& n : config.normals) {
        for (int c = copies(rng); c > 0; --c) {
          normals.push_back(trial % 2 == 0 ? n : perturbed(n, 0.5 * kDeg, rng));
        }
      }
      std::shuffle(normals.begin(), normals.end(), rng);
      const Classification result = classify(normals);
      ASSERT_EQ(result.relation, config.expected) << config.name;
      ASSERT_EQ(result.directions.size(), reference.directions.size()) << config.name;
      ASSERT_TRUE(region_matches(reference.region, result.region, Matrix3d::Identity(), 1.0 * kDeg))
          << config.name;
    }
  }
}

// --- Interface ---

// Every relation's letter maps back to it.
TEST(relation_api, LettersRoundTrip) {
  std::string letters;
  for (Relation relation : kAllRelations) {
    letters += to_letter(relation);
    EXPECT_EQ(relation_from_letter(to_letter(relation)), relation);
  }
  EXPECT_EQ(letters, "SABCDEFGHI");
}

// Characters that name no relation give no relation.
TEST(relation_api, UnknownLetterIsNullopt) {
  EXPECT_FALSE(relation_from_letter('J').has_value());
  EXPECT_FALSE(relation_from_letter('a').has_value());
  EXPECT_FALSE(relation_from_letter('\0').has_value());
}

// Normals of any positive length are normalized before classification.
TEST(relation_api, NonUnitNormalsAreNormalized) {
  const Classification result = classify(Normals{5.0 * ez, 0.01 * ey, 1e-3 * (-ey)});
  EXPECT_EQ(result.relation, Relation::kD);
  for (const Vector3d& d : result.directions) {
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  }
}

// A non-finite normal is rejected with its index in the message.
TEST(relation_api, NonFiniteNormalThrowsNamingIndex) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Vector3d& bad : {Vector3d(nan, 0, 1), Vector3d(0, inf, 0)}) {
    try {
      classify(Normals{ez, ey, bad});
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("normal 2"), std::string::npos) << error.what();
    }
  }
}

// A zero-length normal has no direction and is rejected.
TEST(relation_api, ZeroLengthNormalThrows) {
  EXPECT_THROW(classify(Normals{ez, Vector3d::Zero()}), std::invalid_argument);
}

// The tolerance must be positive, finite and at most 15 deg.
TEST(relation_api, ToleranceOutOfRangeThrows) {
  for (double tolerance : {0.0, -1.0, 20.0 * kDeg, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW(classify(Normals{ez}, ClassifierParams{tolerance}), std::invalid_argument);
  }
}

}  // namespace
}  // namespace apo::relation_classifier

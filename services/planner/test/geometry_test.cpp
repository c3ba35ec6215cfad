#include "apo/planner/geometry.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::planner {
namespace {

using Eigen::Vector3d;
using testing::at;

constexpr double kPi = 3.14159265358979323846;

ConvexBody unit_cube_body() {
  static const ObjectModel model = [] {
    ObjectModel m;
    m.id = "cube";
    m.shape = make_box(Vector3d(-0.5, -0.5, -0.5), Vector3d(0.5, 0.5, 0.5));
    return m;
  }();
  return convex_bodies({"cube-1", &model, Pose::Identity()}).front();
}

OrientedBox box_at(const Pose& X, const Vector3d& half) { return {X, half}; }

TEST(GripperBoxes, FollowTheWorkcellGeometry) {
  const Gripper g;  // fingers 2 x 1 x 4 cm, palm 4 x 11 x 3 cm
  const auto boxes = gripper_boxes(g, 0.07, at(1.0, 2.0, 3.0));
  EXPECT_TRUE(boxes[0].X_WB.translation().isApprox(Vector3d(1.0, 2.0, 3.0 - 0.035)));
  EXPECT_TRUE(boxes[0].half_size_m.isApprox(Vector3d(0.02, 0.055, 0.015)));
  EXPECT_TRUE(boxes[1].X_WB.translation().isApprox(Vector3d(1.0, 2.0 - 0.04, 3.0)));
  EXPECT_TRUE(boxes[2].X_WB.translation().isApprox(Vector3d(1.0, 2.0 + 0.04, 3.0)));
  EXPECT_TRUE(boxes[2].half_size_m.isApprox(Vector3d(0.01, 0.005, 0.02)));
  // Rotated with the gripper frame.
  const auto turned = gripper_boxes(g, 0.07, at(0, 0, 0, kPi, 0, 0));  // G's z points down
  EXPECT_TRUE(turned[0].X_WB.translation().isApprox(Vector3d(0, 0, 0.035)));
}

TEST(Intersects, SeparatedTouchingAndOverlappingBoxes) {
  const ConvexBody cube = unit_cube_body();
  EXPECT_FALSE(intersects(box_at(at(2.0, 0, 0), Vector3d(0.4, 0.4, 0.4)), cube));
  EXPECT_TRUE(intersects(box_at(at(0.9, 0, 0), Vector3d(0.4, 0.4, 0.4)), cube));
  // 1 cm apart: clear without margin, hit with a 2 cm margin.
  const OrientedBox near = box_at(at(0.91, 0, 0), Vector3d(0.4, 0.4, 0.4));
  EXPECT_FALSE(intersects(near, cube, 0.0));
  EXPECT_TRUE(intersects(near, cube, 0.02));
}

TEST(Intersects, EdgeAgainstEdgeNeedsTheCrossAxes) {
  // A rod along (1, -1, 0), turned 45 degrees about its own axis, passes the cube's vertical edge
  // at (0.5, 0.5) at distance delta along (1, 1, 0). No face normal of either separates them;
  // only the cross product of the edge and the rod's axis does, when delta exceeds the rod's
  // half thickness.
  const ConvexBody cube = unit_cube_body();
  const auto rod = [](double delta) {
    return box_at(at(0.5 + delta, 0.5 + delta, 0.0, kPi / 4, 0.0, -kPi / 4),
                  Vector3d(1.0, 0.01, 0.01));
  };
  EXPECT_FALSE(intersects(rod(0.02), cube));
  EXPECT_TRUE(intersects(rod(0.005), cube));
  EXPECT_TRUE(intersects(rod(0.02), cube, 0.015));
}

TEST(Intersects, RandomBoxesAgreeWithPointSampling) {
  // A box that contains a sampled point of the cube's interior must intersect; a box whose
  // separating-axis test says clear must contain no cube corner and no cube point sample.
  const ConvexBody cube = unit_cube_body();
  std::srand(7);
  const auto uniform = [] { return static_cast<double>(std::rand()) / RAND_MAX; };
  int hits = 0;
  for (int n = 0; n < 300; ++n) {
    const Pose X = at(3 * uniform() - 1.5, 3 * uniform() - 1.5, 3 * uniform() - 1.5,
                      2 * kPi * uniform(), 2 * kPi * uniform(), 2 * kPi * uniform());
    const OrientedBox box =
        box_at(X, Vector3d(0.1 + 0.4 * uniform(), 0.1 + 0.4 * uniform(), 0.1 + 0.4 * uniform()));
    bool sampled_overlap = false;
    for (int i = -4; i <= 4 && !sampled_overlap; ++i) {
      for (int j = -4; j <= 4 && !sampled_overlap; ++j) {
        for (int k = -4; k <= 4 && !sampled_overlap; ++k) {
          const Vector3d p =
              X * Vector3d(box.half_size_m.x() * i / 4.0, box.half_size_m.y() * j / 4.0,
                           box.half_size_m.z() * k / 4.0);
          sampled_overlap = p.cwiseAbs().maxCoeff() < 0.5;
        }
      }
    }
    const bool hit = intersects(box, cube);
    hits += hit ? 1 : 0;
    if (sampled_overlap) {
      EXPECT_TRUE(hit) << "box " << n;
    }
  }
  EXPECT_GT(hits, 30);
  EXPECT_LT(hits, 290);
}

FacePolygon square(const Vector3d& centre, double half, const Vector3d& normal) {
  const Vector3d t1 = normal.unitOrthogonal();
  const Vector3d t2 = normal.cross(t1);
  FacePolygon f;
  f.normal_W = normal;
  f.offset_m = normal.dot(centre);
  for (const auto& [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    f.vertices_W.push_back(centre + half * (a * t1 + b * t2));
  }
  return f;
}

TEST(FaceContactArea, CoplanarOppositeFacesOverlap) {
  const FacePolygon env = square(Vector3d(0, 0, 0), 0.5, Vector3d::UnitZ());
  // Half overlapping, facing down onto it.
  FacePolygon m = square(Vector3d(0.5, 0, 0), 0.5, -Vector3d::UnitZ());
  EXPECT_NEAR(face_contact_area(m, env), 0.5, 1e-12);
  // Touching along an edge only: no face contact.
  m = square(Vector3d(1.0, 0, 0), 0.5, -Vector3d::UnitZ());
  EXPECT_EQ(face_contact_area(m, env), 0.0);
  // 2 mm above the plane: beyond the 1 mm tolerance.
  m = square(Vector3d(0, 0, 0.002), 0.5, -Vector3d::UnitZ());
  EXPECT_EQ(face_contact_area(m, env), 0.0);
  // Same direction (not opposite): no contact.
  m = square(Vector3d(0, 0, 0), 0.5, Vector3d::UnitZ());
  EXPECT_EQ(face_contact_area(m, env), 0.0);
}

TEST(FaceContactArea, NonConvexFaces) {
  // The castle's crenellated front against a wall: 10 x 8 cm minus two 2 x 2 cm crenels.
  const ObjectModel& castle = testing::deploy_models().get("castle");
  const int front = castle.shape.find_face("front");
  ASSERT_GE(front, 0);
  const FacePolygon m = castle.shape.face_in_world(front, Pose::Identity());
  const FacePolygon wall = square(Vector3d(0, -0.03, 0), 0.2, Vector3d::UnitY());
  EXPECT_NEAR(face_contact_area(m, wall), 0.1 * 0.08 - 2 * 0.02 * 0.02, 1e-12);
  // A 4 x 4 cm plate over the middle merlon and the crenels beside it: 5 mm of the body's top
  // band plus the merlon (2 x 2 cm); the crenels are not part of the face.
  const FacePolygon plate = square(Vector3d(0.0, -0.03, 0.035), 0.02, Vector3d::UnitY());
  EXPECT_NEAR(face_contact_area(m, plate), 0.04 * 0.005 + 0.02 * 0.02, 1e-12);
}

TEST(FindFaceContacts, CastleOnTheTable) {
  const ModelLibrary& models = testing::deploy_models();
  const std::vector<PlacedModel> env{{"work-table", &models.get("work_table"), Pose::Identity()}};
  const auto contacts = find_face_contacts(models.get("castle"), at(0.1, 0.0, 0.04), env);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].environment_instance_id, "work-table");
  EXPECT_TRUE(contacts[0].normal_W.isApprox(Vector3d::UnitZ()));
  EXPECT_NEAR(contacts[0].overlap_area_m2, 0.1 * 0.06, 1e-12);
  EXPECT_TRUE(find_face_contacts(models.get("castle"), at(0.1, 0.0, 0.05), env).empty());
}

TEST(SlideDistance, HowFarAFaceCanSlideBeforeItLeaves) {
  const FacePolygon env = square(Vector3d(0, 0, 0), 0.5, Vector3d::UnitZ());
  const FacePolygon m = square(Vector3d(0.2, 0, 0), 0.1, -Vector3d::UnitZ());
  EXPECT_NEAR(slide_distance(m, env, Vector3d::UnitX()), 0.5 - 0.1, 1e-12);
  EXPECT_NEAR(slide_distance(m, env, -Vector3d::UnitX()), 0.5 + 0.3, 1e-12);
}

}  // namespace
}  // namespace apo::planner

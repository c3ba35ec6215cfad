#include "apo/common/polyhedron.hpp"

#include <algorithm>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace apo {
namespace {

using ::testing::AllOf;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;

Polyhedron unit_cube() { return make_box({0, 0, 0}, {1, 1, 1}); }

// A prism: the counter-clockwise (x, z) profile extruded along y over [y0, y1]. Front face at
// y0, back face at y1, one side quad per profile edge.
Polyhedron extrude_xz(const std::vector<Eigen::Vector2d>& profile, double y0, double y1) {
  Polyhedron shape;
  const int n = static_cast<int>(profile.size());
  for (const double y : {y0, y1}) {
    for (const Eigen::Vector2d& p : profile) {
      shape.vertices_O.emplace_back(p.x(), y, p.y());
    }
  }
  Face front{{}, {}, 0.0, "front"};
  Face back{{}, {}, 0.0, "back"};
  for (int i = 0; i < n; ++i) {
    front.loop.push_back(i);
    back.loop.push_back(2 * n - 1 - i);
  }
  shape.faces = {front, back};
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    shape.faces.push_back({{j, i, n + i, n + j}, {}, 0.0, "side_" + std::to_string(i)});
  }
  shape.update_face_planes();
  return shape;
}

// An L-shaped prism: a non-convex front and back face, volume 3.
Polyhedron l_prism() {
  return extrude_xz({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, 0.0, 1.0);
}

// A box from make_box is a valid polyhedron.
TEST(PolyhedronTest, BoxIsValid) { EXPECT_THAT(unit_cube().validate(), IsEmpty()); }

// A prism with non-convex faces is valid.
TEST(PolyhedronTest, NonConvexPrismIsValid) { EXPECT_THAT(l_prism().validate(), IsEmpty()); }

// Volume, centroid and bounds of a box.
TEST(PolyhedronTest, BoxVolumeCentroidAndBounds) {
  const Polyhedron box = make_box({-1, 0, 2}, {1, 3, 6});
  EXPECT_NEAR(box.volume(), 2.0 * 3.0 * 4.0, 1e-12);
  EXPECT_TRUE(box.centroid().isApprox(Eigen::Vector3d(0, 1.5, 4), 1e-12));
  EXPECT_EQ(box.bounds().min(), Eigen::Vector3d(-1, 0, 2));
  EXPECT_EQ(box.bounds().max(), Eigen::Vector3d(1, 3, 6));
}

// Volume and centroid of a non-convex prism.
TEST(PolyhedronTest, NonConvexVolumeAndCentroid) {
  const Polyhedron shape = l_prism();
  EXPECT_NEAR(shape.volume(), 3.0, 1e-12);
  EXPECT_TRUE(shape.centroid().isApprox(Eigen::Vector3d(5.0 / 6.0, 0.5, 5.0 / 6.0), 1e-12));
  EXPECT_NEAR(shape.face_area(shape.find_face("front")), 3.0, 1e-12);
}

// Face normals point outward and offsets put the vertices on the plane.
TEST(PolyhedronTest, FacePlanesAreOutward) {
  const Polyhedron box = unit_cube();
  const Face& top = box.faces[box.find_face("top")];
  EXPECT_TRUE(top.normal_O.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(top.offset_m, 1.0, 1e-15);
  const Face& left = box.faces[box.find_face("-x")];
  EXPECT_TRUE(left.normal_O.isApprox(-Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(left.offset_m, 0.0, 1e-15);
}

// Removing a face leaves an open surface, reported at the faces around the hole.
TEST(PolyhedronTest, OpenModelNamesFaceAdjacentToHole) {
  Polyhedron box = unit_cube();
  box.faces.erase(box.faces.begin() + box.find_face("top"));
  const std::vector<std::string> problems = box.validate();
  EXPECT_THAT(problems, Contains(AllOf(HasSubstr("face '+x'"), HasSubstr("open"))));
  EXPECT_THAT(problems, Contains(AllOf(HasSubstr("face '-y'"), HasSubstr("open"))));
}

// A face whose loop is reversed is named as reversed.
TEST(PolyhedronTest, ReversedFaceIsNamed) {
  Polyhedron box = unit_cube();
  auto& loop = box.faces[box.find_face("+x")].loop;
  std::reverse(loop.begin(), loop.end());
  box.update_face_planes();
  const std::vector<std::string> problems = box.validate();
  EXPECT_THAT(problems, Contains(HasSubstr("face '+x' (faces[1]) is reversed")));
  // The neighbours are not blamed.
  EXPECT_THAT(problems, Not(Contains(HasSubstr("face 'top'"))));
}

// A polyhedron with every face reversed is inside out.
TEST(PolyhedronTest, InsideOutIsReported) {
  Polyhedron box = unit_cube();
  for (Face& face : box.faces) {
    std::reverse(face.loop.begin(), face.loop.end());
  }
  box.update_face_planes();
  EXPECT_LT(box.volume(), 0.0);
  EXPECT_THAT(box.validate(), Contains(HasSubstr("inside out")));
}

// A vertex moved off its face's plane makes that face non-planar; the message gives the
// distance.
TEST(PolyhedronTest, NonPlanarFaceIsNamedWithDistance) {
  Polyhedron box = unit_cube();
  box.vertices_O[7].x() += 0.001;  // corner (1, 1, 1): only the +x face tilts out of plane
  box.update_face_planes();
  const std::vector<std::string> problems = box.validate();
  EXPECT_THAT(problems, Contains(AllOf(HasSubstr("face '+x' (faces[1]) is not planar"),
                                       HasSubstr("is 0.00025 m from the face's plane"))));
  EXPECT_THAT(problems, Not(Contains(HasSubstr("face 'top'"))));
}

// A face with an edge of zero length is degenerate.
TEST(PolyhedronTest, DegenerateFaceIsReported) {
  Polyhedron box = unit_cube();
  box.vertices_O[1] = box.vertices_O[0];
  box.update_face_planes();
  const std::vector<std::string> problems = box.validate();
  EXPECT_THAT(problems, Contains(HasSubstr("is degenerate")));
  EXPECT_THAT(problems, Contains(HasSubstr("vertices 0 and 1 coincide")));
}

// A self-intersecting face loop is not a simple polygon.
TEST(PolyhedronTest, SelfIntersectingFaceIsReported) {
  Polyhedron box = unit_cube();
  box.vertices_O.emplace_back(0.5, -0.5, 1.0);
  box.faces[box.find_face("top")].loop = {4, 5, 7, 8, 6};
  box.update_face_planes();
  EXPECT_THAT(box.validate(), Contains(HasSubstr("face 'top' (faces[5]) is not a simple polygon")));
}

// A loop index beyond the vertex list is reported with its position.
TEST(PolyhedronTest, IndexOutOfRangeIsReported) {
  Polyhedron box = unit_cube();
  box.faces[0].loop[2] = 40;
  EXPECT_THAT(box.validate(),
              Contains("face '-x' (faces[0]): loop[2] = 40 is out of range (8 vertices)"));
}

// A face with fewer than 3 vertices is reported.
TEST(PolyhedronTest, FaceWithTwoVerticesIsReported) {
  Polyhedron box = unit_cube();
  box.faces[0].loop = {0, 4};
  EXPECT_THAT(box.validate(), Contains(HasSubstr("face '-x' (faces[0]) has 2 vertices")));
}

// A vertex used by no face is reported.
TEST(PolyhedronTest, UnusedVertexIsReported) {
  Polyhedron box = unit_cube();
  box.vertices_O.emplace_back(5, 5, 5);
  EXPECT_THAT(box.validate(), Contains("vertex 8 is not used by any face"));
}

// Stale stored planes (loop edited without update_face_planes) are reported.
TEST(PolyhedronTest, StalePlaneIsReported) {
  Polyhedron box = unit_cube();
  box.faces[5].normal_O = -box.faces[5].normal_O;
  EXPECT_THAT(box.validate(), Contains(HasSubstr("stored normal_O/offset_m do not match")));
}

// Too few vertices and faces are reported.
TEST(PolyhedronTest, EmptyPolyhedronIsReported) {
  const std::vector<std::string> problems = Polyhedron{}.validate();
  EXPECT_THAT(problems, Contains(HasSubstr("has 0 vertices")));
  EXPECT_THAT(problems, Contains(HasSubstr("has 0 faces")));
}

// A box has 12 edges, each between two faces, faces[0] running vertices[0] -> vertices[1].
TEST(PolyhedronTest, EdgesOfBox) {
  const Polyhedron box = unit_cube();
  const std::vector<Edge> edges = box.edges();
  ASSERT_EQ(edges.size(), 12U);
  for (const Edge& edge : edges) {
    ASSERT_GE(edge.faces[0], 0);
    ASSERT_GE(edge.faces[1], 0);
    EXPECT_NE(edge.faces[0], edge.faces[1]);
    const auto& loop = box.faces[edge.faces[0]].loop;
    const auto it = std::find(loop.begin(), loop.end(), edge.vertices[0]);
    ASSERT_NE(it, loop.end());
    const auto next = std::next(it) == loop.end() ? loop.begin() : std::next(it);
    EXPECT_EQ(*next, edge.vertices[1]);
  }
}

// An open surface's boundary edges have no second face.
TEST(PolyhedronTest, EdgesOfOpenSurfaceHaveMissingFace) {
  Polyhedron box = unit_cube();
  box.faces.pop_back();
  const std::vector<Edge> edges = box.edges();
  EXPECT_EQ(
      std::count_if(edges.begin(), edges.end(), [](const Edge& e) { return e.faces[1] == -1; }), 4);
}

// A face placed in the world has transformed vertices, normal and a consistent offset.
TEST(PolyhedronTest, FaceInWorld) {
  const Polyhedron box = unit_cube();
  const Pose X_WO = make_pose_rpy({1, 2, 3}, 0.3, -0.2, 1.1);
  const int top = box.find_face("top");
  const FacePolygon face = box.face_in_world(top, X_WO);
  ASSERT_EQ(face.vertices_W.size(), 4U);
  EXPECT_TRUE(face.vertices_W[0].isApprox(X_WO * box.vertices_O[4]));
  EXPECT_TRUE(face.normal_W.isApprox(X_WO.linear() * Eigen::Vector3d::UnitZ()));
  for (const Eigen::Vector3d& p_W : face.vertices_W) {
    EXPECT_NEAR(face.normal_W.dot(p_W), face.offset_m, 1e-12);
  }
  EXPECT_EQ(box.faces_in_world(X_WO).size(), 6U);
  EXPECT_THROW(box.face_in_world(6, X_WO), std::out_of_range);
}

// World bounds of a rotated box.
TEST(PolyhedronTest, BoundsInWorld) {
  const Polyhedron box = make_box({-1, -2, -3}, {1, 2, 3});
  const Eigen::AlignedBox3d bounds =
      box.bounds_in_world(make_pose_rpy({10, 0, 0}, 0, 0, std::numbers::pi / 2));
  EXPECT_TRUE(bounds.min().isApprox(Eigen::Vector3d(8, -1, -3)));
  EXPECT_TRUE(bounds.max().isApprox(Eigen::Vector3d(12, 1, 3)));
}

// The winding number is 1 inside and 0 outside, also in the notch of a non-convex shape.
TEST(PolyhedronTest, WindingNumberInsideAndOutside) {
  const Polyhedron shape = l_prism();
  EXPECT_NEAR(shape.winding_number({0.5, 0.5, 0.5}), 1.0, 1e-12);
  EXPECT_NEAR(shape.winding_number({0.5, 0.5, 1.5}), 1.0, 1e-12);
  EXPECT_NEAR(shape.winding_number({1.5, 0.5, 1.5}), 0.0, 1e-12);  // the notch
  EXPECT_NEAR(shape.winding_number({5, 5, 5}), 0.0, 1e-12);
  EXPECT_FALSE(shape.contains({1.5, 0.5, 1.5}));
}

// make_box rejects empty or inverted bounds.
TEST(PolyhedronTest, MakeBoxRejectsInvertedBounds) {
  EXPECT_THROW(make_box({0, 0, 0}, {1, 0, 1}), std::invalid_argument);
}

// The hull of a cube's corners has 6 square facets, 8 corners and volume 1.
TEST(ConvexHullTest, CubeHull) {
  const ConvexHull hull = convex_hull(unit_cube().vertices_O);
  EXPECT_EQ(hull.facets.size(), 6U);
  EXPECT_EQ(hull.extreme_points.size(), 8U);
  EXPECT_NEAR(hull.volume_m3, 1.0, 1e-12);
  for (const HullFacet& facet : hull.facets) {
    EXPECT_EQ(facet.loop.size(), 4U);
  }
}

// Facet loops are counter-clockwise seen from outside.
TEST(ConvexHullTest, FacetsAreOutward) {
  const std::vector<Eigen::Vector3d> points = unit_cube().vertices_O;
  const ConvexHull hull = convex_hull(points);
  for (const HullFacet& facet : hull.facets) {
    const Eigen::Vector3d n = (points[facet.loop[1]] - points[facet.loop[0]])
                                  .cross(points[facet.loop[2]] - points[facet.loop[1]]);
    EXPECT_GT(n.dot(facet.normal), 0.0);
    EXPECT_LT(facet.normal.dot(Eigen::Vector3d(0.5, 0.5, 0.5)), facet.offset_m);
  }
}

// Points inside, on a facet or repeated are not corners.
TEST(ConvexHullTest, InteriorAndRepeatedPointsAreNotCorners) {
  std::vector<Eigen::Vector3d> points = unit_cube().vertices_O;
  points.emplace_back(0.5, 0.5, 0.5);  // inside
  points.emplace_back(0.5, 0.5, 1.0);  // on the top facet
  points.push_back(points[0]);         // repeated
  const ConvexHull hull = convex_hull(points);
  EXPECT_EQ(hull.extreme_points, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_NEAR(hull.volume_m3, 1.0, 1e-12);
}

// The hull of a tetrahedron's corners has 4 facets and volume 1/6.
TEST(ConvexHullTest, TetrahedronVolume) {
  const std::vector<Eigen::Vector3d> points{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const ConvexHull hull = convex_hull(points);
  EXPECT_EQ(hull.facets.size(), 4U);
  EXPECT_NEAR(hull.volume_m3, 1.0 / 6.0, 1e-12);
}

// Coplanar points have no volume.
TEST(ConvexHullTest, CoplanarPointsAreFlat) {
  const std::vector<Eigen::Vector3d> points{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  EXPECT_NEAR(convex_hull(points).volume_m3, 0.0, 1e-15);
}

// The L prism is exactly two boxes.
TEST(ConvexPartsTest, AcceptsExactDecomposition) {
  const std::vector<ConvexPart> parts{make_box_part("foot", {0, 0, 0}, {2, 1, 1}),
                                      make_box_part("leg", {0, 0, 1}, {1, 1, 2})};
  EXPECT_THAT(validate_convex_parts(l_prism(), parts), IsEmpty());
}

// A part given by the L prism's own (non-convex) corners is rejected.
TEST(ConvexPartsTest, RejectsNonConvexPart) {
  const Polyhedron shape = l_prism();
  const std::vector<ConvexPart> parts{{"whole", shape.vertices_O}};
  EXPECT_THAT(
      validate_convex_parts(shape, parts),
      Contains(HasSubstr("convex part 'whole' (convex_parts[0]): point 3 is not a corner")));
}

// A part reaching into the notch lies outside the shape.
TEST(ConvexPartsTest, RejectsPartOutsideShape) {
  const std::vector<ConvexPart> parts{make_box_part("foot", {0, 0, 0}, {2, 1, 1}),
                                      make_box_part("leg", {0, 0, 1}, {1.5, 1, 2})};
  EXPECT_THAT(validate_convex_parts(l_prism(), parts),
              Contains(HasSubstr("convex part 'leg' (convex_parts[1]): point 1 lies outside")));
}

// Parts that leave a gap do not add up to the shape's volume.
TEST(ConvexPartsTest, RejectsGap) {
  const std::vector<ConvexPart> parts{make_box_part("foot", {0, 0, 0}, {2, 1, 1})};
  EXPECT_THAT(validate_convex_parts(l_prism(), parts),
              Contains(HasSubstr("overlap or leave gaps")));
}

// A flat part is rejected.
TEST(ConvexPartsTest, RejectsFlatPart) {
  const std::vector<ConvexPart> parts{{"flat", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}}};
  EXPECT_THAT(validate_convex_parts(unit_cube(), parts), Contains(HasSubstr("is flat")));
}

}  // namespace
}  // namespace apo

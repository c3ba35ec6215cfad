#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apo/common/pose.hpp"

namespace apo {

/// Default tolerance [m] of the geometric checks: planarity, coincident vertices, convexity.
inline constexpr double kGeometryTolerance = 1e-6;

/// One planar face of a Polyhedron: a simple polygon, possibly non-convex, without holes (a
/// region with a hole is modelled as several coplanar faces meeting corner to corner, so that no
/// vertex lies inside another face's edge). `loop` lists vertex indices counter-clockwise seen
/// from outside, so the right-hand rule gives the outward normal.
struct Face {
  std::vector<int> loop;
  /// Outward unit normal in the object frame O; derived from `loop` by
  /// Polyhedron::update_face_planes() (Newell's method).
  Eigen::Vector3d normal_O = Eigen::Vector3d::Zero();
  /// The face's plane is {p_O : normal_O . p_O = offset_m} [m]; derived like normal_O.
  double offset_m = 0.0;
  /// Unique within the polyhedron ("top", "hole_+x"); used in messages and contact reports.
  std::string name;
};

/// An undirected edge of a closed polyhedron. faces[0] traverses vertices[0] -> vertices[1],
/// faces[1] the opposite way; faces[1] is -1 if the surface is open at this edge.
struct Edge {
  std::array<int, 2> vertices{-1, -1};
  std::array<int, 2> faces{-1, -1};
};

/// A face placed in the world: vertices (counter-clockwise seen from outside), outward normal
/// and plane offset (normal_W . p_W = offset_m for points on the face), all in frame W.
struct FacePolygon {
  std::vector<Eigen::Vector3d> vertices_W;
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();
  double offset_m = 0.0;
};

/// A convex piece of an object, given as the corners of its convex hull in the object frame O
/// (every point must be a corner). A model's parts together fill its shape (for Bullet compound
/// shapes and ray casting).
struct ConvexPart {
  std::string name;
  std::vector<Eigen::Vector3d> vertices_O;
};

/// One facet of a ConvexHull: point indices counter-clockwise seen from outside (corners only),
/// outward unit normal, and plane offset (normal . p = offset_m).
struct HullFacet {
  std::vector<int> loop;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double offset_m = 0.0;
};

/// The convex hull of a point set, as computed by convex_hull().
struct ConvexHull {
  std::vector<HullFacet> facets;
  /// Indices of the points that are corners of the hull, ascending.
  std::vector<int> extreme_points;
  double volume_m3 = 0.0;
};

/// A closed polyhedral surface in its object frame O: the geometric model of an object (§III-A:
/// "a world of polyhedral objects"). Lengths in metres. The data is plain; the functions below
/// derive planes, check the model, and measure it.
struct Polyhedron {
  std::vector<Eigen::Vector3d> vertices_O;
  std::vector<Face> faces;

  /// Sets every face's normal_O and offset_m from its loop (Newell's normal, plane through the
  /// mean of the loop's vertices). Faces with an invalid loop get a zero normal.
  void update_face_planes();

  /// Every problem that makes this not a valid closed, outward-oriented polyhedron; empty if
  /// valid. Checks: at least 4 vertices and 4 faces, finite coordinates; each face has >= 3
  /// distinct in-range vertex indices, is not degenerate, is planar within `tolerance_m` (the
  /// message names the face and the distance), is a simple polygon and matches its stored plane;
  /// no two vertices coincide and every vertex is used; every directed edge (a, b) has exactly one
  /// opposite (b, a) in another face (an open surface names the face whose edge has no partner; a
  /// reversed face, whose edges run the same way as its neighbours', is named); and the signed
  /// volume is positive (not inside out).
  std::vector<std::string> validate(double tolerance_m = kGeometryTolerance) const;

  /// Signed volume [m^3] by the divergence theorem; negative if the faces point inward.
  double volume() const;

  /// Centre of the enclosed volume (uniform density), in O.
  Eigen::Vector3d centroid() const;

  /// Axis-aligned bounds of the vertices in O.
  Eigen::AlignedBox3d bounds() const;

  /// Axis-aligned bounds of the vertices placed at X_WO, in W.
  Eigen::AlignedBox3d bounds_in_world(const Pose& X_WO) const;

  /// The unique undirected edges, sorted by vertex indices.
  std::vector<Edge> edges() const;

  /// Area [m^2] of face `face`.
  double face_area(int face) const;

  /// Face `face` with the object placed at X_WO.
  /// @throws std::out_of_range if `face` is not a face index.
  FacePolygon face_in_world(int face, const Pose& X_WO) const;

  /// Every face with the object placed at X_WO, in face order.
  std::vector<FacePolygon> faces_in_world(const Pose& X_WO) const;

  /// The winding number of the surface around p_O: 1 inside, 0 outside (undefined on the
  /// surface). Requires a valid polyhedron.
  double winding_number(const Eigen::Vector3d& p_O) const;

  /// True if p_O is inside (winding number above 1/2).
  bool contains(const Eigen::Vector3d& p_O) const;

  /// Index of the face named `name`, or -1.
  int find_face(std::string_view name) const;

  /// "face 'top' (faces[4])": how messages name a face.
  std::string face_label(int face) const;
};

/// The axis-aligned box [min_O, max_O] with faces "-x", "+x", "-y", "+y", "bottom", "top" and
/// vertex i at (x_i, y_i, z_i) where bit 0, 1, 2 of i selects max_O for x, y, z.
/// @throws std::invalid_argument unless min_O < max_O in every coordinate.
Polyhedron make_box(const Eigen::Vector3d& min_O, const Eigen::Vector3d& max_O);

/// The 8 corners of the box [min_O, max_O] as a convex part.
ConvexPart make_box_part(std::string name, const Eigen::Vector3d& min_O,
                         const Eigen::Vector3d& max_O);

/// The convex hull of `points`, with points within `tolerance_m` of a facet plane counted on it.
/// Intended for the small point sets of convex parts (brute force over point triples). Fewer
/// than 4 points or coplanar points give a hull of zero volume.
ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points,
                       double tolerance_m = kGeometryTolerance);

/// Problems with `parts` as a convex decomposition of `shape` (a valid polyhedron); empty if
/// none. Each part must have at least 4 points, all of them corners of its convex hull, and a
/// non-zero volume; every point must lie in the shape (or on its surface); and the part volumes
/// must add up to the shape's volume (parts neither overlap nor leave gaps). No parts is valid.
std::vector<std::string> validate_convex_parts(const Polyhedron& shape,
                                               const std::vector<ConvexPart>& parts,
                                               double tolerance_m = kGeometryTolerance);

}  // namespace apo

#pragma once

/// Planar polygon geometry for face contacts: triangulation of simple (possibly non-convex)
/// polygons, convex clipping, and the exact area of the intersection of two simple polygons.
/// Coordinates are 2-D points in some frame of the common plane [m].

#include <array>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace apo::relation_classifier {

using Polygon2 = std::vector<Eigen::Vector2d>;

/// Signed area [m^2] by the shoelace formula: positive for counter-clockwise vertices.
double signed_area(std::span<const Eigen::Vector2d> polygon);

/// Ear-clipping triangulation of a simple polygon without holes, in either orientation; convex
/// or not; collinear vertices allowed. Returns index triples into `polygon`, each triangle
/// counter-clockwise, together covering the polygon exactly (degenerate ears at collinear
/// vertices are left out). Fewer than 3 vertices give no triangles.
std::vector<std::array<int, 3>> triangulate(std::span<const Eigen::Vector2d> polygon);

/// The intersection of the convex polygon `subject` with the convex polygon `clip`, both
/// counter-clockwise (Sutherland-Hodgman), written to `out` (counter-clockwise, possibly empty or
/// degenerate).
void clip_convex(std::span<const Eigen::Vector2d> subject, std::span<const Eigen::Vector2d> clip,
                 Polygon2& out);

/// Area [m^2] of the intersection of two convex counter-clockwise polygons.
double convex_overlap_area(std::span<const Eigen::Vector2d> a, std::span<const Eigen::Vector2d> b);

/// Area [m^2] of the intersection of two simple polygons (either orientation, non-convex
/// allowed): both are triangulated and the convex overlaps of all triangle pairs are summed,
/// which is exact because the triangles of one polygon do not overlap. Polygons that only touch
/// along an edge or at a vertex give 0.
double overlap_area(std::span<const Eigen::Vector2d> a, std::span<const Eigen::Vector2d> b);

/// The convex hull of `points`, counter-clockwise, without collinear points (Andrew's monotone
/// chain). Fewer than 3 non-collinear points give a degenerate hull of fewer than 3 points.
Polygon2 convex_hull_2d(std::vector<Eigen::Vector2d> points);

}  // namespace apo::relation_classifier

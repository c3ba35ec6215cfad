#pragma once

// Shared by contacts.cpp and disassembly.cpp: a 2-D frame in an environment face's plane and the
// triangles of faces projected into it.

#include <array>
#include <vector>

#include <Eigen/Core>

#include "apo/common/polyhedron.hpp"

namespace apo::relation_classifier::detail {

using Triangle2 = std::array<Eigen::Vector2d, 3>;

// An orthonormal frame (u, v, normal) with origin on a face's plane; u x v = normal.
struct PlaneFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();

  Eigen::Vector2d project(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d r = p_W - origin;
    return {u.dot(r), v.dot(r)};
  }
  Eigen::Vector2d project_direction(const Eigen::Vector3d& d_W) const {
    return {u.dot(d_W), v.dot(d_W)};
  }
  Eigen::Vector3d lift(const Eigen::Vector2d& p) const { return origin + p.x() * u + p.y() * v; }
};

PlaneFrame plane_frame(const FacePolygon& face);

// The triangles `triangles` (positions in the face's vertex list) of `face`, projected
// orthogonally into `frame`, each made counter-clockwise; degenerate ones are dropped.
void project_triangles(const FacePolygon& face, const std::vector<std::array<int, 3>>& triangles,
                       const PlaneFrame& frame, std::vector<Triangle2>& out);

// True if the 2-D bounds of the two triangles intersect.
bool bounds_overlap(const Triangle2& a, const Triangle2& b);

}  // namespace apo::relation_classifier::detail

#include "apo/planner/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace apo::planner {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Two unit directions closer than this (|cos| above 1 - kSameDirection) are one SAT axis.
constexpr double kSameDirection = 1e-9;
// Cross products shorter than this give no separating axis (parallel edges).
constexpr double kMinAxisLength = 1e-9;

void add_direction(std::vector<Vector3d>& directions, const Vector3d& d) {
  const double length = d.norm();
  if (length < kMinAxisLength) {
    return;
  }
  const Vector3d u = d / length;
  for (const Vector3d& existing : directions) {
    if (std::abs(existing.dot(u)) > 1.0 - kSameDirection) {
      return;
    }
  }
  directions.push_back(u);
}

ConvexBody make_body(const std::string& instance_id, const std::string& part_name,
                     const std::vector<Vector3d>& points_O, const Pose& X_WO) {
  ConvexBody body;
  body.instance_id = instance_id;
  body.part_name = part_name;
  const ConvexHull hull = convex_hull(points_O);
  const auto& corners = hull.extreme_points;
  if (corners.empty()) {
    for (const Vector3d& p : points_O) {
      body.vertices_W.push_back(X_WO * p);
    }
  } else {
    for (int i : corners) {
      body.vertices_W.push_back(X_WO * points_O[static_cast<std::size_t>(i)]);
    }
  }
  for (const HullFacet& facet : hull.facets) {
    add_direction(body.face_normals_W, X_WO.linear() * facet.normal);
    for (std::size_t i = 0; i < facet.loop.size(); ++i) {
      const Vector3d& a = points_O[static_cast<std::size_t>(facet.loop[i])];
      const Vector3d& b =
          points_O[static_cast<std::size_t>(facet.loop[(i + 1) % facet.loop.size()])];
      add_direction(body.edge_directions_W, X_WO.linear() * (b - a));
    }
  }
  for (const Vector3d& v : body.vertices_W) {
    body.bounds_W.extend(v);
  }
  return body;
}

Eigen::AlignedBox3d box_bounds(const OrientedBox& box, double margin_m) {
  const Eigen::Matrix3d& R = box.X_WB.linear();
  const Vector3d half = box.half_size_m + Vector3d::Constant(margin_m);
  const Vector3d extent = R.cwiseAbs() * half;
  const Vector3d c = box.X_WB.translation();
  return Eigen::AlignedBox3d(c - extent, c + extent);
}

// True if `axis` (not necessarily unit) separates the box from the body.
bool separates(const Vector3d& axis, const OrientedBox& box, const Vector3d& half,
               const ConvexBody& body) {
  const Eigen::Matrix3d& R = box.X_WB.linear();
  const double c = axis.dot(box.X_WB.translation());
  const double r = std::abs(axis.dot(R.col(0))) * half.x() +
                   std::abs(axis.dot(R.col(1))) * half.y() +
                   std::abs(axis.dot(R.col(2))) * half.z();
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (const Vector3d& v : body.vertices_W) {
    const double s = axis.dot(v);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  return hi < c - r || lo > c + r;
}

// 2-D polygon helpers for the overlap of two coplanar faces.
using Polygon2 = std::vector<Vector2d>;

double cross2(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double signed_area(const Polygon2& p) {
  double area = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    area += cross2(p[i], p[(i + 1) % p.size()]);
  }
  return 0.5 * area;
}

bool strictly_inside_triangle(const Vector2d& p, const Vector2d& a, const Vector2d& b,
                              const Vector2d& c, double eps) {
  return cross2(b - a, p - a) > eps && cross2(c - b, p - b) > eps && cross2(a - c, p - c) > eps;
}

// Ear clipping of a simple counter-clockwise polygon into triangles.
std::vector<std::array<Vector2d, 3>> triangulate(const Polygon2& polygon) {
  std::vector<std::array<Vector2d, 3>> triangles;
  std::vector<std::size_t> remaining(polygon.size());
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    remaining[i] = i;
  }
  double scale = 0.0;
  for (const Vector2d& p : polygon) {
    scale = std::max(scale, p.cwiseAbs().maxCoeff());
  }
  const double eps = 1e-12 * std::max(scale * scale, 1e-12);
  while (remaining.size() > 3) {
    bool clipped = false;
    const std::size_t n = remaining.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Vector2d& a = polygon[remaining[(i + n - 1) % n]];
      const Vector2d& b = polygon[remaining[i]];
      const Vector2d& c = polygon[remaining[(i + 1) % n]];
      if (cross2(b - a, c - b) < -eps) {
        continue;  // reflex vertex
      }
      bool ear = true;
      for (std::size_t j = 0; j < n && ear; ++j) {
        const std::size_t k = remaining[j];
        if (k != remaining[(i + n - 1) % n] && k != remaining[i] && k != remaining[(i + 1) % n]) {
          ear = !strictly_inside_triangle(polygon[k], a, b, c, eps);
        }
      }
      if (ear) {
        triangles.push_back({a, b, c});
        remaining.erase(remaining.begin() + static_cast<std::ptrdiff_t>(i));
        clipped = true;
        break;
      }
    }
    if (!clipped) {
      break;  // numerically degenerate: fan the rest
    }
  }
  for (std::size_t i = 1; i + 1 < remaining.size(); ++i) {
    triangles.push_back({polygon[remaining[0]], polygon[remaining[i]], polygon[remaining[i + 1]]});
  }
  return triangles;
}

// Sutherland-Hodgman: the part of convex `subject` inside the counter-clockwise triangle `clip`.
Polygon2 clip_convex(const Polygon2& subject, const std::array<Vector2d, 3>& clip) {
  Polygon2 output = subject;
  for (std::size_t e = 0; e < 3 && !output.empty(); ++e) {
    const Vector2d& a = clip[e];
    const Vector2d& b = clip[(e + 1) % 3];
    const Polygon2 input = std::move(output);
    output.clear();
    for (std::size_t i = 0; i < input.size(); ++i) {
      const Vector2d& p = input[i];
      const Vector2d& q = input[(i + 1) % input.size()];
      const double sp = cross2(b - a, p - a);
      const double sq = cross2(b - a, q - a);
      if (sp >= 0.0) {
        output.push_back(p);
      }
      if ((sp >= 0.0) != (sq >= 0.0)) {
        output.push_back(p + (q - p) * (sp / (sp - sq)));
      }
    }
  }
  return output;
}

Polygon2 project(const std::vector<Vector3d>& vertices, const Vector3d& origin, const Vector3d& t1,
                 const Vector3d& t2) {
  Polygon2 p;
  p.reserve(vertices.size());
  for (const Vector3d& v : vertices) {
    p.emplace_back((v - origin).dot(t1), (v - origin).dot(t2));
  }
  if (signed_area(p) < 0.0) {
    std::reverse(p.begin(), p.end());
  }
  return p;
}

Eigen::AlignedBox2d bounds2(const Polygon2& p) {
  Eigen::AlignedBox2d box;
  for (const Vector2d& v : p) {
    box.extend(v);
  }
  return box;
}

}  // namespace

std::array<OrientedBox, 3> gripper_boxes(const Gripper& gripper, double opening_m,
                                         const Pose& X_WG) {
  const Vector3d& f = gripper.finger_size_m;
  const Vector3d& p = gripper.palm_size_m;
  const double finger_y = opening_m / 2.0 + f.y() / 2.0;
  const auto place = [&](const Vector3d& p_GB, const Vector3d& size) {
    OrientedBox box;
    box.X_WB = X_WG * Eigen::Translation3d(p_GB);
    box.half_size_m = size / 2.0;
    return box;
  };
  return {place(Vector3d(0.0, 0.0, -(f.z() + p.z()) / 2.0), p),
          place(Vector3d(0.0, -finger_y, 0.0), f), place(Vector3d(0.0, finger_y, 0.0), f)};
}

std::vector<ConvexBody> convex_bodies(const PlacedModel& object) {
  std::vector<ConvexBody> bodies;
  if (object.model == nullptr) {
    return bodies;
  }
  if (object.model->convex_parts.empty()) {
    bodies.push_back(
        make_body(object.instance_id, "hull", object.model->shape.vertices_O, object.X_WO));
    return bodies;
  }
  for (const ConvexPart& part : object.model->convex_parts) {
    bodies.push_back(make_body(object.instance_id, part.name, part.vertices_O, object.X_WO));
  }
  return bodies;
}

bool intersects(const OrientedBox& box, const ConvexBody& body, double margin_m) {
  if (body.vertices_W.empty()) {
    return false;
  }
  Eigen::AlignedBox3d grown = body.bounds_W;
  if (!box_bounds(box, margin_m).intersects(grown)) {
    return false;
  }
  const Vector3d half = box.half_size_m + Vector3d::Constant(margin_m);
  const Eigen::Matrix3d& R = box.X_WB.linear();
  for (int i = 0; i < 3; ++i) {
    if (separates(R.col(i), box, half, body)) {
      return false;
    }
  }
  for (const Vector3d& n : body.face_normals_W) {
    if (separates(n, box, half, body)) {
      return false;
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (const Vector3d& e : body.edge_directions_W) {
      const Vector3d axis = R.col(i).cross(e);
      if (axis.norm() >= kMinAxisLength && separates(axis, box, half, body)) {
        return false;
      }
    }
  }
  return true;
}

double face_contact_area(const FacePolygon& manipulated_W, const FacePolygon& environment_W,
                         const ContactTolerances& tolerances) {
  const Vector3d& n = environment_W.normal_W;
  if (manipulated_W.vertices_W.size() < 3 || environment_W.vertices_W.size() < 3 ||
      manipulated_W.normal_W.dot(n) > -std::cos(tolerances.angle_rad)) {
    return 0.0;
  }
  for (const Vector3d& v : manipulated_W.vertices_W) {
    if (std::abs(n.dot(v) - environment_W.offset_m) > tolerances.distance_m) {
      return 0.0;
    }
  }
  const Vector3d t1 = n.unitOrthogonal();
  const Vector3d t2 = n.cross(t1);
  const Vector3d& origin = environment_W.vertices_W.front();
  const Polygon2 m = project(manipulated_W.vertices_W, origin, t1, t2);
  const Polygon2 e = project(environment_W.vertices_W, origin, t1, t2);
  if (!bounds2(m).intersects(bounds2(e))) {
    return 0.0;
  }
  const auto tm = triangulate(m);
  const auto te = triangulate(e);
  double area = 0.0;
  for (const auto& a : tm) {
    const Polygon2 subject{a[0], a[1], a[2]};
    for (const auto& b : te) {
      const Polygon2 piece = clip_convex(subject, b);
      if (piece.size() >= 3) {
        area += std::abs(signed_area(piece));
      }
    }
  }
  return area;
}

std::vector<relation_classifier::ContactPair> find_face_contacts(
    const ObjectModel& model, const Pose& X_WO, std::span<const PlacedModel> environment,
    const ContactTolerances& tolerances) {
  std::vector<relation_classifier::ContactPair> contacts;
  Eigen::AlignedBox3d bounds = model.shape.bounds_in_world(X_WO);
  bounds.min().array() -= tolerances.distance_m;
  bounds.max().array() += tolerances.distance_m;
  std::vector<FacePolygon> faces;
  for (const PlacedModel& object : environment) {
    if (object.model == nullptr ||
        !object.model->shape.bounds_in_world(object.X_WO).intersects(bounds)) {
      continue;
    }
    if (faces.empty()) {
      faces = model.shape.faces_in_world(X_WO);
    }
    const std::vector<FacePolygon> env_faces = object.model->shape.faces_in_world(object.X_WO);
    for (std::size_t ef = 0; ef < env_faces.size(); ++ef) {
      for (std::size_t mf = 0; mf < faces.size(); ++mf) {
        const double area = face_contact_area(faces[mf], env_faces[ef], tolerances);
        if (area >= tolerances.min_area_m2 && area > 0.0) {
          relation_classifier::ContactPair pair;
          pair.manipulated_face = static_cast<int>(mf);
          pair.environment_instance_id = object.instance_id;
          pair.environment_face = static_cast<int>(ef);
          pair.normal_W = env_faces[ef].normal_W;
          pair.overlap_area_m2 = area;
          contacts.push_back(std::move(pair));
        }
      }
    }
  }
  return contacts;
}

double slide_distance(const FacePolygon& manipulated_W, const FacePolygon& environment_W,
                      const Vector3d& u) {
  double env_max = -std::numeric_limits<double>::infinity();
  for (const Vector3d& w : environment_W.vertices_W) {
    env_max = std::max(env_max, u.dot(w));
  }
  double manip_min = std::numeric_limits<double>::infinity();
  for (const Vector3d& v : manipulated_W.vertices_W) {
    manip_min = std::min(manip_min, u.dot(v));
  }
  return env_max - manip_min;
}

}  // namespace apo::planner

#include "apo/common/polyhedron.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace apo {
namespace {

std::string number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

std::string edge_name(int a, int b) { return std::to_string(a) + "->" + std::to_string(b); }

// Newell's method: twice the area vector of a (possibly non-convex) planar polygon. Centring on
// the first vertex keeps the cross products small.
Eigen::Vector3d area_vector2(const std::vector<Eigen::Vector3d>& v, const std::vector<int>& loop) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const Eigen::Vector3d& origin = v[loop[0]];
  for (std::size_t i = 1; i + 1 < loop.size(); ++i) {
    sum += (v[loop[i]] - origin).cross(v[loop[i + 1]] - origin);
  }
  return sum;
}

Eigen::Vector3d loop_mean(const std::vector<Eigen::Vector3d>& v, const std::vector<int>& loop) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const int i : loop) {
    sum += v[i];
  }
  return sum / static_cast<double>(loop.size());
}

// An orthonormal basis (e1, e2) of the plane with normal n such that (e1, e2, n) is
// right-handed: counter-clockwise in (e1, e2) is counter-clockwise seen from the side n points
// to.
std::pair<Eigen::Vector3d, Eigen::Vector3d> plane_basis(const Eigen::Vector3d& n) {
  Eigen::Index axis = 0;
  n.cwiseAbs().minCoeff(&axis);
  const Eigen::Vector3d e1 = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
  return {e1, n.cross(e1)};
}

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// True if segments ab and cd cross or come within tol of each other.
bool segments_touch(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const Eigen::Vector2d& d, double tol) {
  const double o1 = cross2(a, b, c);
  const double o2 = cross2(a, b, d);
  const double o3 = cross2(c, d, a);
  const double o4 = cross2(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
    return true;
  }
  return point_segment_distance(c, a, b) <= tol || point_segment_distance(d, a, b) <= tol ||
         point_segment_distance(a, c, d) <= tol || point_segment_distance(b, c, d) <= tol;
}

// The first problem that keeps the 2-D polygon `p` from being simple, or "".
std::string simple_polygon_problem(const std::vector<Eigen::Vector2d>& p, double tol) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    // Two consecutive edges folding back onto each other.
    const Eigen::Vector2d& a = p[i];
    const Eigen::Vector2d& b = p[(i + 1) % n];
    const Eigen::Vector2d& c = p[(i + 2) % n];
    if ((b - a).dot(c - b) < 0 && std::abs(cross2(a, b, c)) <= tol * (c - a).norm()) {
      return "edges " + std::to_string(i) + " and " + std::to_string((i + 1) % n) +
             " fold back onto each other";
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) {
        continue;  // adjacent through the closing edge
      }
      if (segments_touch(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n], tol)) {
        return "edges " + std::to_string(i) + " and " + std::to_string(j) + " cross or touch";
      }
    }
  }
  return "";
}

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee), positive
// when the triangle is counter-clockwise seen from the origin's far side.
double solid_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = a.norm();
  const double lb = b.norm();
  const double lc = c.norm();
  const double numerator = a.dot(b.cross(c));
  const double denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(numerator, denominator);
}

// Andrew's monotone chain over the points `ids` projected to 2-D; corners only (points within
// tol of a hull edge are dropped), counter-clockwise.
std::vector<int> hull_2d(const std::vector<Eigen::Vector2d>& p, std::vector<int> ids, double tol) {
  std::sort(ids.begin(), ids.end(), [&](int a, int b) {
    return p[a].x() < p[b].x() || (p[a].x() == p[b].x() && p[a].y() < p[b].y());
  });
  if (ids.size() < 3) {
    return ids;
  }
  // Pops the middle point of (o, a, b) unless it is strictly left of o->b by more than tol.
  const auto keeps_left_turn = [&](int o, int a, int b) {
    const double base = (p[b] - p[o]).norm();
    return base > 0.0 && cross2(p[o], p[a], p[b]) > tol * base;
  };
  std::vector<int> hull(2 * ids.size());
  std::size_t k = 0;
  for (const int id : ids) {
    while (k >= 2 && !keeps_left_turn(hull[k - 2], hull[k - 1], id)) {
      --k;
    }
    hull[k++] = id;
  }
  const std::size_t lower = k + 1;
  for (auto it = ids.rbegin() + 1; it != ids.rend(); ++it) {
    while (k >= lower && !keeps_left_turn(hull[k - 2], hull[k - 1], *it)) {
      --k;
    }
    hull[k++] = *it;
  }
  hull.resize(k - 1);
  return hull;
}

}  // namespace

void Polyhedron::update_face_planes() {
  const int n = static_cast<int>(vertices_O.size());
  for (Face& face : faces) {
    const bool indices_ok =
        face.loop.size() >= 3 &&
        std::all_of(face.loop.begin(), face.loop.end(), [n](int i) { return i >= 0 && i < n; });
    const Eigen::Vector3d area2 =
        indices_ok ? area_vector2(vertices_O, face.loop) : Eigen::Vector3d::Zero();
    if (area2.norm() == 0.0) {
      face.normal_O.setZero();
      face.offset_m = 0.0;
      continue;
    }
    face.normal_O = area2.normalized();
    face.offset_m = face.normal_O.dot(loop_mean(vertices_O, face.loop));
  }
}

std::vector<std::string> Polyhedron::validate(double tolerance_m) const {
  std::vector<std::string> problems;
  const int n = static_cast<int>(vertices_O.size());
  const double tol = tolerance_m;

  // Structure: everything below indexes vertices through the loops.
  if (n < 4) {
    problems.push_back("the polyhedron has " + std::to_string(n) +
                       " vertices; a polyhedron needs at least 4");
  }
  if (faces.size() < 4) {
    problems.push_back("the polyhedron has " + std::to_string(faces.size()) +
                       " faces; a closed polyhedron needs at least 4");
  }
  for (int i = 0; i < n; ++i) {
    if (!vertices_O[i].allFinite()) {
      problems.push_back("vertex " + std::to_string(i) + " is not finite");
    }
  }
  std::set<std::string> names;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const Face& face = faces[f];
    if (!face.name.empty() && !names.insert(face.name).second) {
      problems.push_back(face_label(f) + ": another face has the same name");
    }
    if (face.loop.size() < 3) {
      problems.push_back(face_label(f) + " has " + std::to_string(face.loop.size()) +
                         " vertices; a face needs at least 3");
    }
    std::set<int> seen;
    for (std::size_t k = 0; k < face.loop.size(); ++k) {
      const int i = face.loop[k];
      if (i < 0 || i >= n) {
        problems.push_back(face_label(f) + ": loop[" + std::to_string(k) +
                           "] = " + std::to_string(i) + " is out of range (" + std::to_string(n) +
                           " vertices)");
      } else if (!seen.insert(i).second) {
        problems.push_back(face_label(f) + ": vertex " + std::to_string(i) +
                           " appears twice in the loop");
      }
    }
  }
  if (!problems.empty()) {
    return problems;
  }

  // Vertices.
  std::vector<bool> used(n, false);
  for (const Face& face : faces) {
    for (const int i : face.loop) {
      used[i] = true;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!used[i]) {
      problems.push_back("vertex " + std::to_string(i) + " is not used by any face");
    }
    for (int j = i + 1; j < n; ++j) {
      if ((vertices_O[i] - vertices_O[j]).norm() <= tol) {
        problems.push_back("vertices " + std::to_string(i) + " and " + std::to_string(j) +
                           " coincide");
      }
    }
  }

  // Faces: non-degenerate, planar, simple, plane as stored.
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const Face& face = faces[f];
    const std::size_t m = face.loop.size();
    bool degenerate = false;
    for (std::size_t k = 0; k < m; ++k) {
      const int a = face.loop[k];
      const int b = face.loop[(k + 1) % m];
      const double length = (vertices_O[b] - vertices_O[a]).norm();
      if (length <= tol) {
        problems.push_back(face_label(f) + " is degenerate: edge " + edge_name(a, b) +
                           " has length " + number(length) + " m");
        degenerate = true;
      }
    }
    const double area = 0.5 * area_vector2(vertices_O, face.loop).norm();
    if (area <= tol * tol) {
      problems.push_back(face_label(f) + " is degenerate: its area is " + number(area) + " m^2");
      degenerate = true;
    }
    if (degenerate) {
      continue;
    }
    const Eigen::Vector3d normal = area_vector2(vertices_O, face.loop).normalized();
    const double offset = normal.dot(loop_mean(vertices_O, face.loop));
    double worst = 0.0;
    int worst_vertex = face.loop[0];
    for (const int i : face.loop) {
      const double distance = std::abs(normal.dot(vertices_O[i]) - offset);
      if (distance > worst) {
        worst = distance;
        worst_vertex = i;
      }
    }
    if (worst > tol) {
      problems.push_back(face_label(f) + " is not planar: vertex " + std::to_string(worst_vertex) +
                         " is " + number(worst) + " m from the face's plane (tolerance " +
                         number(tol) + " m)");
      continue;
    }
    const auto [e1, e2] = plane_basis(normal);
    std::vector<Eigen::Vector2d> polygon;
    for (const int i : face.loop) {
      polygon.emplace_back(e1.dot(vertices_O[i]), e2.dot(vertices_O[i]));
    }
    const std::string simple = simple_polygon_problem(polygon, tol);
    if (!simple.empty()) {
      problems.push_back(face_label(f) + " is not a simple polygon: " + simple);
    }
    if ((face.normal_O - normal).norm() > 1e-9 || std::abs(face.offset_m - offset) > tol) {
      problems.push_back(face_label(f) +
                         ": stored normal_O/offset_m do not match its loop (call "
                         "update_face_planes())");
    }
  }

  // Topology: closed, consistently oriented.
  std::map<std::pair<int, int>, std::vector<int>> directed;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const auto& loop = faces[f].loop;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      directed[{loop[k], loop[(k + 1) % loop.size()]}].push_back(f);
    }
  }
  // A reversed face runs (almost) all its edges the same way as its neighbours do; name it
  // rather than each of its edges.
  std::vector<int> conflicts(faces.size(), 0);
  for (const auto& [edge, users] : directed) {
    if (users.size() > 1) {
      for (const int f : users) {
        ++conflicts[f];
      }
    }
  }
  std::vector<bool> reversed(faces.size(), false);
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    if (2 * conflicts[f] > static_cast<int>(faces[f].loop.size())) {
      reversed[f] = true;
      std::string example;
      for (const auto& [edge, users] : directed) {
        if (users.size() > 1 && std::find(users.begin(), users.end(), f) != users.end()) {
          const int other = users[0] == f ? users[1] : users[0];
          example = "edge " + edge_name(edge.first, edge.second) + " also in " + face_label(other);
          break;
        }
      }
      problems.push_back(face_label(f) + " is reversed: " + std::to_string(conflicts[f]) + " of " +
                         std::to_string(faces[f].loop.size()) +
                         " of its edges run the same way as in a neighbouring face (" + example +
                         "); its loop must be counter-clockwise seen from outside");
    }
  }
  bool topology_ok = true;
  for (const auto& [edge, users] : directed) {
    const auto [a, b] = edge;
    if (users.size() > 1) {
      topology_ok = false;
      const bool explained =
          std::any_of(users.begin(), users.end(), [&](int f) { return reversed[f]; });
      if (!explained) {
        problems.push_back("edge " + edge_name(a, b) + " is used in the same direction by " +
                           face_label(users[0]) + " and " + face_label(users[1]) +
                           ": one of them is oriented the wrong way");
      }
      continue;
    }
    const int f = users[0];
    const auto opposite = directed.find({b, a});
    if (opposite == directed.end()) {
      topology_ok = false;
      // An unpaired edge of a reversed face is a symptom of that face, already named.
      if (!reversed[f]) {
        problems.push_back(face_label(f) + ": edge " + edge_name(a, b) + " has no opposite edge " +
                           edge_name(b, a) + " in another face; the surface is open there");
      }
      continue;
    }
    if (opposite->second.size() == 1 && opposite->second[0] == f) {
      topology_ok = false;
      problems.push_back(face_label(f) + " uses edge " + std::to_string(a) + "-" +
                         std::to_string(b) + " in both directions");
    }
  }
  for (const auto& [edge, users] : directed) {
    if (edge.first < edge.second) {
      const auto opposite = directed.find({edge.second, edge.first});
      if (opposite != directed.end() && users.size() + opposite->second.size() > 2) {
        topology_ok = false;
        problems.push_back("edge " + std::to_string(edge.first) + "-" +
                           std::to_string(edge.second) + " is shared by " +
                           std::to_string(users.size() + opposite->second.size()) +
                           " faces; at most 2 may meet at an edge");
      }
    }
  }

  if (topology_ok && problems.empty()) {
    const double v = volume();
    if (v < 0.0) {
      problems.push_back("the polyhedron is inside out: its signed volume is " + number(v) +
                         " m^3 (every face loop must be counter-clockwise seen from outside)");
    } else if (v <= tol * tol * tol) {
      problems.push_back("the polyhedron encloses no volume (" + number(v) + " m^3)");
    }
  }
  return problems;
}

double Polyhedron::volume() const {
  double six_volume = 0.0;
  const Eigen::Vector3d r = vertices_O.empty() ? Eigen::Vector3d::Zero() : vertices_O[0];
  for (const Face& face : faces) {
    for (std::size_t i = 1; i + 1 < face.loop.size(); ++i) {
      const Eigen::Vector3d a = vertices_O[face.loop[0]] - r;
      const Eigen::Vector3d b = vertices_O[face.loop[i]] - r;
      const Eigen::Vector3d c = vertices_O[face.loop[i + 1]] - r;
      six_volume += a.dot(b.cross(c));
    }
  }
  return six_volume / 6.0;
}

Eigen::Vector3d Polyhedron::centroid() const {
  // Signed tetrahedra (r, a, b, c) over a fan of each face; a non-convex face's fan has
  // negative triangles that cancel correctly.
  double six_volume = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  Eigen::Vector3d r = vertices_O.empty() ? Eigen::Vector3d::Zero() : vertices_O[0];
  for (const Face& face : faces) {
    for (std::size_t i = 1; i + 1 < face.loop.size(); ++i) {
      const Eigen::Vector3d a = vertices_O[face.loop[0]] - r;
      const Eigen::Vector3d b = vertices_O[face.loop[i]] - r;
      const Eigen::Vector3d c = vertices_O[face.loop[i + 1]] - r;
      const double v6 = a.dot(b.cross(c));
      six_volume += v6;
      moment += v6 * (a + b + c) / 4.0;
    }
  }
  if (six_volume == 0.0) {
    return r;
  }
  return r + moment / six_volume;
}

Eigen::AlignedBox3d Polyhedron::bounds() const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : vertices_O) {
    box.extend(v);
  }
  return box;
}

Eigen::AlignedBox3d Polyhedron::bounds_in_world(const Pose& X_WO) const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : vertices_O) {
    box.extend(X_WO * v);
  }
  return box;
}

std::vector<Edge> Polyhedron::edges() const {
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const auto& loop = faces[f].loop;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      directed.emplace(std::make_pair(loop[k], loop[(k + 1) % loop.size()]), f);
    }
  }
  std::map<std::pair<int, int>, Edge> unique;
  for (const auto& [edge, face] : directed) {
    const auto key = std::minmax(edge.first, edge.second);
    if (unique.count(key) > 0) {
      continue;
    }
    Edge e;
    const auto opposite = directed.find({edge.second, edge.first});
    // Prefer the face that runs low -> high as faces[0], for a stable order.
    if (edge.first > edge.second && opposite != directed.end()) {
      e.vertices = {edge.second, edge.first};
      e.faces = {opposite->second, face};
    } else {
      e.vertices = {edge.first, edge.second};
      e.faces = {face, opposite == directed.end() ? -1 : opposite->second};
    }
    unique.emplace(key, e);
  }
  std::vector<Edge> result;
  result.reserve(unique.size());
  for (const auto& [key, e] : unique) {
    result.push_back(e);
  }
  return result;
}

double Polyhedron::face_area(int face) const {
  return 0.5 * area_vector2(vertices_O, faces.at(face).loop).norm();
}

FacePolygon Polyhedron::face_in_world(int face, const Pose& X_WO) const {
  const Face& f = faces.at(face);
  FacePolygon polygon;
  polygon.vertices_W.reserve(f.loop.size());
  for (const int i : f.loop) {
    polygon.vertices_W.push_back(X_WO * vertices_O[i]);
  }
  polygon.normal_W = X_WO.linear() * f.normal_O;
  polygon.offset_m = f.offset_m + polygon.normal_W.dot(X_WO.translation());
  return polygon;
}

std::vector<FacePolygon> Polyhedron::faces_in_world(const Pose& X_WO) const {
  std::vector<FacePolygon> result;
  result.reserve(faces.size());
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    result.push_back(face_in_world(f, X_WO));
  }
  return result;
}

double Polyhedron::winding_number(const Eigen::Vector3d& p_O) const {
  double total = 0.0;
  for (const Face& face : faces) {
    const Eigen::Vector3d a = vertices_O[face.loop[0]] - p_O;
    for (std::size_t i = 1; i + 1 < face.loop.size(); ++i) {
      total += solid_angle(a, vertices_O[face.loop[i]] - p_O, vertices_O[face.loop[i + 1]] - p_O);
    }
  }
  return total / (4.0 * std::numbers::pi);
}

bool Polyhedron::contains(const Eigen::Vector3d& p_O) const { return winding_number(p_O) > 0.5; }

int Polyhedron::find_face(std::string_view name) const {
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    if (faces[f].name == name) {
      return f;
    }
  }
  return -1;
}

std::string Polyhedron::face_label(int face) const {
  const std::string index = "faces[" + std::to_string(face) + "]";
  if (face < 0 || face >= static_cast<int>(faces.size()) || faces[face].name.empty()) {
    return "face " + index;
  }
  return "face '" + faces[face].name + "' (" + index + ")";
}

Polyhedron make_box(const Eigen::Vector3d& min_O, const Eigen::Vector3d& max_O) {
  if (!(min_O.array() < max_O.array()).all()) {
    throw std::invalid_argument("make_box: min_O must be below max_O in every coordinate");
  }
  Polyhedron box;
  for (int i = 0; i < 8; ++i) {
    box.vertices_O.emplace_back((i & 1) ? max_O.x() : min_O.x(), (i & 2) ? max_O.y() : min_O.y(),
                                (i & 4) ? max_O.z() : min_O.z());
  }
  box.faces = {
      {{0, 4, 6, 2}, {}, 0.0, "-x"},     {{1, 3, 7, 5}, {}, 0.0, "+x"},
      {{0, 1, 5, 4}, {}, 0.0, "-y"},     {{2, 6, 7, 3}, {}, 0.0, "+y"},
      {{0, 2, 3, 1}, {}, 0.0, "bottom"}, {{4, 5, 7, 6}, {}, 0.0, "top"},
  };
  box.update_face_planes();
  return box;
}

ConvexPart make_box_part(std::string name, const Eigen::Vector3d& min_O,
                         const Eigen::Vector3d& max_O) {
  return {std::move(name), make_box(min_O, max_O).vertices_O};
}

ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points, double tolerance_m) {
  ConvexHull hull;
  const int n = static_cast<int>(points.size());
  if (n < 4) {
    return hull;
  }
  const double tol = tolerance_m;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    center += p;
  }
  center /= n;

  // A point repeating an earlier one is never a corner (the earlier one is).
  std::vector<bool> repeated(n, false);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < i && !repeated[i]; ++j) {
      repeated[i] = (points[i] - points[j]).norm() <= tol;
    }
  }

  // Every supporting plane through three points is a facet plane; keep one per plane.
  std::vector<std::pair<Eigen::Vector3d, double>> planes;
  const auto on_known_plane = [&](const Eigen::Vector3d& normal, int i, int j, int k) {
    return std::any_of(planes.begin(), planes.end(), [&](const auto& plane) {
      return plane.first.dot(normal) > 0.0 &&
             std::abs(plane.first.dot(points[i]) - plane.second) <= tol &&
             std::abs(plane.first.dot(points[j]) - plane.second) <= tol &&
             std::abs(plane.first.dot(points[k]) - plane.second) <= tol;
    });
  };
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        const Eigen::Vector3d u = points[j] - points[i];
        const Eigen::Vector3d w = points[k] - points[i];
        const Eigen::Vector3d cross = u.cross(w);
        // Skip (nearly) collinear triples: k within tol of the line through i and j.
        if (u.norm() <= tol || cross.norm() <= tol * u.norm()) {
          continue;
        }
        Eigen::Vector3d normal = cross.normalized();
        double offset = normal.dot(points[i]);
        double lowest = 0.0;
        double highest = 0.0;
        for (const Eigen::Vector3d& p : points) {
          const double d = normal.dot(p) - offset;
          lowest = std::min(lowest, d);
          highest = std::max(highest, d);
        }
        for (const double sign : {1.0, -1.0}) {
          const bool supporting = sign > 0 ? highest <= tol : lowest >= -tol;
          if (supporting && !on_known_plane(sign * normal, i, j, k)) {
            planes.emplace_back(sign * normal, sign * offset);
          }
        }
      }
    }
  }

  std::set<int> extreme;
  for (const auto& [normal, offset] : planes) {
    std::vector<int> on_plane;
    for (int i = 0; i < n; ++i) {
      if (!repeated[i] && std::abs(normal.dot(points[i]) - offset) <= tol) {
        on_plane.push_back(i);
      }
    }
    const auto [e1, e2] = plane_basis(normal);
    std::vector<Eigen::Vector2d> projected(n);
    for (int i = 0; i < n; ++i) {
      projected[i] = {e1.dot(points[i]), e2.dot(points[i])};
    }
    HullFacet facet;
    facet.loop = hull_2d(projected, on_plane, tol);
    if (facet.loop.size() < 3) {
      continue;  // a plane touching the hull only along an edge or at a point
    }
    facet.normal = normal;
    facet.offset_m = offset;
    double area2 = 0.0;
    for (std::size_t k = 0; k < facet.loop.size(); ++k) {
      const Eigen::Vector2d& a = projected[facet.loop[k]];
      const Eigen::Vector2d& b = projected[facet.loop[(k + 1) % facet.loop.size()]];
      area2 += a.x() * b.y() - a.y() * b.x();
    }
    hull.volume_m3 += 0.5 * area2 * (offset - normal.dot(center)) / 3.0;
    extreme.insert(facet.loop.begin(), facet.loop.end());
    hull.facets.push_back(std::move(facet));
  }
  hull.extreme_points.assign(extreme.begin(), extreme.end());
  return hull;
}

std::vector<std::string> validate_convex_parts(const Polyhedron& shape,
                                               const std::vector<ConvexPart>& parts,
                                               double tolerance_m) {
  std::vector<std::string> problems;
  if (parts.empty()) {
    return problems;
  }
  double total_volume = 0.0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const ConvexPart& part = parts[k];
    const std::string label =
        "convex part '" + part.name + "' (convex_parts[" + std::to_string(k) + "])";
    const int n = static_cast<int>(part.vertices_O.size());
    if (n < 4) {
      problems.push_back(label + " has " + std::to_string(n) + " points; it needs at least 4");
      continue;
    }
    if (!std::all_of(part.vertices_O.begin(), part.vertices_O.end(),
                     [](const Eigen::Vector3d& p) { return p.allFinite(); })) {
      problems.push_back(label + " has a non-finite point");
      continue;
    }
    const ConvexHull hull = convex_hull(part.vertices_O, tolerance_m);
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : part.vertices_O) {
      box.extend(p);
    }
    const double diagonal = box.diagonal().norm();
    if (hull.volume_m3 <= tolerance_m * diagonal * diagonal) {
      problems.push_back(label + " is flat: its convex hull has volume " + number(hull.volume_m3) +
                         " m^3");
      continue;
    }
    total_volume += hull.volume_m3;
    for (int i = 0; i < n; ++i) {
      if (!std::binary_search(hull.extreme_points.begin(), hull.extreme_points.end(), i)) {
        problems.push_back(label + ": point " + std::to_string(i) +
                           " is not a corner of the part's convex hull (it lies inside it, on "
                           "a facet or an edge, or repeats another point)");
      }
    }
    // Test points moved slightly towards the part's centre, so a corner on the shape's surface
    // is tested just inside it, where the winding number is well defined.
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : part.vertices_O) {
      center += p;
    }
    center /= n;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p = center + (1.0 - 1e-3) * (part.vertices_O[i] - center);
      if (!shape.contains(p)) {
        problems.push_back(label + ": point " + std::to_string(i) + " lies outside the shape");
      }
    }
  }
  const double shape_volume = shape.volume();
  if (problems.empty() && std::abs(total_volume - shape_volume) > 1e-6 * std::abs(shape_volume)) {
    problems.push_back("the convex parts' volumes add up to " + number(total_volume) +
                       " m^3 but the shape's volume is " + number(shape_volume) +
                       " m^3: the parts overlap or leave gaps");
  }
  return problems;
}

}  // namespace apo

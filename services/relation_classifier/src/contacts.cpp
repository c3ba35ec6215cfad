#include "apo/relation_classifier/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "apo/relation_classifier/polygon.hpp"
#include "face_pair.hpp"

namespace apo::relation_classifier {
namespace detail {

PlaneFrame plane_frame(const FacePolygon& face) {
  PlaneFrame frame;
  frame.normal = face.normal_W;
  frame.origin = face.vertices_W.front();
  // The first edge that is not degenerate gives u.
  Eigen::Vector3d u = face.normal_W.unitOrthogonal();
  for (std::size_t i = 1; i < face.vertices_W.size(); ++i) {
    Eigen::Vector3d edge = face.vertices_W[i] - face.vertices_W.front();
    edge -= edge.dot(face.normal_W) * face.normal_W;
    if (edge.norm() > 1e-9) {
      u = edge.normalized();
      break;
    }
  }
  frame.u = u;
  frame.v = face.normal_W.cross(u).normalized();
  return frame;
}

void project_triangles(const FacePolygon& face, const std::vector<std::array<int, 3>>& triangles,
                       const PlaneFrame& frame, std::vector<Triangle2>& out) {
  out.clear();
  for (const auto& t : triangles) {
    Triangle2 p;
    for (std::size_t k = 0; k < 3; ++k) {
      p[k] = frame.project(face.vertices_W[static_cast<std::size_t>(t[k])]);
    }
    const double area = signed_area(p);
    if (area < 0.0) {
      std::swap(p[1], p[2]);
    }
    if (area != 0.0) {
      out.push_back(p);
    }
  }
}

bool bounds_overlap(const Triangle2& a, const Triangle2& b) {
  const auto lo = [](const Triangle2& t) { return t[0].cwiseMin(t[1]).cwiseMin(t[2]); };
  const auto hi = [](const Triangle2& t) { return t[0].cwiseMax(t[1]).cwiseMax(t[2]); };
  return (lo(a).array() <= hi(b).array()).all() && (lo(b).array() <= hi(a).array()).all();
}

}  // namespace detail

namespace {

using detail::PlaneFrame;
using detail::Triangle2;
using Eigen::AlignedBox3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

AlignedBox3d face_box(const FacePolygon& face) {
  AlignedBox3d box;
  for (const Vector3d& p : face.vertices_W) {
    box.extend(p);
  }
  return box;
}

AlignedBox3d inflated(AlignedBox3d box, double margin) {
  box.min().array() -= margin;
  box.max().array() += margin;
  return box;
}

// The manipulated object's faces placed in the world, with their bounds.
struct PlacedFaces {
  std::vector<FacePolygon> faces;
  std::vector<AlignedBox3d> boxes;
  AlignedBox3d box;
};

PlacedFaces place(const ContactShape& shape, const Pose& X_WO) {
  PlacedFaces placed;
  placed.faces = shape.shape().faces_in_world(X_WO);
  placed.boxes.reserve(placed.faces.size());
  for (const FacePolygon& f : placed.faces) {
    placed.boxes.push_back(face_box(f));
    placed.box.extend(placed.boxes.back());
  }
  return placed;
}

// Scratch buffers reused across face pairs.
struct Scratch {
  std::vector<Triangle2> manipulated;
  std::vector<Triangle2> environment;
  Polygon2 piece;
};

// The contact area of manipulated face m with environment face e, or 0 when they are not in
// contact: opposite normals, the manipulated face within the distance tolerance of e's plane over
// the whole overlap, and an overlap above the minimum area.
double contact_area(const FacePolygon& m, const std::vector<std::array<int, 3>>& m_triangles,
                    const FacePolygon& e, const std::vector<std::array<int, 3>>& e_triangles,
                    const ContactParams& params, double opposite_cosine, Scratch& scratch) {
  const double facing = m.normal_W.dot(e.normal_W);
  if (facing > -opposite_cosine) {
    return 0.0;
  }
  const double tolerance = params.distance_tolerance_m;
  double lowest = std::numeric_limits<double>::infinity();
  double highest = -lowest;
  for (const Vector3d& p : m.vertices_W) {
    const double s = e.normal_W.dot(p) - e.offset_m;
    lowest = std::min(lowest, s);
    highest = std::max(highest, s);
  }
  if (lowest > tolerance || highest < -tolerance) {
    return 0.0;
  }
  const PlaneFrame frame = detail::plane_frame(e);
  detail::project_triangles(m, m_triangles, frame, scratch.manipulated);
  detail::project_triangles(e, e_triangles, frame, scratch.environment);
  // Height of m's plane above e's plane along e's normal, at a point of e's plane.
  const auto gap = [&](const Vector2d& p) {
    return (m.offset_m - m.normal_W.dot(frame.lift(p))) / facing;
  };
  double area = 0.0;
  double worst_gap = 0.0;
  for (const Triangle2& a : scratch.manipulated) {
    for (const Triangle2& b : scratch.environment) {
      if (!detail::bounds_overlap(a, b)) {
        continue;
      }
      clip_convex(a, b, scratch.piece);
      if (scratch.piece.size() < 3) {
        continue;
      }
      const double piece_area = signed_area(scratch.piece);
      if (piece_area <= 0.0) {
        continue;
      }
      area += piece_area;
      for (const Vector2d& p : scratch.piece) {
        worst_gap = std::max(worst_gap, std::abs(gap(p)));
      }
    }
  }
  if (area <= params.min_overlap_area_m2 || worst_gap > tolerance) {
    return 0.0;
  }
  return area;
}

void check_params(const ContactParams& params) {
  if (!(params.distance_tolerance_m > 0.0) || !(params.angle_tolerance_rad > 0.0) ||
      !(params.angle_tolerance_rad < 0.5) || !(params.min_overlap_area_m2 >= 0.0)) {
    throw std::invalid_argument(
        "contact params: need distance_tolerance_m > 0, 0 < angle_tolerance_rad < 0.5 and "
        "min_overlap_area_m2 >= 0");
  }
}

// Appends the contacts of the manipulated faces with environment object `index`.
void contacts_with(const ContactShape& manipulated, const PlacedFaces& placed,
                   const Environment& environment, std::size_t index, const ContactParams& params,
                   bool cull_faces, Scratch& scratch, std::vector<ContactPair>& out) {
  const EnvironmentObject& object = environment.object(index);
  const double opposite_cosine = std::cos(params.angle_tolerance_rad);
  const double tolerance = params.distance_tolerance_m;
  const int n_env_faces = static_cast<int>(object.shape->shape().faces.size());
  for (std::size_t mi = 0; mi < placed.faces.size(); ++mi) {
    const int m = static_cast<int>(mi);
    const AlignedBox3d m_box = inflated(placed.boxes[mi], tolerance);
    for (int e = 0; e < n_env_faces; ++e) {
      if (cull_faces && !m_box.intersects(environment.face_bounds(index, e))) {
        continue;
      }
      const double area =
          contact_area(placed.faces[mi], manipulated.triangles(m), environment.face(index, e),
                       object.shape->triangles(e), params, opposite_cosine, scratch);
      if (area > 0.0) {
        out.push_back({.manipulated_face = m,
                       .environment_instance_id = object.instance_id,
                       .environment_face = e,
                       .normal_W = environment.face(index, e).normal_W,
                       .overlap_area_m2 = area});
      }
    }
  }
}

std::string format_mm(double metres) {
  std::ostringstream s;
  s << std::setprecision(3) << metres * 1e3 << " mm";
  return s.str();
}

}  // namespace

double depth_inside(const Polyhedron& shape, const Vector3d& p_O, double at_least_m) {
  double depth = std::numeric_limits<double>::infinity();
  for (const Face& f : shape.faces) {
    depth = std::min(depth, std::abs(f.normal_O.dot(p_O) - f.offset_m));
  }
  // The winding number is the costly part: only for points that could be deep enough.
  if (depth <= at_least_m || !shape.bounds().contains(p_O) || !shape.contains(p_O)) {
    return 0.0;
  }
  return depth;
}

ContactShape::ContactShape(Polyhedron shape) : shape_(std::move(shape)) {
  triangles_.reserve(shape_.faces.size());
  for (const Face& face : shape_.faces) {
    const Vector3d n = face.normal_O.norm() > 0.5 ? Vector3d(face.normal_O) : Vector3d::UnitZ();
    const Vector3d u = n.unitOrthogonal();
    const Vector3d v = n.cross(u);
    Polygon2 loop;
    loop.reserve(face.loop.size());
    for (const int i : face.loop) {
      const Vector3d& p = shape_.vertices_O.at(static_cast<std::size_t>(i));
      loop.emplace_back(u.dot(p), v.dot(p));
    }
    triangles_.push_back(triangulate(loop));
  }
}

const std::vector<std::array<int, 3>>& ContactShape::triangles(int face) const {
  return triangles_.at(static_cast<std::size_t>(face));
}

ShapeLibrary::ShapeLibrary(ModelLibrary models) : models_(std::move(models)) {
  for (const std::string& id : models_.ids()) {
    shapes_.emplace(id, std::make_shared<const ContactShape>(models_.get(id).shape));
  }
}

std::shared_ptr<const ContactShape> ShapeLibrary::find(std::string_view model_id) const {
  const auto it = shapes_.find(model_id);
  return it == shapes_.end() ? nullptr : it->second;
}

Environment::Environment(std::vector<EnvironmentObject> objects) : objects_(std::move(objects)) {
  placed_.reserve(objects_.size());
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const EnvironmentObject& o = objects_[i];
    if (o.shape == nullptr) {
      throw std::invalid_argument("environment object '" + o.instance_id + "' has no shape");
    }
    if (!is_finite(o.X_WO)) {
      throw std::invalid_argument("environment object '" + o.instance_id +
                                  "' has a non-finite pose");
    }
    Placed p;
    p.faces_W = o.shape->shape().faces_in_world(o.X_WO);
    p.face_boxes_W.reserve(p.faces_W.size());
    for (const FacePolygon& f : p.faces_W) {
      p.face_boxes_W.push_back(face_box(f));
      p.box_W.extend(p.face_boxes_W.back());
    }
    placed_.push_back(std::move(p));
    index_.emplace(o.instance_id, static_cast<int>(i));
  }
  order_.resize(objects_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) {
    order_[i] = static_cast<int>(i);
  }
  if (!objects_.empty()) {
    tree_.reserve(2 * objects_.size());
    build(0, static_cast<int>(objects_.size()));
  }
}

int Environment::build(int first, int count) {
  constexpr int kLeafSize = 4;
  const int node = static_cast<int>(tree_.size());
  tree_.emplace_back();
  AlignedBox3d box;
  AlignedBox3d centres;
  for (int i = first; i < first + count; ++i) {
    const AlignedBox3d& b =
        placed_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])].box_W;
    box.extend(b);
    centres.extend(b.center());
  }
  tree_[static_cast<std::size_t>(node)].box = box;
  if (count <= kLeafSize) {
    tree_[static_cast<std::size_t>(node)].first = first;
    tree_[static_cast<std::size_t>(node)].count = count;
    return node;
  }
  Eigen::Index axis = 0;
  centres.sizes().maxCoeff(&axis);
  const int half = count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + first + half,
                   order_.begin() + first + count, [&](int a, int b) {
                     return placed_[static_cast<std::size_t>(a)].box_W.center()[axis] <
                            placed_[static_cast<std::size_t>(b)].box_W.center()[axis];
                   });
  const int left = build(first, half);
  const int right = build(first + half, count - half);
  tree_[static_cast<std::size_t>(node)].left = left;
  tree_[static_cast<std::size_t>(node)].right = right;
  return node;
}

int Environment::find(std::string_view instance_id) const {
  const auto it = index_.find(instance_id);
  return it == index_.end() ? -1 : it->second;
}

const FacePolygon& Environment::face(std::size_t index, int face) const {
  return placed_.at(index).faces_W.at(static_cast<std::size_t>(face));
}

const AlignedBox3d& Environment::face_bounds(std::size_t index, int face) const {
  return placed_.at(index).face_boxes_W.at(static_cast<std::size_t>(face));
}

void Environment::query(const AlignedBox3d& box, std::vector<int>& out) const {
  out.clear();
  if (tree_.empty() || box.isEmpty()) {
    return;
  }
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const TreeNode& node = tree_[static_cast<std::size_t>(stack[--top])];
    if (!node.box.intersects(box)) {
      continue;
    }
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const int object = order_[static_cast<std::size_t>(i)];
        if (placed_[static_cast<std::size_t>(object)].box_W.intersects(box)) {
          out.push_back(object);
        }
      }
      continue;
    }
    // The tree is balanced (median splits), so its depth stays far below the stack size.
    stack[top++] = node.right;
    stack[top++] = node.left;
  }
  std::sort(out.begin(), out.end());
}

std::vector<ContactPair> find_contacts(const ContactShape& manipulated, const Pose& X_WO,
                                       const Environment& environment,
                                       const ContactParams& params) {
  check_params(params);
  std::vector<ContactPair> contacts;
  const PlacedFaces placed = place(manipulated, X_WO);
  std::vector<int> near;
  environment.query(inflated(placed.box, params.distance_tolerance_m), near);
  Scratch scratch;
  for (const int index : near) {
    contacts_with(manipulated, placed, environment, static_cast<std::size_t>(index), params,
                  /*cull_faces=*/true, scratch, contacts);
  }
  return contacts;
}

std::vector<ContactPair> find_contacts_brute_force(const ContactShape& manipulated,
                                                   const Pose& X_WO, const Environment& environment,
                                                   const ContactParams& params) {
  check_params(params);
  std::vector<ContactPair> contacts;
  const PlacedFaces placed = place(manipulated, X_WO);
  Scratch scratch;
  for (std::size_t index = 0; index < environment.size(); ++index) {
    contacts_with(manipulated, placed, environment, index, params, /*cull_faces=*/false, scratch,
                  contacts);
  }
  return contacts;
}

std::optional<std::string> find_penetration(const ContactShape& manipulated, const Pose& X_WO,
                                            const Environment& environment, double tolerance_m) {
  const Polyhedron& shape = manipulated.shape();
  const AlignedBox3d box = shape.bounds_in_world(X_WO);
  std::vector<int> near;
  environment.query(box, near);
  double worst = tolerance_m;
  std::optional<std::string> result;
  const Pose X_OW = X_WO.inverse();
  for (const int index : near) {
    const EnvironmentObject& object = environment.object(static_cast<std::size_t>(index));
    const Polyhedron& other = object.shape->shape();
    const Pose X_EW = object.X_WO.inverse();
    for (std::size_t v = 0; v < shape.vertices_O.size(); ++v) {
      const Vector3d p_W = X_WO * shape.vertices_O[v];
      const double depth = depth_inside(other, X_EW * p_W, worst);
      if (depth > worst) {
        worst = depth;
        result = "penetrates '" + object.instance_id + "' by " + format_mm(depth) + " (vertex " +
                 std::to_string(v) + " of the manipulated object is inside it)";
      }
    }
    for (std::size_t v = 0; v < other.vertices_O.size(); ++v) {
      const Vector3d p_W = object.X_WO * other.vertices_O[v];
      if (!box.contains(p_W)) {
        continue;
      }
      const double depth = depth_inside(shape, X_OW * p_W, worst);
      if (depth > worst) {
        worst = depth;
        result = "penetrates '" + object.instance_id + "' by " + format_mm(depth) + " (vertex " +
                 std::to_string(v) + " of '" + object.instance_id +
                 "' is inside the manipulated object)";
      }
    }
  }
  return result;
}

double projected_overlap_area(const ContactShape& manipulated, const Pose& X_WO,
                              int manipulated_face, const Environment& environment,
                              std::size_t environment_index, int environment_face) {
  const FacePolygon m = manipulated.shape().face_in_world(manipulated_face, X_WO);
  const FacePolygon& e = environment.face(environment_index, environment_face);
  const PlaneFrame frame = detail::plane_frame(e);
  Scratch scratch;
  detail::project_triangles(m, manipulated.triangles(manipulated_face), frame, scratch.manipulated);
  detail::project_triangles(
      e, environment.object(environment_index).shape->triangles(environment_face), frame,
      scratch.environment);
  double area = 0.0;
  for (const Triangle2& a : scratch.manipulated) {
    for (const Triangle2& b : scratch.environment) {
      if (detail::bounds_overlap(a, b)) {
        area += convex_overlap_area(a, b);
      }
    }
  }
  return area;
}

}  // namespace apo::relation_classifier

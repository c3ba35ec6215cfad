#pragma once

/// Contacting face pairs (Sec. IV-C): a face of the manipulated object and a face of an
/// environmental object that lie in the same plane with opposite normals and overlap with
/// positive area. Environments of many objects are culled with a bounding-volume tree over the
/// objects' world boxes, so the cost grows with the objects near the manipulated one.

#include <array>
#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apo/common/model_library.hpp"
#include "apo/common/polyhedron.hpp"
#include "apo/common/pose.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

/// When two faces are in contact. Defaults: 1 mm, 2 deg, 1 mm^2.
struct ContactParams {
  /// The manipulated face must lie within this distance of the environment face's plane over
  /// their whole overlap [m].
  double distance_tolerance_m = 1e-3;
  /// The normals must be opposite within this angle [rad].
  double angle_tolerance_rad = 2.0 * 3.14159265358979323846 / 180.0;
  /// Overlaps of at most this area are touching along an edge or at a vertex, not contact [m^2].
  double min_overlap_area_m2 = 1e-6;
};

/// A polyhedron with what contact extraction needs precomputed: the triangulation of every face
/// (index triples into the face's loop), computed once per model and shared by its instances.
class ContactShape {
 public:
  /// Copies `shape`. Its face planes must be set (models from a ModelLibrary have them).
  explicit ContactShape(Polyhedron shape);

  const Polyhedron& shape() const { return shape_; }
  /// Triangles of face `face` as positions in its loop (0 .. loop.size() - 1).
  const std::vector<std::array<int, 3>>& triangles(int face) const;

 private:
  Polyhedron shape_;
  std::vector<std::vector<std::array<int, 3>>> triangles_;
};

/// The contact shapes of every model of a library, by model id.
class ShapeLibrary {
 public:
  ShapeLibrary() = default;
  explicit ShapeLibrary(ModelLibrary models);

  const ModelLibrary& models() const { return models_; }
  /// The shape of model `model_id`, or nullptr if unknown.
  std::shared_ptr<const ContactShape> find(std::string_view model_id) const;

 private:
  ModelLibrary models_;
  std::map<std::string, std::shared_ptr<const ContactShape>, std::less<>> shapes_;
};

/// One environmental object.
struct EnvironmentObject {
  std::string instance_id;
  std::shared_ptr<const ContactShape> shape;
  Pose X_WO = Pose::Identity();
};

/// The stationary objects around a manipulated one, with their faces placed in the world and a
/// bounding-volume tree over their world boxes. Immutable after construction.
class Environment {
 public:
  Environment() = default;
  /// @throws std::invalid_argument if an object has no shape or a non-finite pose.
  explicit Environment(std::vector<EnvironmentObject> objects);

  std::size_t size() const { return objects_.size(); }
  const EnvironmentObject& object(std::size_t index) const { return objects_.at(index); }
  /// Index of the object `instance_id`, or -1.
  int find(std::string_view instance_id) const;
  /// World bounds of object `index`.
  const Eigen::AlignedBox3d& bounds(std::size_t index) const { return placed_.at(index).box_W; }
  /// Face `face` of object `index` in the world.
  const FacePolygon& face(std::size_t index, int face) const;
  /// World bounds of that face.
  const Eigen::AlignedBox3d& face_bounds(std::size_t index, int face) const;

  /// Replaces `out` with the indices, ascending, of the objects whose world bounds intersect
  /// `box` (closed boxes: touching counts).
  void query(const Eigen::AlignedBox3d& box, std::vector<int>& out) const;

 private:
  struct Placed {
    Eigen::AlignedBox3d box_W;
    std::vector<FacePolygon> faces_W;
    std::vector<Eigen::AlignedBox3d> face_boxes_W;
  };
  struct TreeNode {
    Eigen::AlignedBox3d box;
    int left = -1;  // children, or -1 for a leaf
    int right = -1;
    int first = 0;  // leaf: range [first, first + count) of order_
    int count = 0;
  };
  int build(int first, int count);

  std::vector<EnvironmentObject> objects_;
  std::vector<Placed> placed_;
  std::map<std::string, int, std::less<>> index_;
  std::vector<TreeNode> tree_;
  std::vector<int> order_;
};

/// Every contacting face pair of `manipulated` placed at X_WO with the objects of `environment`,
/// ordered by environment object index, then manipulated face, then environment face. Each
/// pair's normal is the environment face's outward normal (pointing from the environment toward
/// the manipulated object); its area is the overlap of the two polygons in the common plane.
std::vector<ContactPair> find_contacts(const ContactShape& manipulated, const Pose& X_WO,
                                       const Environment& environment,
                                       const ContactParams& params = {});

/// As find_contacts, testing every face pair of every object (no culling): the reference for
/// tests and the baseline of the benchmark.
std::vector<ContactPair> find_contacts_brute_force(const ContactShape& manipulated,
                                                   const Pose& X_WO, const Environment& environment,
                                                   const ContactParams& params = {});

/// A description of the deepest interpenetration deeper than `tolerance_m` between the
/// manipulated object at X_WO and an environmental object, or nullopt: a vertex of either object
/// inside the other, with its depth measured to the nearest face plane (a lower bound of the
/// true depth). Edge-through-face crossings without a vertex inside are not detected.
std::optional<std::string> find_penetration(const ContactShape& manipulated, const Pose& X_WO,
                                            const Environment& environment, double tolerance_m);

/// The depth of point p_O (object frame) inside `shape` measured to its nearest face plane (a
/// lower bound of the true depth), or 0 when it lies outside or not deeper than `at_least_m`.
double depth_inside(const Polyhedron& shape, const Eigen::Vector3d& p_O, double at_least_m = 0.0);

/// Overlap [m^2] of manipulated face `manipulated_face` at X_WO, projected along the
/// environment face's normal onto its plane, with face `environment_face` of environment object
/// `environment_index`; the distance between the planes is not checked.
double projected_overlap_area(const ContactShape& manipulated, const Pose& X_WO,
                              int manipulated_face, const Environment& environment,
                              std::size_t environment_index, int environment_face);

}  // namespace apo::relation_classifier

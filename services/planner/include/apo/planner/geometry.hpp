#pragma once

/// Geometry the planner's demons need: the gripper as boxes, environmental objects as convex
/// bodies, separating-axis collision tests, and face contacts at a configuration (§IV-C).

#include <array>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apo/common/model_library.hpp"
#include "apo/common/polyhedron.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::planner {

/// A box in W: its frame B (centre and axes) and its half extents along B's axes [m].
struct OrientedBox {
  Pose X_WB = Pose::Identity();
  Eigen::Vector3d half_size_m = Eigen::Vector3d::Zero();
};

/// The gripper at X_WG opened to `opening_m` (workcell.hpp's Gripper): palm, then the finger on
/// G's -y side, then the finger on G's +y side.
std::array<OrientedBox, 3> gripper_boxes(const Gripper& gripper, double opening_m,
                                         const Pose& X_WG);

/// An object placed in the world: what the environment of a plan is made of.
struct PlacedModel {
  std::string instance_id;
  const ObjectModel* model = nullptr;  // not owned
  Pose X_WO = Pose::Identity();
};

/// A convex piece of an object placed in W, prepared for separating-axis tests.
struct ConvexBody {
  std::string instance_id;
  std::string part_name;
  std::vector<Eigen::Vector3d> vertices_W;
  /// Facet normals and edge directions of the hull, each direction once (up to sign).
  std::vector<Eigen::Vector3d> face_normals_W;
  std::vector<Eigen::Vector3d> edge_directions_W;
  Eigen::AlignedBox3d bounds_W;
};

/// The convex bodies of an object: one per convex part of its model, or the convex hull of its
/// whole shape when the model has no parts (conservative for non-convex shapes).
std::vector<ConvexBody> convex_bodies(const PlacedModel& object);

/// True if `box` grown by `margin_m` on every side and `body` overlap or touch (separating-axis
/// test over the box's axes, the body's facet normals and the cross products of their edges).
bool intersects(const OrientedBox& box, const ConvexBody& body, double margin_m = 0.0);

/// Tolerances of the face-contact test (§IV-C: "the same face equations ... opposite in
/// direction").
struct ContactTolerances {
  double distance_m = 1e-3;
  double angle_rad = 2.0 * 3.14159265358979323846 / 180.0;
  double min_area_m2 = 1e-6;
};

/// The area [m^2] where the faces `manipulated_W` and `environment_W` overlap if they lie in one
/// plane with opposite normals (every vertex of the manipulated face within distance_m of the
/// environment face's plane, normals opposite within angle_rad); 0 otherwise. Faces may be
/// non-convex.
double face_contact_area(const FacePolygon& manipulated_W, const FacePolygon& environment_W,
                         const ContactTolerances& tolerances = {});

/// Every face contact of `model` placed at X_WO with the objects of `environment` whose overlap is
/// at least min_area_m2, ordered by environment object, then environment face, then manipulated
/// face. Objects whose bounds are farther than distance_m are skipped (broadphase).
std::vector<relation_classifier::ContactPair> find_face_contacts(
    const ObjectModel& model, const Pose& X_WO, std::span<const PlacedModel> environment,
    const ContactTolerances& tolerances = {});

/// For a face `manipulated_W` moving along the unit direction `u` past the face `environment_W`
/// (both in one plane containing u): how far it can move before its extent along u has left the
/// environment face's extent, max(u . w) - min(u . v) over environment vertices w and manipulated
/// vertices v. Negative if it is already past.
double slide_distance(const FacePolygon& manipulated_W, const FacePolygon& environment_W,
                      const Eigen::Vector3d& u);

}  // namespace apo::planner

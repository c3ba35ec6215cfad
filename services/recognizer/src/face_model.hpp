#pragma once

// What the face-based fitter knows of a model (its planar face groups and its geometric edges)
// and of a region (its planar faces), shared by the face segmentation, the hypotheses and the ICP.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/recognizer/fitter.hpp"
#include "apo/recognizer/render.hpp"

namespace apo::recognizer::detail {

// Connected coplanar faces of a model (the block's top annulus of four trapezoids is one group):
// what a sensor sees as one planar face.
struct FaceGroup {
  Eigen::Vector3d normal_O = Eigen::Vector3d::Zero();
  double offset_m = 0.0;
  double area_m2 = 0.0;
  Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
  std::vector<int> faces;
  // The faces' vertices in O.
  std::vector<std::vector<Eigen::Vector3d>> polygons_O;
};

// One side of a geometric edge (adjacent faces not coplanar), seen from the face it bounds:
// the segment a_O -> b_O in the face's plane, and the outward direction in that plane.
struct EdgeSide {
  Eigen::Vector3d a_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_O = Eigen::Vector3d::Zero();   // the face's outward normal
  double offset_m = 0.0;                                // the face's plane offset
  Eigen::Vector3d outward_O = Eigen::Vector3d::Zero();  // in the plane, away from the face
};

struct FaceModel {
  explicit FaceModel(const ObjectModel& model);

  const ObjectModel* model;
  ModelShape shape;
  std::vector<FaceGroup> groups;
  std::vector<EdgeSide> edges;
  double diameter_m = 0.0;
};

// A planar face of a region: members index the region's points.
struct ObservedFace {
  std::vector<int> members;
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();  // towards the sensor
  double offset_m = 0.0;                               // normal_W . p = offset_m
  Eigen::Vector3d centroid_W = Eigen::Vector3d::Zero();
  double area_m2 = 0.0;
};

struct FaceSegmentationParams {
  // Plane inlier distance, in sigma of the depth noise at the region's depth.
  double plane_distance_sigmas = 2.5;
  int min_face_points = 30;
  int max_faces = 8;
  int ransac_iterations = 300;
  // Points whose normal differs more from the plane's are not members.
  double max_normal_angle_rad = 0.6;
};

// The planar faces of `region` (points of `image`), largest first: RANSAC planes (PCL), each
// split into pixel-connected components. Deterministic.
std::vector<ObservedFace> segment_faces(const Region& region, const DepthImage& image,
                                        const DepthNoise& noise,
                                        const FaceSegmentationParams& params);

// The plane of `points` by principal components: unit normal towards `toward` and offset.
void fit_plane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& toward,
               Eigen::Vector3d& normal, double& offset);

}  // namespace apo::recognizer::detail

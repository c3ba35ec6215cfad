#pragma once

// The face fitter's refinement: point-to-plane ICP between a region and its model rendered at
// the current pose, with two kinds of pairs. Surface pairs (same pixel, projective association)
// constrain the pose along the visible faces' normals; contour pairs (an observed contour point
// and the nearest rendered contour point, residual along the model edge's outward in-plane
// normal) constrain it within the faces' planes, which surface pairs cannot do when all visible
// faces are parallel (a box seen from straight above). The model's contour is found by
// emulating the sensor on the rendered model (the difference threshold against the pre capture,
// occlusion by other objects, the missing band at depth edges), so observed and rendered
// contours are extracted by the same rule and their insets cancel.

#include <vector>

#include "apo/recognizer/fitter.hpp"
#include "face_model.hpp"

namespace apo::recognizer::detail {

struct IcpParams {
  int max_iterations = 30;
  // Both convergence thresholds are set explicitly (PCL 1.13's ICP derives an unsafe rotation
  // threshold when only the translation one is given; perception.md).
  double translation_epsilon_m = 1e-5;
  double rotation_epsilon_rad = 1e-4;
  int contour_search_px = 5;
  // Model contour pixels within this many pixels of a second edge (a corner) are left out.
  double corner_px = 2.0;
  double contour_weight = 1.0;
  // Huber threshold of the residuals, in sigma of their noise.
  double huber_sigmas = 1.5;
  // Surface pairs farther apart than this many sigma are not paired (flying pixels at edges).
  double outlier_sigmas = 3.0;
  // Sensor emulation: a depth jump above edge_jump_m between 4-neighbours is an edge, whose two
  // pixels and those within edge_band_px - 1 of them have no return (0: no missing band); a model
  // pixel is part of the appeared region if it is closer than the pre capture by
  // max(appear_min_change_m, appear_k_sigma * sqrt(2) sigma); surfaces seen at more than
  // max_incidence_rad give no return.
  double edge_jump_m = 0.01;
  int edge_band_px = 1;
  // Surfaces seen more obliquely than this give no return.
  double max_incidence_rad = 1.309;
  double appear_k_sigma = 4.0;
  double appear_min_change_m = 0.003;
};

// The region's points prepared once for every hypothesis: pixel lookup, contour flags, faces.
struct ObservedSet {
  int image_width = 0;
  int u0 = 0;
  int v0 = 0;
  int width = 0;
  int height = 0;
  std::vector<int> slot;                   // window pixel -> region point index, or -1
  std::vector<char> contour;               // per region point
  std::vector<Eigen::Vector3d> outward_W;  // per contour point: away from the region, in W
  std::vector<int> face;                   // per region point: index into faces, or -1
  std::vector<ObservedFace> faces;
  Eigen::Vector3d centroid_W = Eigen::Vector3d::Zero();

  int point_at(int u, int v) const {
    if (u < u0 || v < v0 || u >= u0 + width || v >= v0 + height) {
      return -1;
    }
    return slot[static_cast<std::size_t>((v - v0) * width + (u - u0))];
  }
};

// `image` is the capture the region's points come from (the post capture), `pre` the other.
ObservedSet prepare_observed(const Region& region, const DepthImage& pre, const DepthImage& image,
                             std::vector<ObservedFace> faces, double edge_jump_m, int edge_band_px);

struct IcpResult {
  Pose X_WO = Pose::Identity();
  int iterations = 0;
  bool converged = false;
  int surface_pairs = 0;
  int contour_pairs = 0;
};

IcpResult refine_pose(const Region& region, const ObservedSet& observed, const FaceModel& model,
                      const Pose& X_WO, const FitContext& context, const IcpParams& params);

}  // namespace apo::recognizer::detail

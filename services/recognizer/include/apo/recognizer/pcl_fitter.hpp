#pragma once

/// The default recognizer implementation (`apo-recognizer-pcl`): a face-based fitter, after the
/// paper's own approach to polyhedra (§IV-B; Ikeuchi 1987). The region is cut into planar faces
/// (PCL RANSAC planes, pixel-connected components); observed faces are matched to the model's
/// face groups (connected coplanar faces) by area, and
///  - a pair of non-parallel observed faces matched to a model face pair with the same angle gives
///    a closed-form pose: the rotation from the two normal pairs, the translation from the two
///    plane offsets and the faces' centroids along their common edge direction;
///  - a single face gives the rotation about its normal by a search over the in-plane angle (the
///    fraction of the face's points inside the model face's polygon), the translation from its
///    centroid and plane.
/// Hypotheses that are equal up to the model's symmetries are merged, ranked by score_pose, and
/// the best few screened by a few point-to-plane ICP iterations with surface and contour pairs
/// (icp.hpp in src/), and the best of those refined to convergence.

#include <memory>
#include <optional>
#include <string>

#include "apo/common/params.hpp"
#include "apo/recognizer/fitter.hpp"

namespace apo::recognizer {

struct PclFitterParams {
  // Face segmentation.
  /// Plane inlier distance in sigma of the depth noise at the region's depth.
  double plane_distance_sigmas = 2.5;
  int min_face_points = 30;
  int max_faces = 8;
  int ransac_iterations = 300;
  /// Points whose own normal differs more from their plane's are not its members [rad].
  double max_normal_angle_rad = 0.6;

  // Hypotheses.
  /// The largest this many observed faces seed single-face hypotheses.
  int max_seed_faces = 3;
  /// Observed area / model face group area must lie in [min_area_ratio, max_area_ratio] for a
  /// single-face match (the sensor loses a pixel band along depth edges, so about 0.85 is
  /// typical for a fully visible face); a face pair needs only the upper bound.
  double min_area_ratio = 0.55;
  double max_area_ratio = 1.3;
  double in_plane_step_rad = 0.06981317007977318;  // 4 degrees
  /// An in-plane angle is kept if this fraction of the face's points falls inside the model face.
  double min_inside_fraction = 0.85;
  double pair_angle_tolerance_rad = 0.13962634015954636;  // 8 degrees
  /// At most this many hypotheses, ranked by score_pose and within refine_score_margin of the
  /// best, get icp_screen_iterations of ICP; the best of them is then refined to convergence.
  int max_refined = 3;
  double refine_score_margin = 0.3;
  int icp_screen_iterations = 6;

  // ICP.
  int icp_max_iterations = 30;
  double icp_translation_epsilon_m = 1e-5;
  double icp_rotation_epsilon_rad = 1e-4;
  int contour_search_px = 5;
  double contour_weight = 1.0;
  double huber_sigmas = 1.5;

  // Sensor emulation for the ICP's model points (should match the sensor and the recognizer's
  // difference parameters).
  double edge_jump_m = 0.01;
  int edge_band_px = 1;
  double max_incidence_rad = 1.309;  // 75 degrees
  double appear_k_sigma = 4.0;
  double appear_min_change_m = 0.003;
};

/// Reads the keys of PclFitterParams (same names) from `reader`; missing keys keep defaults.
/// @throws ParamError for a wrong type or a value out of range (unknown keys are reported by the
/// caller's finish()).
PclFitterParams read_pcl_fitter_params(ParamReader& reader);

class PclFaceFitter : public Fitter {
 public:
  explicit PclFaceFitter(PclFitterParams params = {});
  ~PclFaceFitter() override;
  PclFaceFitter(const PclFaceFitter&) = delete;
  PclFaceFitter& operator=(const PclFaceFitter&) = delete;

  std::string name() const override { return "pcl-faces"; }
  void prepare(const ModelLibrary& models) override;
  std::optional<FitResult> fit(const Region& region, const ObjectModel& model,
                               const FitContext& context) override;

  const PclFitterParams& params() const { return params_; }

 private:
  struct Impl;
  PclFitterParams params_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apo::recognizer

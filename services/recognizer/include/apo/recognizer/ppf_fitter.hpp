#pragma once

/// The second recognizer implementation (`apo-recognizer-ppf`): pose fitting with OpenCV's
/// surface_matching module — the point pair features of Drost et al., "Model Globally, Match
/// Locally" (CVPR 2010) and the module's picky point-to-plane ICP — independent of the PCL
/// face-based fitter.
///
///     PpfFitter fitter(ppf_params_from_json(json, "recognizer_ppf.json"));
///     fitter.prepare(models);                    // trains one detector per model, once
///     auto fit = fitter.fit(region, models.get("castle"), context);
///
/// prepare() samples each model's faces on a grid, keeps the samples near a crease (the inside
/// of a face only adds coplanar pairs, which all look alike: perception.md 1.3) and trains a
/// cv::ppf_match_3d::PPF3DDetector on them. fit() then
///  1. recomputes the region's normals from the post capture (a plane fit per pixel window) and
///     marks the points near an edge of the region (outline, depth step, crease);
///  2. votes with those points, and clusters the votes itself, aware of the model's symmetries
///     (OpenCV's clustering ignores rotation axes); the best voted hypotheses also enter turned
///     by quarter turns about the region's mean normal, because a box seen from one side shows
///     the detector mostly one plane;
///  3. ranks the hypotheses by how well they explain the capture and refines the best with
///     cv::ppf_match_3d::ICP, whose model cloud is only the samples the sensor would see at that
///     pose (hidden faces would drag a partial view), keeping the vote where ICP slid away;
///  4. polishes the best two with a Levenberg-Marquardt fit of the exact polygonal surface to
///     the region points and of the model's silhouette to the region's, which fixes the pose
///     along the faces, where point-to-plane ICP cannot; the best polished pose wins.
/// Scores (evaluate): the share of the region within k sigma of the model's surface, times one
/// plus the support of the visible model samples (confirmed less weighted contradicted ones,
/// where the capture sees through the hypothesised surface, over both; at least -1). Deterministic:
/// no random numbers, and the result does not depend on OpenCV's thread count.

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/params.hpp"
#include "apo/common/pose.hpp"
#include "apo/recognizer/fitter.hpp"

namespace apo::recognizer {

/// Parameters of PpfFitter (the "fitter" object of config/recognizer_ppf.json). Lengths in
/// metres, angles in radians.
struct PpfParams {
  // --- training (prepare) ---
  /// Grid step of the face samples the detector is trained on.
  double train_sample_step_m = 0.004;
  /// Train only on the samples within this distance of a crease (0: whole faces). Besides
  /// voting for nothing in particular, coplanar pairs make the detector's hash buckets long, and
  /// OpenCV's training walks a bucket per insertion: its time grows with their square.
  double train_edge_band_m = 0.004;
  /// A model with more samples is sampled coarser (step and band grown by 1.25 until it fits).
  int max_train_points = 500;
  /// Quantum of the pair distance in the detector's hash table. OpenCV ties it to the voxel size
  /// of its own resampling of the model; with this value below the sample grid's step, that
  /// resampling keeps the samples as they are (it would average the normals across creases).
  double pair_distance_step_m = 0.004;
  /// PPF3DDetector's numAngles: quantization of the pair angles (the rotation about the
  /// reference normal is binned twice as coarsely by OpenCV).
  int num_angles = 30;

  // --- voting (match) ---
  /// Voxel size the voting points are thinned to, and the bounds on their number: the voxels
  /// grow or shrink by 1.2 (not below min_scene_sample_step_m) until it lies in
  /// [min_vote_points, max_vote_points]. With fewer edge points than min_vote_points all region
  /// points vote.
  double scene_sample_step_m = 0.006;
  double min_scene_sample_step_m = 0.002;
  int max_vote_points = 120;
  int min_vote_points = 80;
  /// Fraction of the voting points that are reference points (OpenCV's
  /// relativeSceneSampleStep; each casts one pose vote), but at least min_reference_points.
  double relative_scene_sample_step = 0.33;
  int min_reference_points = 80;
  /// OpenCV's own resampling of the voting cloud (per axis, relative to its extent): small, so
  /// that it keeps the voxels above. Its grid has (1 / value)^3 cells: not too small either.
  double relative_scene_distance = 0.03;
  /// Votes closer than this (up to the model's symmetries) are one hypothesis. The votes are
  /// coarse, so the thresholds are wide.
  double cluster_position_m = 0.012;
  double cluster_rotation_rad = 0.3;
  /// Hypotheses taken from the clusters (most votes first); the first turned_hypotheses of them
  /// also enter turned by 0, 1, 2 and 3 quarter turns about the region's mean normal.
  int max_hypotheses = 12;
  int turned_hypotheses = 12;

  // --- refinement (cv::ppf_match_3d::ICP) ---
  /// The best max_refined hypotheses by a quick score are refined, in order, until one explains
  /// at least accept_fraction of the region (by area) with at least that share of its visible
  /// samples confirmed.
  int max_refined = 8;
  double accept_fraction = 0.975;
  /// Beyond the best, only hypotheses whose quick score (see the file comment, in [0, 2])
  /// reaches this are refined.
  double min_refine_score = 0.8;
  int icp_iterations = 20;
  double icp_tolerance = 0.005;
  double icp_rejection_scale = 2.5;
  int icp_levels = 2;
  /// Grid step of the model samples used by ICP and the scoring.
  double model_sample_step_m = 0.006;

  // --- scoring ---
  /// A region point within inlier_sigmas depth sigmas (DepthNoise) plus region_tolerance_m of
  /// the model's surface is explained; a sample whose pixel the capture sees farther by as much
  /// is contradicted, and weighs violation_weight confirmed ones.
  double inlier_sigmas = 3.0;
  double region_tolerance_m = 0.002;
  double violation_weight = 2.0;

  // --- polish ---
  /// The best max_polished refined poses (distinct up to symmetry) are polished, unless they
  /// explain less of the region, or have fewer samples confirmed, than polish_min_fraction (the
  /// recognizer would reject them anyway).
  int max_polished = 2;
  double polish_min_fraction = 0.6;
  /// Levenberg-Marquardt iterations (0: no polish) and the grid step of the model samples it
  /// uses.
  int polish_iterations = 12;
  double polish_sample_step_m = 0.002;

  // --- the region ---
  /// The region's outline is kept whole, its inside thinned to at most this many points.
  int max_region_points = 2000;
  /// A region whose extent (the diagonal along its principal axes, 2 % of the points cut at
  /// each end) exceeds the model's bounding-box diagonal by more than this is not the model.
  double extent_margin_m = 0.01;
  /// Half size [px] of the window the region's normals are estimated in (the depth noise is of
  /// the order of a pixel's footprint: small windows give poor normals).
  int normal_window_px = 5;
};

/// Reads the keys of PpfParams (same names) from `reader`; missing keys keep their defaults.
/// @throws ParamError naming the key for a wrong type or a value out of range (unknown keys are
/// reported by the caller's finish()).
PpfParams read_ppf_fitter_params(ParamReader& reader);

/// read_ppf_fitter_params on the object `j`, then finish(): unknown keys are errors too.
/// @throws ParamError naming `source` and the key.
PpfParams ppf_params_from_json(const nlohmann::json& j, const std::string& source);

/// Points on a model's faces with the face's outward normal and index, in the object frame O.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points_O;
  std::vector<Eigen::Vector3d> normals_O;
  std::vector<int> faces;
};

/// Samples every face of `shape` on a square grid of `step_m` (cells centred in the face's
/// bounding box, kept if inside the polygon). With a positive `edge_band_m`, only the samples
/// within that distance of one of the face's creases (edges to a face of another normal; seams
/// between coplanar faces do not count); otherwise at least one sample per face.
/// @throws std::invalid_argument if step_m is not positive.
SurfaceSamples sample_surface(const Polyhedron& shape, double step_m, double edge_band_m = 0.0);

/// The OpenCV PPF fitter (see the file comment).
class PpfFitter : public Fitter {
 public:
  explicit PpfFitter(const PpfParams& params = {});
  ~PpfFitter() override;
  PpfFitter(const PpfFitter&) = delete;
  PpfFitter& operator=(const PpfFitter&) = delete;
  PpfFitter(PpfFitter&&) = delete;
  PpfFitter& operator=(PpfFitter&&) = delete;

  std::string name() const override { return "ppf"; }

  /// Trains a detector for every model of `models` not trained yet.
  void prepare(const ModelLibrary& models) override;

  /// See the file comment; trains `model` first if prepare() did not. nullopt if the region has
  /// fewer than 10 finite points, is wider than the model, or gives no vote.
  /// @throws std::invalid_argument if context.post is null or not a consistent image, or the
  /// region's points and normals differ in number.
  std::optional<FitResult> fit(const Region& region, const ObjectModel& model,
                               const FitContext& context) override;

  /// Wall time [s] prepare() spent training, over all models it trained.
  double training_time_s() const { return training_time_s_; }

  /// How a model was trained: its number of samples and the time [s] it took.
  struct TrainingInfo {
    int points = 0;
    double time_s = 0.0;
  };
  /// nullopt if `model_id` is not trained.
  std::optional<TrainingInfo> training_info(std::string_view model_id) const;

  const PpfParams& params() const { return params_; }

 private:
  struct TrainedModel;
  TrainedModel& trained(const ObjectModel& model);

  PpfParams params_;
  std::map<std::string, std::unique_ptr<TrainedModel>, std::less<>> models_;
  double training_time_s_ = 0.0;
};

}  // namespace apo::recognizer

#pragma once

/// The recognizer of §IV-B: from the pre and post range captures of a task and the world model
/// before it, the world model after it. The difference range image gives the regions where the
/// scene changed; the manipulated object is identified among the movable objects the system
/// knows a priori (§IV-D: the workcell's parts) — an object whose place vanished from view, or
/// one that was out of view (on the warehouse table) — by fitting each candidate model to the
/// appeared region with a Fitter and keeping the best by score_pose.
///
///     PclFaceFitter fitter;
///     fitter.prepare(models);
///     Recognizer recognizer(models, workcell, fitter, {});
///     const Recognition r = recognizer.recognize(1, pre_capture, post_capture, pre_world);
///     if (r.post) { publish(*r.post); } else { report(r.error); }

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/recognizer/difference.hpp"
#include "apo/recognizer/fitter.hpp"
#include "apo/recognizer/render.hpp"

namespace apo::recognizer {

struct RecognitionParams {
  /// A fit is accepted if its score_pose score and inlier ratio reach these.
  double min_score = 0.5;
  double min_inlier_ratio = 0.7;
  /// An object is in the sensor's view if at least this many of its rendered pixels fall in the
  /// image; below, it is out of view (e.g. on the warehouse table).
  int min_visible_px = 30;
  /// An object in view left its place if at least this fraction of its pixels that the pre
  /// capture confirmed lie in a vanished region.
  double min_vanished_fraction = 0.3;
  /// Settling: the parts rest on (and against) each other after a task, so a fitted face that
  /// lies within settle_distance_m and settle_angle_rad of an opposite face of another object of
  /// the world (the table top, the castle's merlons, the walls of the block's hole) is put onto
  /// it: first the largest such contact, then one not parallel to it, each turned about the
  /// centroid of the observed points (what the sensor measured stays). The settled pose is kept
  /// if score_pose finds it no worse than the fitted one by more than settle_score_tolerance.
  /// A distance of 0 turns settling off.
  double settle_distance_m = 0.004;
  double settle_angle_rad = 0.1;
  double settle_score_tolerance = 0.02;
};

/// Everything the recognizer core is tuned by (config/recognizer_*.json without the paths and
/// the fitter's own keys).
struct RecognizerConfig {
  DifferenceParams difference;
  DepthNoise noise;
  RecognitionParams recognition;
};

/// A movable object the manipulated one may be.
struct Candidate {
  std::string instance_id;
  std::string model_id;
  /// True if the object was in view and its place vanished; false if it was out of view.
  bool left_place = false;
  /// Its pixels in the pre capture that lie in a vanished region.
  int vanished_px = 0;
};

/// The outcome of one task's recognition.
struct Recognition {
  /// The world after the task: every object of the pre world, the manipulated one moved to its
  /// fitted pose, marked, with its fit residuals and observed = true; the others keep their
  /// poses and residuals with observed = false. Empty when the task could not be recognized.
  std::optional<WorldModel> post;
  /// Why `post` is empty.
  std::string error;
  /// The manipulated instance and its accepted fit (score_pose values), after settling.
  std::string instance_id;
  FitResult fit;
  /// The fitter's pose before settling, and the number of contacts settling applied (0-2).
  Pose X_WO_fitted = Pose::Identity();
  int settled_contacts = 0;
  /// The best fit of every candidate model (score_pose values), in candidate order.
  std::vector<FitResult> fits;
  std::vector<Candidate> candidates;
  int appeared_regions = 0;
  int vanished_regions = 0;
};

class Recognizer {
 public:
  /// `fitter` must outlive the recognizer; prepare() it before.
  /// @throws std::invalid_argument if a model of the library cannot be ray cast.
  Recognizer(const ModelLibrary& models, const Workcell& workcell, Fitter& fitter,
             RecognizerConfig config);

  /// Problems of the a priori world `world` against the initial capture: every object in view
  /// whose pose the capture contradicts (inlier ratio below min_inlier_ratio over its visible
  /// pixels). Empty if the capture confirms it.
  /// @throws InputError if the capture is unusable or the world names an unknown model.
  std::vector<std::string> check_initial(const DepthImage& initial, const WorldModel& world) const;

  /// Recognizes the task of `segment_id` from its captures and the world before it. Expected
  /// failures (nothing appeared, no candidate fits) are values: Recognition::error.
  /// @throws InputError if a capture is unusable, the captures come from different sensors, or
  /// the world names an unknown model.
  Recognition recognize(std::uint64_t segment_id, const DepthImage& pre, const DepthImage& post,
                        const WorldModel& pre_world);

  const RecognizerConfig& config() const { return config_; }
  Fitter& fitter() { return fitter_; }

 private:
  const ModelShape& shape(const std::string& model_id) const;
  std::vector<Candidate> candidates(const WorldModel& pre_world, const DepthImage& pre,
                                    const ChangeMask& mask) const;
  void check_world(const WorldModel& world) const;

  const ModelLibrary& models_;
  const Workcell& workcell_;
  Fitter& fitter_;
  RecognizerConfig config_;
  std::map<std::string, std::unique_ptr<ModelShape>, std::less<>> shapes_;
};

/// Settles `X_WO` of `model` onto the faces of the other objects of `world` (every object but
/// `instance_id`), as RecognitionParams describes, turning about `pivot_W`; returns the pose and
/// the number of contacts applied (0 if none was within the tolerances).
std::pair<Pose, int> settle_pose(const ObjectModel& model, const Pose& X_WO,
                                 const Eigen::Vector3d& pivot_W, const WorldModel& world,
                                 const std::string& instance_id, const ModelLibrary& models,
                                 const RecognitionParams& params);

/// Among the poses of `model` equivalent to `X_WO` under its symmetries (X_WO * S, the same
/// shape in the same place), the one whose rotation is closest to `X_WO_reference`'s: the
/// smallest turn that explains the observation. A symmetric object seen after a task is thus
/// reported as turned as little as possible from its pose before it, so what the model defines in
/// its own frame (the stick's "top" grasps) keeps its meaning.
Pose closest_equivalent(const ObjectModel& model, const Pose& X_WO, const Pose& X_WO_reference);

/// The region to fit: `regions[0]` (the largest appeared one) merged with every other appeared
/// region whose centroid lies within `radius_m` of its centroid (an object cut in pieces by an
/// occluder or by missing pixels).
Region merge_appeared(const std::vector<Region>& regions, double radius_m);

}  // namespace apo::recognizer

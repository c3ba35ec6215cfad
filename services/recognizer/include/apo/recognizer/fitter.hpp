#pragma once

/// The pose-fitting stage of the recognizer (§IV-B: "the system fits the model of the object to
/// the newly appeared region"): the interface every recognizer implementation provides, and what
/// the recognizer hands it. Pure: Eigen and apo_common types only, no DDS, no PCL, no OpenCV.
///
/// The recognizer core (recognizer.hpp) finds the regions of the difference range image, picks
/// the candidate models (the movable objects of the pre world model) and calls a Fitter once per
/// (region, candidate model). It then scores every returned pose with score_pose() below, the
/// same measure for every implementation, and keeps the best. A Fitter only has to propose a
/// good 6-DoF pose of one given model for one region.
///
///     class MyFitter : public apo::recognizer::Fitter {
///      public:
///       std::string name() const override { return "my"; }
///       void prepare(const apo::ModelLibrary& models) override { /* train per model */ }
///       std::optional<FitResult> fit(const Region& region, const apo::ObjectModel& model,
///                                    const FitContext& context) override;
///     };

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"

namespace apo::recognizer {

/// A range image in plain form: z-depth along the sensor's optical axis [m], row-major, pixel
/// (u, v) at index v * width + u. A pixel holds a return only if its depth is finite and within
/// [min_depth_m, max_depth_m] (NaN by convention otherwise), as on apo/camera/range.
struct DepthImage {
  CameraIntrinsics intrinsics;
  /// Pose of the sensor frame S (z = optical axis, x right, y down in the image) in W.
  Pose X_WS = Pose::Identity();
  float min_depth_m = 0.0F;
  float max_depth_m = 0.0F;
  std::vector<float> depth_m;

  int width() const { return intrinsics.width; }
  int height() const { return intrinsics.height; }

  /// True if pixel `index` holds a return.
  bool is_return(int index) const;

  /// The point of pixel (u, v) in the sensor frame S, z * ((u - cx) / fx, (v - cy) / fy, 1),
  /// for a depth z (no check that z is a return).
  Eigen::Vector3d point_in_sensor(int u, int v, double z_m) const;

  /// The sensor as a Sensor (intrinsics, X_WS, depth range), e.g. for project_to_image.
  Sensor sensor() const;
};

/// The depth noise of the range finder the thresholds are scaled by: the axial standard
/// deviation sigma_z(z) = a_m + b_per_m * (z - z0_m)^2 of Nguyen, Izadi & Lovell 2012 (the model
/// the simulator renders with), plus the disparity quantum's depth step z^2 * step / (fx * b).
struct DepthNoise {
  double a_m = 0.0012;
  double b_per_m = 0.0019;
  double z0_m = 0.4;
  /// Projector-camera baseline [m] and disparity quantum [px] of the quantization; a step of 0
  /// turns the quantization term off.
  double baseline_m = 0.075;
  double disparity_step_px = 0.125;

  /// The standard deviation [m] of a depth z [m] seen with focal length fx [px]: the axial
  /// sigma and the quantization's uniform sigma (step / sqrt(12)) combined in quadrature.
  double sigma_m(double z_m, double fx_px) const;
};

/// A connected region of the difference range image, back-projected into the world frame: where
/// the scene changed between the pre and the post capture.
struct Region {
  /// kAppeared: the post capture is closer than the pre capture (something arrived: the
  /// manipulated object at its new place, its points are post-capture points). kVanished: the
  /// post capture is farther (something left: the object's old place; its points are the
  /// pre-capture points of the surface that disappeared).
  enum class Kind { kAppeared, kVanished };
  Kind kind = Kind::kAppeared;
  /// Pixel indices (v * width + u) of the region's points, in the same order as points_W.
  std::vector<int> pixels;
  /// The measured points of the region in W [m].
  std::vector<Eigen::Vector3d> points_W;
  /// Unit surface normals in W, one per point, oriented towards the sensor; a zero vector where
  /// the normal could not be estimated (e.g. an isolated pixel). Always the size of points_W.
  std::vector<Eigen::Vector3d> normals_W;
  /// Number of pixels of the region, including those whose depth was missing in the capture the
  /// points come from (so pixels.size() <= area_px).
  int area_px = 0;
};

/// Everything a Fitter may use besides the region and the model. Pointers are non-null and
/// outlive the fit() call.
struct FitContext {
  /// The captures before and after the task (same sensor, same size).
  const DepthImage* pre = nullptr;
  const DepthImage* post = nullptr;
  /// The world model before the task (every object with its pose): for the support surfaces and
  /// the other objects that may occlude the region.
  const WorldModel* pre_world = nullptr;
  /// The instance of the candidate in the pre world model, if it was there (its old place).
  std::optional<std::string> instance_id;
  std::optional<Pose> X_WO_pre;
  /// The sensor's depth noise, for thresholds that must scale with depth.
  DepthNoise noise;
  /// Seed for any randomized step (RANSAC, sampling): the same inputs and seed give the same
  /// result.
  std::uint64_t seed = 0;
};

/// A fitted pose of one model for one region.
struct FitResult {
  std::string model_id;
  /// The pose of the object frame O in W.
  Pose X_WO = Pose::Identity();
  /// RMS point-to-surface distance of the region's points explained by the model [m].
  double rms_m = 0.0;
  /// Fraction in [0, 1] of the model's expected visible pixels that the capture confirms.
  double inlier_ratio = 0.0;
  /// Higher is better; comparable across models of the same region (see score_pose).
  double score = 0.0;
};

/// One recognizer implementation's pose fitting (the PCL face-based fitter, the OpenCV PPF
/// fitter, ...). Used from one thread; fit() may keep caches between calls.
class Fitter {
 public:
  Fitter() = default;
  virtual ~Fitter() = default;
  Fitter(const Fitter&) = delete;
  Fitter& operator=(const Fitter&) = delete;
  Fitter(Fitter&&) = delete;
  Fitter& operator=(Fitter&&) = delete;

  /// A short name for logs and benchmarks, e.g. "pcl-faces", "ppf".
  virtual std::string name() const = 0;

  /// Prepares per-model data (sampled model clouds, trained detectors) for every model of
  /// `models`; called once at start-up before any fit(). fit() must still work (if slower) for a
  /// model that was not prepared. The default does nothing.
  virtual void prepare(const ModelLibrary& models);

  /// The best pose of `model` for `region` (an appeared region), or nullopt if this model cannot
  /// explain it. The returned FitResult has model_id = model.id and X_WO set; rms_m,
  /// inlier_ratio and score may be the fitter's own or from score_pose().
  /// @throws std::invalid_argument only for inconsistent input (e.g. a null context pointer).
  virtual std::optional<FitResult> fit(const Region& region, const ObjectModel& model,
                                       const FitContext& context) = 0;
};

/// The shared, visibility-aware measure of a pose hypothesis: renders `model` at X_WO into the
/// post capture's sensor and compares with the observed depth pixel by pixel (tolerances k
/// sigma_z of context.noise). A rendered pixel whose observed depth agrees is an inlier; one
/// observed closer is occluded (not counted); one observed farther, where the sensor sees
/// through the hypothesised object, counts against it, as do region points the rendered model
/// does not explain. rms_m is over the region's points within the tolerance of the model
/// surface, inlier_ratio = inliers / (rendered pixels not occluded), and score combines
/// explained region points, inliers and violations (higher is better). model_id is model.id.
/// Implemented in recognizer_core; both implementations and the benchmark use it.
FitResult score_pose(const Region& region, const ObjectModel& model, const Pose& X_WO,
                     const FitContext& context);

/// The symmetry-aware error between a true and an estimated pose of `model`: the translation
/// between the origins and the smallest rotation angle over the model's symmetries (see
/// apo::pose_error). Used by the tests and the benchmark of every implementation.
PoseError symmetric_pose_error(const ObjectModel& model, const Pose& X_WO_true,
                               const Pose& X_WO_estimated);

}  // namespace apo::recognizer

#pragma once

/// Ray casting of object models into a range sensor's image, for hypothesis verification
/// (score_pose), the visibility of a priori objects, and the ICP's model points. A model is cast
/// as the union of its convex parts (each an intersection of half-spaces), so a pixel's depth is
/// the nearest entry of its centre ray into any part: the same rule the simulated range finder
/// uses for the clean image.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"

namespace apo::recognizer {

/// A model in half-space form, in its frame O.
class ModelShape {
 public:
  struct Part {
    std::vector<Eigen::Vector3d> corners_O;
    /// Outward unit normals and offsets: the part is {p_O : normals_O[i] . p_O <= offsets_m[i]}.
    std::vector<Eigen::Vector3d> normals_O;
    std::vector<double> offsets_m;
  };

  /// One part per convex part of `model`, or the shape itself if it has none.
  /// @throws std::invalid_argument if a part is degenerate or the model has no convex parts and
  /// a non-convex shape.
  explicit ModelShape(const ObjectModel& model);

  const std::string& model_id() const { return model_id_; }
  const std::vector<Part>& parts() const { return parts_; }

 private:
  std::string model_id_;
  std::vector<Part> parts_;
};

/// A model cast into an image window [u0, u0 + width) x [v0, v0 + height): per pixel of the
/// window, the depth along the optical axis [m] (NaN where the model is not hit) and the unit
/// outward normal in W of the face hit.
struct ModelView {
  int image_width = 0;
  int u0 = 0;
  int v0 = 0;
  int width = 0;
  int height = 0;
  std::vector<float> z_m;
  std::vector<Eigen::Vector3f> normal_W;

  bool in_window(int u, int v) const {
    return u >= u0 && v >= v0 && u < u0 + width && v < v0 + height;
  }
  /// Window index of image pixel (u, v), which must be in the window.
  int at(int u, int v) const { return (v - v0) * width + (u - u0); }
  /// The depth at image pixel (u, v): NaN outside the window or where nothing is hit.
  float depth(int u, int v) const;
  /// The number of pixels hit.
  int hit_count() const;
};

/// Casts `shape` placed at X_WO into the image of a sensor with intrinsics `k` at X_WS (the
/// model alone; nothing else occludes it). Only hits in front of the sensor count.
ModelView render_model(const ModelShape& shape, const Pose& X_WO, const CameraIntrinsics& k,
                       const Pose& X_WS);

/// The depth image [m] of several placed shapes together (NaN where nothing is hit), row-major
/// width x height of `k`; `object_index` (if given) receives per pixel the index into `objects`
/// of the nearest hit, or -1.
struct PlacedShape {
  const ModelShape* shape = nullptr;
  Pose X_WO = Pose::Identity();
};
std::vector<float> render_depth(const std::vector<PlacedShape>& objects, const CameraIntrinsics& k,
                                const Pose& X_WS, std::vector<int>* object_index = nullptr);

}  // namespace apo::recognizer

#include "apo/recognizer/fitter.hpp"

#include <cmath>

namespace apo::recognizer {

bool DepthImage::is_return(int index) const {
  const float z = depth_m[static_cast<std::size_t>(index)];
  return z >= min_depth_m && z <= max_depth_m;
}

Eigen::Vector3d DepthImage::point_in_sensor(int u, int v, double z_m) const {
  return {z_m * (u - intrinsics.cx) / intrinsics.fx, z_m * (v - intrinsics.cy) / intrinsics.fy,
          z_m};
}

Sensor DepthImage::sensor() const {
  Sensor s;
  s.intrinsics = intrinsics;
  s.X_WS = X_WS;
  s.min_range_m = min_depth_m;
  s.max_range_m = max_depth_m;
  return s;
}

double DepthNoise::sigma_m(double z_m, double fx_px) const {
  const double axial = a_m + b_per_m * (z_m - z0_m) * (z_m - z0_m);
  double quantization = 0.0;
  if (disparity_step_px > 0.0 && baseline_m > 0.0 && fx_px > 0.0) {
    // A disparity step of s px is a depth step of z^2 s / (fx b); rounding is uniform over it.
    quantization = z_m * z_m * disparity_step_px / (fx_px * baseline_m) / std::sqrt(12.0);
  }
  return std::sqrt(axial * axial + quantization * quantization);
}

void Fitter::prepare(const ModelLibrary& /*models*/) {}

PoseError symmetric_pose_error(const ObjectModel& model, const Pose& X_WO_true,
                               const Pose& X_WO_estimated) {
  return pose_error(X_WO_true, X_WO_estimated, model.symmetries);
}

}  // namespace apo::recognizer

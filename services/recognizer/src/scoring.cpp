// score_pose: the measure every implementation's hypotheses are compared by.

#include <cmath>
#include <stdexcept>

#include "apo/recognizer/fitter.hpp"
#include "apo/recognizer/render.hpp"

namespace apo::recognizer {
namespace {

// Depth agreement within this many sigma of the sensor noise counts as explained.
constexpr double kScoreSigmas = 3.0;
// A rendered pixel the sensor sees through costs this much (one explained region point gains 1).
constexpr double kViolationWeight = 1.0;
// Rendered pixels of surfaces seen more obliquely than this (75 degrees) count neither way: the
// sensor gives no reliable return there.
constexpr float kCosMaxIncidence = 0.258819F;

}  // namespace

FitResult score_pose(const Region& region, const ObjectModel& model, const Pose& X_WO,
                     const FitContext& context) {
  if (context.post == nullptr) {
    throw std::invalid_argument("score_pose: the context has no post capture");
  }
  const DepthImage& post = *context.post;
  const CameraIntrinsics& k = post.intrinsics;
  const ModelShape shape(model);
  const ModelView view = render_model(shape, X_WO, k, post.X_WS);
  const Eigen::Matrix3f R_SW = post.X_WS.linear().transpose().cast<float>();

  // The distance from the measured point at depth z_o to the rendered face plane at pixel (u, v).
  const auto plane_distance = [&](int u, int v, double z_o, double z_m) {
    const Eigen::Vector3f normal_in_s =
        R_SW * view.normal_W[static_cast<std::size_t>(view.at(u, v))];
    const Eigen::Vector3f ray_in_s(static_cast<float>((u - k.cx) / k.fx),
                                   static_cast<float>((v - k.cy) / k.fy), 1.0F);
    return std::abs((z_o - z_m) * static_cast<double>(ray_in_s.dot(normal_in_s)));
  };

  int inliers = 0;
  int violations = 0;
  double inlier_sum2 = 0.0;
  for (int v = view.v0; v < view.v0 + view.height; ++v) {
    for (int u = view.u0; u < view.u0 + view.width; ++u) {
      const float z_m = view.z_m[static_cast<std::size_t>(view.at(u, v))];
      if (std::isnan(z_m)) {
        continue;
      }
      const int i = v * k.width + u;
      if (!post.is_return(i)) {
        continue;  // unknown
      }
      const Eigen::Vector3f ray_in_s(static_cast<float>((u - k.cx) / k.fx),
                                     static_cast<float>((v - k.cy) / k.fy), 1.0F);
      if (std::abs(ray_in_s.normalized().dot(
              R_SW * view.normal_W[static_cast<std::size_t>(view.at(u, v))])) < kCosMaxIncidence) {
        continue;
      }
      const double z_o = post.depth_m[static_cast<std::size_t>(i)];
      const double tau = kScoreSigmas * context.noise.sigma_m(z_m, k.fx);
      if (std::abs(z_o - z_m) <= tau) {
        ++inliers;
        inlier_sum2 += std::pow(plane_distance(u, v, z_o, z_m), 2);
      } else if (z_o > z_m + tau) {
        ++violations;  // the sensor sees through the hypothesised object
      }
      // else: something in front occludes it; no evidence either way
    }
  }

  int explained = 0;
  int unexplained = 0;
  double region_sum2 = 0.0;
  const Pose X_SW = post.X_WS.inverse();
  for (std::size_t j = 0; j < region.pixels.size(); ++j) {
    const int i = region.pixels[j];
    const int u = i % k.width;
    const int v = i / k.width;
    const float z_m = view.depth(u, v);
    const double z_o = (X_SW * region.points_W[j]).z();
    if (!std::isnan(z_m) &&
        std::abs(z_o - z_m) <= kScoreSigmas * context.noise.sigma_m(z_m, k.fx)) {
      ++explained;
      region_sum2 += std::pow(plane_distance(u, v, z_o, z_m), 2);
    } else {
      ++unexplained;
    }
  }

  FitResult r;
  r.model_id = model.id;
  r.X_WO = X_WO;
  r.inlier_ratio = inliers + violations > 0
                       ? static_cast<double>(inliers) / static_cast<double>(inliers + violations)
                       : 0.0;
  if (region.pixels.empty()) {
    r.rms_m = inliers > 0 ? std::sqrt(inlier_sum2 / inliers) : 0.0;
    r.score = (inliers - kViolationWeight * violations) / std::max(1, inliers + violations);
  } else {
    r.rms_m = explained > 0 ? std::sqrt(region_sum2 / explained) : 0.0;
    r.score = (explained - unexplained - kViolationWeight * violations) /
              static_cast<double>(region.pixels.size());
  }
  return r;
}

}  // namespace apo::recognizer

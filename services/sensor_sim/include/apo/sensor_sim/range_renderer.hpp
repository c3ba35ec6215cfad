#pragma once

/// Simulated range finder (§IV-B: "objects in the scene are recognized from range data"): a ray
/// caster over the scene's convex pieces producing z-depth images with the noise of a
/// structured-light sensor. The same seed gives the same image, bit for bit, on any platform
/// with IEEE float arithmetic.
///
///     Scene scene = Scene::from_world_model(world, models);
///     const Sensor& sensor = workcell.range_sensor;
///     const RangeImageData clean = render_range(scene, sensor, NoiseParams::none(), 0);
///     const RangeImageData noisy = render_range(scene, sensor, NoiseParams{}, 42);
///     if (const auto p_S = noisy.point_in_sensor(320, 240)) { ... }  // nullopt: no return
///
/// Noise model, applied per pixel in this order (all of it off with NoiseParams::none()):
///  1. lateral noise: the pixel shows the clean ray cast at a neighbour offset by
///     round(N(0, sigma_L)) pixels in u and v, sigma_L(theta) = lateral_a_px + lateral_b_px *
///     theta / (pi/2 - theta) (Nguyen, Izadi & Lovell 2012), theta the angle between the ray and
///     the surface normal; edges become ragged and a neighbour without a return gives none;
///  2. axial noise: z += N(0, sigma_z), sigma_z(z, theta) = axial_a_m + axial_b_per_m * (z -
///     axial_z0_m)^2, plus axial_grazing_m / sqrt(z) * theta^2 / (pi/2 - theta)^2 for theta above
///     60 degrees (Nguyen et al. 2012);
///  3. quantization: the disparity fx * baseline_m / z is rounded to disparity_step_px (the
///     Kinect's 1/8 px), so the depth resolution falls with z^2 (Khoshelham & Elberink 2012);
///  4. missing pixels: surfaces seen at theta > max_incidence_rad, pixels within edge_band_px of a
///     depth discontinuity larger than edge_jump_m (both sides), a random fraction
///     dropout_probability, and depths outside the sensor's [min_range_m, max_range_m].
/// Missing pixels are NaN. Random numbers are counter-based (a hash of seed and pixel index
/// indexing a table of normal quantiles), so they do not depend on the standard library.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/sensor_sim/scene.hpp"

namespace apo::sensor_sim {

/// The range finder's noise. Defaults: a Kinect-like structured-light sensor (perception.md §2.2).
struct NoiseParams {
  double axial_a_m = 0.0012;
  double axial_b_per_m = 0.0019;
  double axial_z0_m = 0.4;
  double axial_grazing_m = 0.0001;
  double lateral_a_px = 0.8;
  double lateral_b_px = 0.035;
  /// Projector-camera baseline for the disparity quantization [m].
  double baseline_m = 0.075;
  /// Disparity quantum [px]; 0 turns quantization off.
  double disparity_step_px = 0.125;
  /// Surfaces seen more obliquely than this (angle between ray and normal) give no return.
  double max_incidence_rad = 1.309;  // 75 degrees
  /// A jump in clean depth between 4-neighbours larger than this [m] is a depth edge.
  double edge_jump_m = 0.01;
  /// Pixels within this many pixels (Chebyshev) of a depth edge give no return; 0 keeps them.
  int edge_band_px = 1;
  /// Fraction of the remaining pixels that give no return at random.
  double dropout_probability = 0.001;

  /// No noise and no missing pixels except out-of-range depths: the exact ray cast.
  static NoiseParams none();

  /// The standard deviation of the axial noise [m] at depth z [m] and incidence theta [rad].
  double axial_sigma_m(double z_m, double theta_rad) const;

  /// The standard deviation of the lateral noise [px] at incidence theta [rad].
  double lateral_sigma_px(double theta_rad) const;
};

/// A rendered range image: z-depth along the sensor's optical axis (metres), row-major, pixel
/// (u, v) at index v * width + u; NaN where there is no return (the convention of
/// apo/camera/range, msg::RangeImage).
struct RangeImageData {
  CameraIntrinsics intrinsics;
  /// Pose of the sensor frame S (z = optical axis, x right, y down in the image) in W.
  Pose X_WS = Pose::Identity();
  float min_depth_m = 0.0F;
  float max_depth_m = 0.0F;
  std::vector<float> depth_m;
  /// Ground truth of the clean ray cast: per pixel, the index in Scene::objects() of the surface
  /// the pixel's ray hits first, or -1 if it hits nothing. Not affected by noise or dropouts.
  std::vector<std::int16_t> object_index;

  int width() const { return intrinsics.width; }
  int height() const { return intrinsics.height; }

  /// The depth at pixel (u, v) (NaN: no return).
  float depth(int u, int v) const;

  /// The object the clean ray of pixel (u, v) hits, or -1.
  int label(int u, int v) const;

  /// True if the pixel holds a return (a depth within [min_depth_m, max_depth_m]).
  bool is_return(int u, int v) const;

  /// The point of pixel (u, v) in the sensor frame, (x, y, z) = z * ((u - cx) / fx, (v - cy) /
  /// fy, 1), or nullopt if the pixel has no return.
  std::optional<Eigen::Vector3d> point_in_sensor(int u, int v) const;

  /// As point_in_sensor, in the world frame.
  std::optional<Eigen::Vector3d> point_in_world(int u, int v) const;

  /// The number of pixels with a return.
  std::size_t return_count() const;
};

/// Renders the range image `sensor` sees of `scene` with `noise`, its random numbers drawn from
/// `seed`. Deterministic: the same arguments give the same image. Objects behind the sensor or
/// outside its view cost nothing (each convex piece is cast only over the pixels its corners
/// project to). About 10 ms for the paper's scene at 640 x 480 on one core.
/// @throws std::invalid_argument if the intrinsics are not positive or the range is empty.
RangeImageData render_range(const Scene& scene, const Sensor& sensor, const NoiseParams& noise,
                            std::uint64_t seed);

}  // namespace apo::sensor_sim

#pragma once

/// Simulated TV camera (§IV-A: "a continuous brightness image sequence of the scene"): mono8
/// frames of Lambertian surfaces under one distant light, with the person's arm as capsules,
/// sensor noise, slow illumination drift and mains flicker.
///
/// A frame is the static scene, ray cast once into a StaticLayer (depth and shaded radiance), plus
/// a per-frame overlay of what moves (arm capsules, the carried object), cast only over the pixels
/// those primitives project to, so a frame costs a few milliseconds at 640 x 480.
///
/// Gray level of a pixel: clamp(round(exposure * gain(t) * radiance + N(0, noise_sigma))), with
/// radiance = albedo * (ambient + (1 - ambient) * max(0, n . l)) and
/// gain(t) = 1 + drift_amplitude * sin(2 pi t / drift_period_s) +
///           flicker_amplitude * sin(2 pi flicker_frequency_hz t) + gain_jitter * N(0, 1).
/// Mains flicker at 100 Hz sampled at 30 frames/s aliases to a 10 Hz beat, as a real camera
/// without flicker-synchronous exposure shows. Shadows and interreflections are not modelled.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "apo/common/workcell.hpp"
#include "apo/sensor_sim/scene.hpp"

namespace apo::sensor_sim {

/// Lighting, exposure and camera noise.
struct LightingParams {
  /// Direction towards the (distant) light in W; normalized when used.
  Eigen::Vector3d light_direction_W{0.3, -0.4, 1.0};
  /// Fraction of the light that reaches every surface regardless of orientation.
  double ambient = 0.3;
  /// Gray level of a white (albedo 1) surface facing the light at gain 1.
  double exposure = 240.0;
  /// Additive Gaussian noise per pixel and frame [gray levels].
  double noise_sigma = 2.0;
  /// Slow illumination drift: relative amplitude and period [s].
  double drift_amplitude = 0.05;
  double drift_period_s = 20.0;
  /// Mains flicker: relative amplitude and frequency [Hz] (100 Hz: 50 Hz mains).
  double flicker_amplitude = 0.03;
  double flicker_frequency_hz = 100.0;
  /// Random per-frame gain (auto exposure): relative standard deviation.
  double gain_jitter = 0.005;
  /// Radiance where no surface is hit.
  double background = 0.0;
};

/// A capsule (the points within radius_m of the segment a_W-b_W), for the person's arm.
struct Capsule {
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_W = Eigen::Vector3d::Zero();
  double radius_m = 0.03;
  double albedo = 0.5;
};

/// What moves in a frame: the arm and the objects it carries.
struct DynamicScene {
  std::vector<Capsule> capsules;
  std::vector<SceneObject> objects;
};

/// The static part of a frame, ray cast once: per pixel, the depth [m] of the nearest surface
/// (+inf where none) and its radiance (before exposure and gain).
struct StaticLayer {
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;
  std::vector<float> radiance;
};

/// What one frame is: its time (for drift and flicker), its index and the seed of its noise.
struct FrameSpec {
  double time_s = 0.0;
  std::uint64_t frame_index = 0;
  std::uint64_t seed = 0;
};

class BrightnessRenderer {
 public:
  /// @throws std::invalid_argument if the camera's intrinsics are not positive.
  BrightnessRenderer(Sensor camera, LightingParams lighting);

  const Sensor& camera() const { return camera_; }
  const LightingParams& lighting() const { return lighting_; }

  /// Ray casts and shades `scene` (about 10 ms at 640 x 480).
  StaticLayer render_static(const Scene& scene) const;

  /// Renders one frame into `out` (height rows of `step` >= width bytes): `background` with
  /// `dynamic` drawn over it where nearer, then gain and noise. Returns the number of pixels where
  /// a dynamic primitive is the visible surface.
  /// @throws std::invalid_argument if the layer's size is not the camera's or step < width.
  int render(const StaticLayer& background, const DynamicScene& dynamic, const FrameSpec& frame,
             std::uint8_t* out, std::size_t step);

  /// The number of pixels where a primitive of `dynamic` would be the visible surface over
  /// `background`, without shading or noise (for ground truth: when the person is in view).
  int count_visible(const StaticLayer& background, const DynamicScene& dynamic);

  /// gain(t) of the frame (see the file comment).
  double gain(const FrameSpec& frame) const;

 private:
  // Casts `dynamic` over depth_ (a copy of the background's depth) and marks the pixels it wins
  // in mask_; shades them into radiance_ if `shade`. Returns the number of marked pixels.
  int overlay(const StaticLayer& background, const DynamicScene& dynamic, bool shade);

  Sensor camera_;
  LightingParams lighting_;
  Eigen::Vector3d light_W_;
  // Per-frame work buffers, reused.
  std::vector<float> depth_;
  std::vector<float> radiance_;
  std::vector<std::int32_t> surface_;
  std::vector<std::uint8_t> mask_;
  // The pixel rectangle of the last overlay (inclusive; empty if u1 < u0).
  int rect_u0_ = 0;
  int rect_u1_ = -1;
  int rect_v0_ = 0;
  int rect_v1_ = -1;
};

}  // namespace apo::sensor_sim

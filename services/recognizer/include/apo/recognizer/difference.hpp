#pragma once

/// The difference range image of §IV-B: where the post capture of a task differs from its pre
/// capture by more than the sensor's noise, cut into connected regions. A region closer in the
/// post capture is where an object appeared (its new place); a region farther is where one
/// vanished (the place it left).

#include <cstdint>
#include <stdexcept>
#include <vector>

#include "apo/recognizer/fitter.hpp"

namespace apo::recognizer {

/// An input the recognizer cannot use (captures of different sizes or sensors, no returns at
/// all, ...). The message says what is wrong.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct DifferenceParams {
  /// A pixel changed if |z_post - z_pre| > k_sigma * sqrt(sigma(z_pre)^2 + sigma(z_post)^2) and
  /// above min_change_m.
  double k_sigma = 4.0;
  double min_change_m = 0.003;
  /// Radius [px] of the morphological opening that removes thin false changes along existing
  /// depth edges (lateral noise) and isolated noisy pixels; 0 turns it off.
  int opening_px = 1;
  /// Radius [px] of the closing that fills missing pixels inside a region; 0 turns it off.
  int closing_px = 2;
  /// Regions with fewer pixels are dropped.
  int min_region_px = 60;
  /// Half-size [px] of the window of the per-point normal estimate.
  int normal_radius_px = 5;
};

/// The per-pixel change classes of a pre/post pair, row-major like the captures.
struct ChangeMask {
  enum : std::uint8_t { kNone = 0, kAppeared = 1, kVanished = 2 };
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> label;
};

/// Checks that a capture is usable: positive size, depth_m of width * height values, positive
/// focal lengths, a depth range, and at least one return.
/// @throws InputError naming `what` and the problem.
void check_capture(const DepthImage& image, const char* what);

/// Checks that two captures come from the same sensor (intrinsics and pose) and image size.
/// @throws InputError.
void check_same_sensor(const DepthImage& pre, const DepthImage& post);

/// The thresholded, cleaned change mask of a pre/post pair (check_same_sensor first).
ChangeMask change_mask(const DepthImage& pre, const DepthImage& post, const DepthNoise& noise,
                       const DifferenceParams& params);

/// The connected regions of `mask` with at least min_region_px pixels: appeared ones with the
/// post capture's points, vanished ones with the pre capture's, each with per-point normals.
/// Sorted by kind (appeared first), then by size, largest first.
std::vector<Region> extract_regions(const ChangeMask& mask, const DepthImage& pre,
                                    const DepthImage& post, const DepthNoise& noise,
                                    const DifferenceParams& params);

/// The points of `pixels` in `image` (those with a return) as a Region of `kind`, with normals.
Region make_region(Region::Kind kind, const std::vector<int>& pixels, const DepthImage& image,
                   const DepthNoise& noise, int normal_radius_px);

/// Unit normals (towards the sensor) of `region`'s points by principal components of the
/// region's points within normal_radius_px pixels, the depth noise's share of the covariance
/// (sigma^2 along the ray) taken out, as it is of the order of the window's extent; zero where
/// fewer than 5 neighbours.
void estimate_normals(Region& region, const DepthImage& image, const DepthNoise& noise,
                      int normal_radius_px);

}  // namespace apo::recognizer

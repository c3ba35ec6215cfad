#pragma once

/// The motion measure of §IV-A: "the system can detect human intervention by monitoring the
/// brightness difference between consecutive images". Per frame: area-downsample (which also
/// averages the sensor noise away), log brightness through a lookup table, the difference to the
/// previous frame, minus its median (a global gain change, from flicker, drift or auto exposure,
/// is a constant offset in log brightness), and the fraction of downsampled pixels whose
/// remaining difference exceeds a threshold.

#include <cstdint>
#include <optional>

#include <opencv2/core.hpp>

namespace apo::segmenter {

struct MotionParams {
  /// Area-downsampling factor in both directions (640 x 480 / 8 = 80 x 60).
  int downsample = 8;
  /// A downsampled pixel changed if its brightness changed by more than this factor beyond the
  /// global change: |ln(I_k / I_k-1) - median| > ln(1 + pixel_threshold).
  double pixel_threshold = 0.08;
  /// Remove the global (median) log-brightness change before thresholding.
  bool compensate_gain = true;
};

class MotionMeter {
 public:
  /// @throws std::invalid_argument if downsample < 1 or pixel_threshold is not positive.
  explicit MotionMeter(MotionParams params = {});

  /// The fraction in [0, 1] of downsampled pixels that changed between the previous frame and
  /// `frame` (CV_8UC1, any step); nullopt for the first frame, after reset(), and when the size
  /// changes (the frame becomes the new reference).
  /// @throws std::invalid_argument if `frame` is empty, not CV_8UC1 or smaller than downsample.
  std::optional<double> update(const cv::Mat& frame);

  /// Forgets the reference frame (after a gap in the stream).
  void reset();

  /// The global log-brightness change removed from the last measure (ln of the gain ratio).
  double last_gain_log() const { return last_gain_log_; }

  const MotionParams& params() const { return params_; }

 private:
  MotionParams params_;
  cv::Mat lut_;      // 256 x 1 CV_16S: round(kLogScale * ln(1 + i))
  cv::Mat half_[2];  // intermediate halvings
  cv::Mat small_;    // downsampled frame, CV_8U
  cv::Mat log_[2];   // log brightness of the current and previous frame, CV_16S
  cv::Mat diff_;     // CV_16S
  int current_ = 0;
  bool has_reference_ = false;
  int threshold_units_ = 0;
  double last_gain_log_ = 0.0;
  std::vector<std::int32_t> histogram_;
};

}  // namespace apo::segmenter

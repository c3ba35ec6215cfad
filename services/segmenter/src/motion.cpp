#include "apo/segmenter/motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace apo::segmenter {
namespace {

// Log brightness in units of 1/256: ln(256) * 256 = 1420 fits int16 with room for differences.
constexpr double kLogScale = 256.0;
constexpr int kHistogramOffset = 2048;  // differences lie in [-1420, 1420]

}  // namespace

MotionMeter::MotionMeter(MotionParams params)
    : params_(params), histogram_(static_cast<std::size_t>(2 * kHistogramOffset)) {
  if (params_.downsample < 1) {
    throw std::invalid_argument("motion: downsample must be at least 1");
  }
  if (!(params_.pixel_threshold > 0.0)) {
    throw std::invalid_argument("motion: pixel_threshold must be positive");
  }
  lut_.create(1, 256, CV_16S);
  for (int i = 0; i < 256; ++i) {
    lut_.at<std::int16_t>(0, i) =
        static_cast<std::int16_t>(std::lround(kLogScale * std::log1p(static_cast<double>(i))));
  }
  threshold_units_ = static_cast<int>(std::lround(kLogScale * std::log1p(params_.pixel_threshold)));
}

void MotionMeter::reset() { has_reference_ = false; }

std::optional<double> MotionMeter::update(const cv::Mat& frame) {
  const int f = params_.downsample;
  if (frame.empty() || frame.type() != CV_8UC1 || frame.cols < f || frame.rows < f) {
    throw std::invalid_argument("motion: need a CV_8UC1 frame of at least " + std::to_string(f) +
                                " x " + std::to_string(f) + " pixels");
  }
  const cv::Size size(frame.cols / f, frame.rows / f);
  if (has_reference_ && log_[1 - current_].size() != size) {  // the previous frame's
    has_reference_ = false;
  }
  // Halving repeatedly is exact area averaging for a power-of-two factor and several times faster
  // than one large step (OpenCV's 2x area filter is vectorized); any rest is one more step.
  const cv::Mat* source = &frame;
  int rest = f;
  int which = 0;
  while (rest % 2 == 0) {
    cv::Mat& target = half_[which];
    cv::resize(*source, target, cv::Size(source->cols / 2, source->rows / 2), 0.0, 0.0,
               cv::INTER_AREA);
    source = &target;
    which = 1 - which;
    rest /= 2;
  }
  if (rest == 1 && source != &frame) {
    small_ = *source;
  } else {
    cv::resize(*source, small_, size, 0.0, 0.0, cv::INTER_AREA);
  }
  cv::Mat& now = log_[current_];
  cv::LUT(small_, lut_, now);
  const cv::Mat& before = log_[1 - current_];
  current_ = 1 - current_;
  if (!has_reference_) {
    has_reference_ = true;
    last_gain_log_ = 0.0;
    return std::nullopt;
  }
  cv::subtract(now, before, diff_, cv::noArray(), CV_16S);

  int offset = 0;
  if (params_.compensate_gain) {
    // Median of the differences from their histogram.
    std::fill(histogram_.begin(), histogram_.end(), 0);
    for (int r = 0; r < diff_.rows; ++r) {
      const auto* row = diff_.ptr<std::int16_t>(r);
      for (int c = 0; c < diff_.cols; ++c) {
        const int bin = row[c] + kHistogramOffset;
        ++histogram_[static_cast<std::size_t>(bin)];
      }
    }
    const std::int64_t half = (static_cast<std::int64_t>(diff_.total()) + 1) / 2;
    std::int64_t seen = 0;
    for (std::size_t b = 0; b < histogram_.size(); ++b) {
      seen += histogram_[b];
      if (seen >= half) {
        offset = static_cast<int>(b) - kHistogramOffset;
        break;
      }
    }
  }
  last_gain_log_ = offset / kLogScale;

  int changed = 0;
  for (int r = 0; r < diff_.rows; ++r) {
    const auto* row = diff_.ptr<std::int16_t>(r);
    for (int c = 0; c < diff_.cols; ++c) {
      changed += std::abs(row[c] - offset) > threshold_units_ ? 1 : 0;
    }
  }
  return static_cast<double>(changed) / static_cast<double>(diff_.total());
}

}  // namespace apo::segmenter

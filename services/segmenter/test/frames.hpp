#pragma once

// Synthetic mono8 frames for the segmenter's tests: a textured static background with seeded
// noise, a global gain, and a bright square (the "hand") where asked.

#include <cstdint>
#include <optional>

#include <opencv2/core.hpp>

namespace apo::segmenter::testing {

struct Square {
  int x = 0;
  int y = 0;
  int size = 80;
};

// A 640 x 480 frame: gradient background times `gain`, the square (gray 200) if given, plus
// Gaussian noise of `sigma` from `seed`.
inline cv::Mat synthetic_frame(std::uint64_t seed, double gain = 1.0,
                               std::optional<Square> square = std::nullopt, double sigma = 2.0) {
  cv::Mat f(480, 640, CV_32F);
  for (int r = 0; r < f.rows; ++r) {
    for (int c = 0; c < f.cols; ++c) {
      f.at<float>(r, c) = static_cast<float>(60.0 + 0.1 * c + 0.05 * r);
    }
  }
  if (square) {
    f(cv::Rect(square->x, square->y, square->size, square->size)).setTo(200.0F);
  }
  f *= gain;
  cv::Mat noise(f.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

}  // namespace apo::segmenter::testing

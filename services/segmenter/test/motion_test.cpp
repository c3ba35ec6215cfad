#include "apo/segmenter/motion.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "frames.hpp"

namespace apo::segmenter {
namespace {

using testing::Square;
using testing::synthetic_frame;

TEST(MotionMeterTest, FirstFrameHasNoMeasure) {
  MotionMeter meter;
  EXPECT_FALSE(meter.update(synthetic_frame(1)).has_value());
  EXPECT_TRUE(meter.update(synthetic_frame(2)).has_value());
}

// Sensor noise alone changes nothing: the area downsampling averages it away.
TEST(MotionMeterTest, NoiseIsNotMotion) {
  MotionMeter meter;
  meter.update(synthetic_frame(1, 1.0, std::nullopt, 4.0));
  for (std::uint64_t seed = 2; seed < 20; ++seed) {
    EXPECT_EQ(*meter.update(synthetic_frame(seed, 1.0, std::nullopt, 4.0)), 0.0);
  }
}

// A square moving by 80 px changes the blocks it leaves and enters: 2 x 10 x 10 of 80 x 60.
TEST(MotionMeterTest, MovingSquareChangesItsBlocks) {
  MotionMeter meter;
  meter.update(synthetic_frame(1, 1.0, Square{.x = 160, .y = 160}));
  const double m = *meter.update(synthetic_frame(2, 1.0, Square{.x = 240, .y = 160}));
  EXPECT_NEAR(m, 200.0 / 4800.0, 1e-9);
  // Appearing from nowhere: its 100 blocks.
  meter.reset();
  meter.update(synthetic_frame(3));
  EXPECT_NEAR(*meter.update(synthetic_frame(4, 1.0, Square{.x = 320, .y = 240})), 100.0 / 4800,
              1e-9);
}

// A global brightness change (flicker, drift, auto exposure) is not motion when compensated,
// and is everywhere when not.
TEST(MotionMeterTest, GainChangesAreCompensated) {
  MotionMeter meter;
  meter.update(synthetic_frame(1, 1.0));
  EXPECT_EQ(*meter.update(synthetic_frame(2, 1.15)), 0.0);
  EXPECT_NEAR(meter.last_gain_log(), std::log(1.15), 0.01);
  EXPECT_EQ(*meter.update(synthetic_frame(3, 0.9)), 0.0);
  // With the square moving under a gain change, the square is still found.
  meter.update(synthetic_frame(4, 1.0, Square{.x = 160, .y = 160}));
  EXPECT_NEAR(*meter.update(synthetic_frame(5, 1.1, Square{.x = 240, .y = 160})), 200.0 / 4800,
              5.0 / 4800);
  MotionMeter plain({.compensate_gain = false});
  plain.update(synthetic_frame(1, 1.0));
  EXPECT_GT(*plain.update(synthetic_frame(2, 1.15)), 0.9);
}

TEST(MotionMeterTest, SizeChangeRestartsTheReference) {
  MotionMeter meter;
  meter.update(synthetic_frame(1));
  cv::Mat small;
  cv::Mat(synthetic_frame(2))(cv::Rect(0, 0, 320, 240)).copyTo(small);
  EXPECT_FALSE(meter.update(small).has_value());
  EXPECT_TRUE(meter.update(small).has_value());
}

// Any downsampling factor and a strided view work.
TEST(MotionMeterTest, OtherFactorsAndStrides) {
  for (const int factor : {2, 4, 6, 16}) {
    MotionMeter meter({.downsample = factor});
    meter.update(synthetic_frame(1, 1.0, Square{.x = 160, .y = 160, .size = 96}));
    const double m = *meter.update(synthetic_frame(2, 1.0, Square{.x = 352, .y = 160, .size = 96}));
    EXPECT_NEAR(m, 2.0 * 96 * 96 / (640.0 * 480.0), 0.02) << factor;
  }
  cv::Mat wide(480, 700, CV_8UC1, cv::Scalar(0));
  synthetic_frame(1).copyTo(wide(cv::Rect(0, 0, 640, 480)));
  MotionMeter meter;
  meter.update(wide(cv::Rect(0, 0, 640, 480)));
  EXPECT_EQ(*meter.update(wide(cv::Rect(0, 0, 640, 480))), 0.0);
}

TEST(MotionMeterTest, RejectsBadInput) {
  EXPECT_THROW(MotionMeter({.downsample = 0}), std::invalid_argument);
  EXPECT_THROW(MotionMeter({.pixel_threshold = 0.0}), std::invalid_argument);
  MotionMeter meter;
  EXPECT_THROW(meter.update(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(meter.update(cv::Mat(480, 640, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(meter.update(cv::Mat(4, 4, CV_8UC1)), std::invalid_argument);
}

}  // namespace
}  // namespace apo::segmenter

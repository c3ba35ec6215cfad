#include "apo/sensor_sim/clock.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

namespace apo::sensor_sim {
namespace {

ScenarioClock paper() {
  return {.scenario = "paper",
          .frame_rate_hz = 30.0,
          .time_scale = 2.0,
          .seed = 1,
          .start_ns = 1'000'000'000'000ULL,
          .next_frame = 42};
}

TEST(ScenarioClockTest, CapturesShowTheTimeOfTheirRequest) {
  const ScenarioClock c = paper();
  EXPECT_DOUBLE_EQ(c.capture_time_s(c.start_ns + 3'500'000'000ULL, 10.0), 3.5);
  EXPECT_DOUBLE_EQ(c.capture_time_s(c.start_ns + 30'000'000'000ULL, 10.0), 10.0);  // not ahead
  EXPECT_DOUBLE_EQ(c.capture_time_s(0, 7.0), 7.0);  // no stamp: the latest frame
}

TEST(ScenarioClockTest, JsonRoundTripAndSamePlay) {
  const ScenarioClock c = paper();
  const ScenarioClock back = clock_from_json(clock_to_json(c));
  EXPECT_EQ(back.start_ns, c.start_ns);
  EXPECT_EQ(back.next_frame, 42U);
  EXPECT_TRUE(back.same_play(c));
  ScenarioClock other = c;
  other.scenario = "corner";
  EXPECT_FALSE(other.same_play(c));
  other = c;
  other.time_scale = 1.0;
  EXPECT_FALSE(other.same_play(c));
  other = c;
  other.repeat = 3;  // another number of passes is another play
  EXPECT_FALSE(other.same_play(c));
  EXPECT_EQ(clock_from_json(clock_to_json(other)).repeat, 3);
  nlohmann::json j = clock_to_json(c);
  j.erase("repeat");  // a state written before repeats existed: one pass
  EXPECT_EQ(clock_from_json(j).repeat, 1);
  j["repeat"] = 0;
  EXPECT_THROW(clock_from_json(j), std::invalid_argument);
  j = clock_to_json(c);
  j.erase("start_ns");
  EXPECT_THROW(clock_from_json(j), std::invalid_argument);
  j = clock_to_json(c);
  j["frame_rate_hz"] = 0;
  EXPECT_THROW(clock_from_json(j), std::invalid_argument);
  EXPECT_THROW(clock_from_json(nlohmann::json::array()), std::invalid_argument);
}

}  // namespace
}  // namespace apo::sensor_sim

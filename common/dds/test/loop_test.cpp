#include "apo/dds/loop.hpp"

#include <chrono>
#include <stdexcept>

#include <gtest/gtest.h>

#include "apo/dds/writer.hpp"
#include "apo/msg/testing/samples.hpp"
#include "test_domain.hpp"

namespace apo::dds {
namespace {

using namespace std::chrono_literals;
using msg::testing::sample;

TEST(LoopTest, DispatchesSamplesOnTheLoopThread) {
  Participant p("loop_test", DdsOptions{.domain_id = testing::test_domain()});
  Writer<msg::SegmentEvent> w(p, kSegmentEvent);
  Reader<msg::SegmentEvent> r(p, kSegmentEvent);
  Loop loop(&p.health());
  std::vector<std::uint64_t> seen;
  const auto loop_thread = std::this_thread::get_id();
  bool on_loop_thread = true;
  loop.on(r, [&](msg::SegmentEvent& e) {
    on_loop_thread = on_loop_thread && std::this_thread::get_id() == loop_thread;
    seen.push_back(e.segment_id());
  });
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  for (std::uint64_t id = 1; id <= 3; ++id) {
    msg::SegmentEvent e = sample<msg::SegmentEvent>();
    e.segment_id(id);
    e.header().segment_id(id);
    w.write(e);
  }
  EXPECT_TRUE(loop.run_until([&] { return seen.size() == 3; }, 5s));
  EXPECT_TRUE(on_loop_thread);
}

TEST(LoopTest, TimersFireAndHandlerErrorsAreRecordedNotFatal) {
  Health health;
  Loop loop(&health);
  int ticks = 0;
  loop.every(10ms, [&] {
    ++ticks;
    if (ticks == 2) {
      throw std::runtime_error("boom");
    }
  });
  EXPECT_TRUE(loop.run_until([&] { return ticks >= 4; }, 5s));
  EXPECT_EQ(health.snapshot().last_error, "timer: boom");
}

TEST(LoopTest, StopFromAnotherThreadEndsRun) {
  Loop loop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(20ms);
    loop.stop();
  });
  const auto start = std::chrono::steady_clock::now();
  loop.run();
  stopper.join();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 2s);
}

}  // namespace
}  // namespace apo::dds

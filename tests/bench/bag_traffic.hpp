#pragma once

// The traffic of a running pipeline, for the recorder benchmarks: 640x480 camera frames at 30 Hz,
// the heartbeats of seven services at 4 Hz, and every 10 s one assembly task with its segment
// events, capture request, 640x480 range image, world models, transition, plan and result. The
// same schedule drives live publishing and synthetic recordings.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "apo/msg/testing/samples.hpp"
#include "apo/msg/types.hpp"

namespace apo::bench {

enum class Kind {
  kImage,
  kStatus,
  kSegmentStarted,
  kSegmentEnded,
  kCaptureRequest,
  kRange,
  kWorldPre,
  kWorldPost,
  kTransition,
  kPlan,
  kResult
};

struct Event {
  double t_s;
  Kind kind;
  std::uint64_t index;  // frame index, heartbeat number or segment id
  int service = 0;      // for heartbeats
};

inline constexpr int kServices = 7;
inline constexpr double kFrameRateHz = 30.0;
inline constexpr double kHeartbeatHz = 4.0;
inline constexpr double kTaskPeriodS = 10.0;

/// Every event of the first `seconds`, in time order.
inline std::vector<Event> schedule(double seconds) {
  std::vector<Event> events;
  for (std::uint64_t k = 0; k / kFrameRateHz < seconds; ++k) {
    events.push_back({static_cast<double>(k) / kFrameRateHz, Kind::kImage, k});
  }
  for (int s = 0; s < kServices; ++s) {
    for (std::uint64_t k = 0;; ++k) {
      const double t = (static_cast<double>(k) + s / double(kServices)) / kHeartbeatHz;
      if (t >= seconds) {
        break;
      }
      events.push_back({t, Kind::kStatus, k, s});
    }
  }
  const std::pair<double, Kind> task[] = {
      {0.5, Kind::kSegmentStarted}, {0.6, Kind::kWorldPre}, {3.0, Kind::kSegmentEnded},
      {3.1, Kind::kCaptureRequest}, {3.4, Kind::kRange},    {4.0, Kind::kWorldPost},
      {4.3, Kind::kTransition},     {4.6, Kind::kPlan},     {7.0, Kind::kResult}};
  for (std::uint64_t segment = 1; (segment - 1) * kTaskPeriodS < seconds; ++segment) {
    for (const auto& [dt, kind] : task) {
      const double t = static_cast<double>(segment - 1) * kTaskPeriodS + dt;
      if (t < seconds) {
        events.push_back({t, kind, segment});
      }
    }
  }
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
  return events;
}

/// Camera frames: a table, a few blocks and a moving hand-like blob of constant brightness, with
/// a few levels of sensor noise (zstd keeps about a third of them, as of a real scene).
class Frames {
 public:
  Frames() {
    std::mt19937 rng(42);
    for (int f = 0; f < 8; ++f) {
      msg::Image m = msg::testing::sample<msg::Image>();
      m.width(640);
      m.height(480);
      m.step(640);
      m.data().resize(640 * 480);
      for (std::size_t i = 0; i < m.data().size(); ++i) {
        const int x = static_cast<int>(i % 640);
        const int y = static_cast<int>(i / 640);
        int base = y > 300 ? 90 : 40;                                    // table, background
        base = (x > 200 && x < 280 && y > 240 && y < 300) ? 170 : base;  // a block
        base = (x > 380 && x < 500 && y > 200 && y < 300) ? 140 : base;  // the castle
        const int hx = 100 + 40 * f;
        base = (x > hx && x < hx + 90 && y > 120 && y < 260) ? 200 : base;  // the hand
        m.data()[i] = static_cast<std::uint8_t>(base + static_cast<int>(rng() % 6));
      }
      frames_.push_back(std::move(m));
    }
  }
  msg::Image& frame(std::uint64_t index, std::uint64_t stamp_ns) {
    msg::Image& m = frames_[index % frames_.size()];
    m.frame_index(index);
    m.header().stamp_ns(stamp_ns);
    m.header().sequence_number(index + 1);
    return m;
  }

 private:
  std::vector<msg::Image> frames_;
};

inline msg::RangeImage range_image(std::uint64_t segment, std::uint64_t stamp_ns) {
  msg::RangeImage m = msg::testing::sample<msg::RangeImage>();
  m.header().segment_id(segment);
  m.header().stamp_ns(stamp_ns);
  m.capture_id(segment);
  m.intrinsics().width(640);
  m.intrinsics().height(480);
  m.intrinsics().cx(319.5);
  m.intrinsics().cy(239.5);
  m.intrinsics().fx(525.0);
  m.intrinsics().fy(525.0);
  m.depth_m().resize(640 * 480);
  for (std::size_t i = 0; i < m.depth_m().size(); ++i) {
    m.depth_m()[i] = 0.8f + 0.0001f * static_cast<float>(i % 640);
  }
  return m;
}

template <class T>
T with_segment(T m, std::uint64_t segment, std::uint64_t stamp_ns) {
  m.segment_id(segment);
  m.header().segment_id(segment);
  m.header().stamp_ns(stamp_ns);
  m.header().sequence_number(segment);
  return m;
}

inline msg::SegmentEvent segment_event(std::uint64_t segment, bool started, std::uint64_t stamp) {
  msg::SegmentEvent m = with_segment(msg::testing::sample<msg::SegmentEvent>(), segment, stamp);
  m.kind(started ? msg::SEGMENT_TASK_STARTED : msg::SEGMENT_TASK_ENDED);
  return m;
}

inline msg::WorldModel world(std::uint64_t segment, bool post, std::uint64_t stamp) {
  msg::WorldModel m = with_segment(msg::testing::sample<msg::WorldModel>(), segment, stamp);
  m.phase(post ? msg::WORLD_POST : msg::WORLD_PRE);
  return m;
}

inline msg::ServiceStatus status(int service, std::uint64_t beat, std::uint64_t stamp) {
  msg::ServiceStatus m = msg::testing::sample<msg::ServiceStatus>();
  m.service("service-" + std::to_string(service));
  m.pid(1000 + service);
  m.header().stamp_ns(stamp);
  m.header().sequence_number(beat + 1);
  return m;
}

inline msg::CaptureRequest capture_request(std::uint64_t segment, std::uint64_t stamp) {
  msg::CaptureRequest m = msg::testing::sample<msg::CaptureRequest>();
  m.header().segment_id(segment);
  m.header().stamp_ns(stamp);
  m.capture_id(segment);
  return m;
}

}  // namespace apo::bench

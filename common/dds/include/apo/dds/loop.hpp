#pragma once

/// The one thread that owns a service's state: a WaitSet over the service's readers plus periodic
/// timers. Handlers run on the loop's thread only, never in middleware callbacks. An exception
/// escaping a handler is logged and recorded as the service's last error; the loop keeps running.

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"

namespace apo::dds {

class Loop {
 public:
  using Clock = std::chrono::steady_clock;

  /// health (optional) receives handler errors.
  explicit Loop(Health* health = nullptr);
  ~Loop();
  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;

  /// Calls handler(T& sample) for every valid sample that arrives on `reader`. The sample lives in
  /// a buffer the loop reuses for the next one: the handler may move from it. The reader must
  /// outlive the loop.
  template <msg::Message T, class F>
  void on(Reader<T>& reader, F handler) {
    add_condition(reader.condition(),
                  [&reader, handler = std::move(handler), buffer = T()]() mutable {
                    while (reader.take(buffer)) {
                      handler(buffer);
                    }
                  });
  }

  /// Calls f every `period`, first after one period.
  void every(std::chrono::nanoseconds period, std::function<void()> f);

  /// Makes run() return soon. Thread-safe (not async-signal-safe: signals go through
  /// service_main's signal thread).
  void stop();
  bool stopped() const { return stop_requested_.load(); }

  /// Dispatches until stop().
  void run();

  /// Dispatches until pred() holds or `timeout` passed; returns pred(). For tools and tests.
  bool run_until(const std::function<bool()>& pred, std::chrono::nanoseconds timeout);

 private:
  struct Entry {
    eprosima::fastdds::dds::Condition* condition;
    std::function<void()> drain;
  };
  struct Timer {
    std::chrono::nanoseconds period;
    Clock::time_point next;
    std::function<void()> f;
  };

  void add_condition(eprosima::fastdds::dds::Condition& condition, std::function<void()> drain);
  // Waits once (at most until `deadline` or the next timer) and dispatches what is ready.
  void spin_once(Clock::time_point deadline);
  void guarded(const std::function<void()>& f, const char* what);

  Health* health_;
  eprosima::fastdds::dds::WaitSet wait_set_;
  eprosima::fastdds::dds::GuardCondition stop_guard_;
  std::vector<Entry> entries_;
  std::vector<Timer> timers_;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace apo::dds

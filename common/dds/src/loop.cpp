#include "apo/dds/loop.hpp"

#include <algorithm>
#include <exception>
#include <iostream>

namespace apo::dds {

namespace fdds = eprosima::fastdds::dds;

Loop::Loop(Health* health) : health_(health) { wait_set_.attach_condition(stop_guard_); }

Loop::~Loop() {
  for (const Entry& e : entries_) {
    wait_set_.detach_condition(*e.condition);
  }
  wait_set_.detach_condition(stop_guard_);
}

void Loop::add_condition(fdds::Condition& condition, std::function<void()> drain) {
  wait_set_.attach_condition(condition);
  entries_.push_back({&condition, std::move(drain)});
}

void Loop::every(std::chrono::nanoseconds period, std::function<void()> f) {
  timers_.push_back({period, Clock::now() + period, std::move(f)});
}

void Loop::stop() {
  stop_requested_.store(true);
  stop_guard_.set_trigger_value(true);
}

void Loop::guarded(const std::function<void()>& f, const char* what) {
  try {
    f();
  } catch (const std::exception& e) {
    const std::string error = std::string(what) + ": " + e.what();
    std::cerr << "[error] " << error << '\n';
    if (health_ != nullptr) {
      health_->record_error(error);
    }
  }
}

void Loop::spin_once(Clock::time_point deadline) {
  for (const Timer& t : timers_) {
    deadline = std::min(deadline, t.next);
  }
  const auto wait = std::max(deadline - Clock::now(), Clock::duration::zero());
  const double wait_s = std::chrono::duration<double>(wait).count();
  fdds::ConditionSeq triggered;
  wait_set_.wait(triggered, eprosima::fastrtps::Duration_t(wait_s));
  for (fdds::Condition* c : triggered) {
    for (Entry& e : entries_) {
      if (e.condition == c) {
        guarded(e.drain, "handler");
      }
    }
  }
  const auto now = Clock::now();
  for (Timer& t : timers_) {
    if (now >= t.next) {
      // Skip missed periods instead of bursting to catch up.
      while (t.next <= now) {
        t.next += t.period;
      }
      guarded(t.f, "timer");
    }
  }
}

void Loop::run() {
  while (!stopped()) {
    spin_once(Clock::now() + std::chrono::seconds(1));
  }
}

bool Loop::run_until(const std::function<bool()>& pred, std::chrono::nanoseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!pred()) {
    if (stopped() || Clock::now() >= deadline) {
      return pred();
    }
    spin_once(deadline);
  }
  return true;
}

}  // namespace apo::dds

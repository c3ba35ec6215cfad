#pragma once

// For the node tests: this process's own DDS domain, and bounded waits on a condition.

#include <unistd.h>

#include <chrono>
#include <functional>
#include <thread>

namespace apo::recorder::testing {

/// A domain id of this test process's own (ctest runs each test case in its own process).
inline int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

/// Polls `condition` every millisecond until it holds or `timeout` passes (DDS matching and
/// delivery have no event a test could wait on here); returns whether it held.
inline bool eventually(const std::function<bool()>& condition,
                       std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace apo::recorder::testing

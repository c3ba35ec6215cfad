#pragma once

// A DDS domain id for this test process that no other test process holding one of these has:
// tests/support's test_domain() (1 + pid % 200) is the first candidate, and a lock file per
// domain under /tmp settles the collisions that pid % 200 has when many processes are spawned
// (seen with ctest -j3 --repeat: two status tests on one domain saw each other's stages). The
// lock is held until the process exits.

#include <fcntl.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

#include <sys/file.h>

#include "process.hpp"

namespace apo::testing {

inline int claimed_domain() {
  static const int domain = [] {
    const int first = test_domain();
    for (int i = 0; i < 200; ++i) {
      const int candidate = 1 + (first - 1 + i) % 200;
      const std::string path = "/tmp/apo-test-domain-" + std::to_string(candidate) + ".lock";
      const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) {
        return candidate;  // fd stays open: the lock lasts as long as this process
      }
      if (fd >= 0) {
        ::close(fd);
      }
    }
    throw std::runtime_error("no free test domain");
  }();
  return domain;
}

}  // namespace apo::testing

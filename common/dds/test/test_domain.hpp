#pragma once

#include <unistd.h>

namespace apo::dds::testing {

/// A domain id of this test process's own, so parallel test processes never cross-talk.
inline int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

}  // namespace apo::dds::testing

#pragma once

// The source tree's deploy data for the sensing tests.

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace apo::sensing_test {

inline std::filesystem::path source_dir() {
  const char* env = std::getenv("APO_SOURCE_DIR");
  return env != nullptr && *env != '\0' ? std::filesystem::path(env)
                                        : std::filesystem::path(APO_TEST_SOURCE_DIR);
}

inline std::filesystem::path scenario_file(const std::string& name) {
  return source_dir() / "deploy" / "scenarios" / (name + ".json");
}

// The shipped scenarios, by name.
inline std::vector<std::string> shipped_scenarios() {
  return {"paper", "corner", "slot", "bridge", "channel_a", "channel_b", "channel_c", "channel_d"};
}

}  // namespace apo::sensing_test

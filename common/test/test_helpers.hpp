#pragma once

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "temp_dir.hpp"

namespace apo::test {

using apo::testing::TempDir;

// The repository root: $APO_SOURCE_DIR under ctest, else the path baked in at build time.
inline std::filesystem::path source_dir() {
  if (const char* dir = std::getenv("APO_SOURCE_DIR"); dir != nullptr && *dir != '\0') {
    return dir;
  }
  return APO_COMMON_TEST_SOURCE_DIR;
}

inline std::filesystem::path models_dir() { return source_dir() / "deploy" / "models"; }

inline std::filesystem::path paper_workcell() {
  return source_dir() / "deploy" / "workcells" / "paper.json";
}

// The shipped model file `name` (e.g. "stick") as JSON, for tests that break it.
inline nlohmann::json model_json(const std::string& name) {
  std::ifstream in(models_dir() / (name + ".json"));
  return nlohmann::json::parse(in);
}

// The what() of the Exception `f` throws; fails the test if it throws nothing or something else.
template <typename Exception, typename F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const Exception& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a different exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

}  // namespace apo::test

// apo demo: the paper's demonstration through the whole pipeline. It runs the stages that exist
// and names the ones that do not yet, instead of pretending.

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"

namespace apo::cli {
namespace {

struct Stage {
  const char* executable;
  const char* role;
};

// The process graph of DESIGN.md, in pipeline order.
const std::vector<Stage> kStages = {
    {"apo-sensor-sim", "camera and range finder simulator (§IV-A, §IV-B)"},
    {"apo-segmenter", "temporal segmentation (§IV-A)"},
    {"apo-recognizer-pcl", "object recognition from range data (§IV-B)"},
    {"apo-relation-classifier", "contact faces, assembly relations, transitions (§III-B, §IV-C)"},
    {"apo-planner", "task models and their instantiation (§III-D, §IV-D)"},
    {"apo-executor", "Bullet executor and verification (§IV-D)"},
};

std::filesystem::path bin_dir() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path(".") : self.parent_path();
}

}  // namespace

int demo_command(int argc, char** argv) {
  const std::string scenario = argc > 1 ? argv[1] : "paper";
  const auto dir = bin_dir();
  std::vector<const Stage*> missing;
  std::cout << "apo demo: scenario '" << scenario << "'\n";
  for (const Stage& s : kStages) {
    const bool present = access((dir / s.executable).c_str(), X_OK) == 0;
    std::cout << "  " << (present ? "[built]   " : "[missing] ") << s.executable << "  " << s.role
              << "\n";
    if (!present) {
      missing.push_back(&s);
    }
  }
  if (!missing.empty()) {
    std::cout << "apo demo: " << missing.size() << " of " << kStages.size()
              << " pipeline stages are not implemented yet, so the demonstration cannot run end "
                 "to end.\n"
                 "  What runs today: the platform (topics, QoS, heartbeats, launcher, CLI); try\n"
                 "  `apo status`, `apo topic list` and the test suite.\n";
    return 1;
  }
  std::cout << "apo demo: all stages are built, but the end-to-end driver (issue: executor and "
               "closed loop) is not implemented yet.\n";
  return 1;
}

}  // namespace apo::cli

#pragma once

// Shared helpers of the sensor simulator's tests: the source tree's deploy data, simple box
// models and a downward-looking sensor like the paper workcell's.

#include <cstdlib>
#include <filesystem>
#include <string>

#include <Eigen/Geometry>

#include "apo/common/model_library.hpp"
#include "apo/common/polyhedron.hpp"
#include "apo/common/workcell.hpp"

namespace apo::sensor_sim::testing {

inline std::filesystem::path source_dir() {
  const char* env = std::getenv("APO_SOURCE_DIR");
  return env != nullptr && *env != '\0' ? std::filesystem::path(env)
                                        : std::filesystem::path(APO_TEST_SOURCE_DIR);
}

inline std::filesystem::path deploy_dir() { return source_dir() / "deploy"; }
inline std::filesystem::path scenario_file(const std::string& name) {
  return deploy_dir() / "scenarios" / (name + ".json");
}

constexpr double kPi = 3.14159265358979323846;

// A box model [min, max] with one convex part.
inline ObjectModel box_model(const std::string& id, const Eigen::Vector3d& min,
                             const Eigen::Vector3d& max, double albedo = 0.5) {
  ObjectModel m;
  m.id = id;
  m.description = "test box";
  m.shape = make_box(min, max);
  m.convex_parts.push_back(make_box_part("box", min, max));
  m.mass_kg = 1.0;
  m.albedo = albedo;
  return m;
}

// A slab whose top face is z = 0 in its frame (like the work table), 2 x 2 m.
inline ObjectModel slab_model(double albedo = 0.3) {
  return box_model("slab", {-1.0, -1.0, -0.05}, {1.0, 1.0, 0.0}, albedo);
}

// The paper workcell's sensor: 640 x 480, f = 800 px, at (0, 0, height) looking straight down.
inline Sensor down_sensor(double height_m = 0.8) {
  Sensor s;
  s.intrinsics = {.width = 640, .height = 480, .fx = 800, .fy = 800, .cx = 319.5, .cy = 239.5};
  s.X_WS = make_pose({0, 0, height_m}, Eigen::Quaterniond(0, 1, 0, 0));
  s.min_range_m = 0.3;
  s.max_range_m = 2.0;
  return s;
}

}  // namespace apo::sensor_sim::testing

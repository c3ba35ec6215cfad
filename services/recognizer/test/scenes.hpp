#pragma once

// Test scenes for the recognizer: the shipped models and workcells, range captures rendered by
// the simulator's range finder (with its noise model), and helpers to place objects.

#include <cstdlib>
#include <filesystem>
#include <string>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/recognizer/fitter.hpp"
#include "apo/sensor_sim/range_renderer.hpp"
#include "apo/sensor_sim/scene.hpp"

namespace apo::recognizer::testing {

inline std::filesystem::path source_dir() {
  if (const char* s = std::getenv("APO_SOURCE_DIR")) {
    return s;
  }
  return APO_TEST_SOURCE_DIR;
}

inline std::filesystem::path deploy_dir() { return source_dir() / "deploy"; }

inline const ModelLibrary& models() {
  static const ModelLibrary library = ModelLibrary::load_directory(deploy_dir() / "models");
  return library;
}

inline const Workcell& paper_workcell() {
  static const Workcell w = Workcell::load(deploy_dir() / "workcells" / "paper.json", models());
  return w;
}

inline const Workcell& kit_workcell() {
  static const Workcell w = Workcell::load(deploy_dir() / "workcells" / "kit.json", models());
  return w;
}

inline DepthImage to_depth_image(const sensor_sim::RangeImageData& r) {
  DepthImage d;
  d.intrinsics = r.intrinsics;
  d.X_WS = r.X_WS;
  d.min_depth_m = r.min_depth_m;
  d.max_depth_m = r.max_depth_m;
  d.depth_m = r.depth_m;
  return d;
}

/// The range capture of `world` by the workcell's range finder: with the default noise model
/// (seeded), or clean.
inline DepthImage capture(const WorldModel& world, const Workcell& workcell, std::uint64_t seed,
                          bool noisy = true) {
  const sensor_sim::Scene scene = sensor_sim::Scene::from_world_model(world, models());
  return to_depth_image(sensor_sim::render_range(
      scene, workcell.range_sensor,
      noisy ? sensor_sim::NoiseParams{} : sensor_sim::NoiseParams::none(), seed));
}

/// `world` with `instance_id` moved to X_WO.
inline WorldModel moved(WorldModel world, const std::string& instance_id, const Pose& X_WO) {
  world.find(instance_id)->X_WO = X_WO;
  return world;
}

inline Pose at(double x, double y, double z, double yaw_rad = 0.0) {
  return make_pose_rpy({x, y, z}, 0.0, 0.0, yaw_rad);
}

}  // namespace apo::recognizer::testing

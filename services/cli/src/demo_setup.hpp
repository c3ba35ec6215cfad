#pragma once

// Preparing a run of `apo demo`: the scenario, a private run directory, and the launch file's
// services adapted to the scenario (services/cli/README.md, "apo demo"):
//  - every service whose config (--config FILE) has a "workcell" or "model_directory" key gets a
//    copy of it in the run directory naming the scenario's workcell and model directory (the
//    shipped scenarios use two workcells), with every other relative path made absolute;
//  - the simulator's copy plays the scenario at the requested time scale, its loop as many times
//    as asked (--repeat), and it writes its ground truth into the run directory (--ground-truth);
//  - no service is restarted: a stage that ends is an error of the demo.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "apo/launch/launch_file.hpp"
#include "apo/sensor_sim/scenario.hpp"
#include "apo/sensor_sim/simulator.hpp"

namespace apo::cli {

struct DemoSetupOptions {
  std::string scenario = "paper";  ///< a shipped scenario's name, or a scenario file
  std::string recognizer = "pcl";  ///< $APO_RECOGNIZER for the launch file
  int domain_id = 0;
  std::string profile_file;  ///< empty: the launch file's default (the loopback profile)
  double time_scale = 1.0;
  /// How many times the scenario's loop is played (`--repeat`; > 1 needs a cyclic scenario).
  int repeat = 1;
  std::filesystem::path launch_file;  ///< empty: launch/pipeline.json of deploy_directory()
  /// The stages' restart policy (`--restart`); never by default, so that a crash fails the demo.
  launch::RestartPolicy restart = launch::RestartPolicy::kNever;
};

struct DemoSetup {
  std::filesystem::path scenario_file;
  sensor_sim::Scenario scenario;
  std::filesystem::path run_directory;
  std::filesystem::path truth_file;
  std::filesystem::path log_file;
  launch::LaunchFile launch;
  std::string simulator_service;  ///< the name of the apo-sensor-sim service
  /// The scenario's tasks in time, with its loop repeated (at the simulator's frame rate).
  sensor_sim::Playback playback;
  /// Simulated length of the play [s]: every task's phases (of every pass) plus the quiet end.
  double scenario_duration_s = 0.0;
  /// The tasks of every pass.
  std::size_t task_count() const { return playback.task_count(); }
};

/// Where the launch files and scenarios are: `<prefix>/share/apo` for an installed `apo`
/// (`../share/apo` from its own binary, if it holds launch/pipeline.json), else the `deploy/`
/// folder of `$APO_SOURCE_DIR` in `environment` (the source tree it was built from).
std::filesystem::path deploy_directory(const launch::Environment& environment);

/// The file of scenario `name_or_path`: a path if it contains '/' or ends in ".json", else
/// `<deploy>/scenarios/<name>.json` (`deploy`: deploy_directory()).
/// @throws std::invalid_argument naming the shipped scenarios if there is no such file.
std::filesystem::path resolve_scenario(const std::string& name_or_path,
                                       const std::filesystem::path& deploy);

/// Loads the scenario and the launch file and writes the adapted configs into a new run
/// directory (under $TMPDIR, else /tmp).
/// @throws std::invalid_argument for an unknown scenario, recognizer, a repeat of a scenario that
/// is not cyclic or a launch file without apo-sensor-sim; ParamError for an invalid scenario or
/// config; launch::LaunchFileError for a malformed launch file or a program that cannot be found;
/// std::runtime_error otherwise.
DemoSetup prepare_demo(const DemoSetupOptions& options);

}  // namespace apo::cli

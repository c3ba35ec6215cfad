#include "demo_setup.hpp"

#include <stdlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "apo/common/params.hpp"
#include "apo/launch/supervisor.hpp"

namespace apo::cli {
namespace {

namespace fs = std::filesystem;

// An installed `apo` finds the launch files and scenarios here from its own directory
// (<prefix>/bin -> <prefix>/share/apo; deploy/CMakeLists.txt installs them there).
constexpr const char* kInstalledDataFromBin = "../share/apo";

fs::path make_run_directory() {
  const char* tmp = std::getenv("TMPDIR");
  const fs::path base = tmp != nullptr && *tmp != '\0' ? fs::path(tmp) : fs::path("/tmp");
  std::string pattern = (base / "apo-demo-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("cannot create a run directory in " + base.string() + ": " +
                             std::strerror(errno));
  }
  return pattern;
}

// A relative path string of a config names a file or folder next to the config; the copy in the
// run directory must name it absolutely. Strings that name nothing there are left alone.
void absolutize_paths(nlohmann::json& j, const fs::path& config_directory) {
  if (j.is_object() || j.is_array()) {
    for (auto& item : j) {
      absolutize_paths(item, config_directory);
    }
    return;
  }
  if (!j.is_string()) {
    return;
  }
  const std::string text = j.get<std::string>();
  const fs::path p(text);
  const bool looks_like_path = text.find('/') != std::string::npos || p.has_extension();
  std::error_code ec;
  if (!text.empty() && p.is_relative() && looks_like_path && fs::exists(config_directory / p, ec)) {
    j = (config_directory / p).lexically_normal().string();
  }
}

std::string file_name(const std::string& service) {
  std::string name;
  for (const char c : service) {
    name += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  }
  return name + ".json";
}

// Points one service at the scenario: its config copied into the run directory with the
// scenario's workcell and models (and, for the simulator, the scenario, the time scale and the
// ground truth file); restarted as --restart says, with its state in the run directory.
void adapt_service(launch::ServiceSpec& spec, const DemoSetupOptions& options, DemoSetup& setup,
                   const fs::path& workcell, const fs::path& models) {
  spec.restart = options.restart;
  spec.environment.emplace_back("STATE_DIRECTORY", (setup.run_directory / "state").string());
  const bool simulator = fs::path(spec.command.at(0)).filename() == "apo-sensor-sim";
  // The index of the config file's argument, 0 if there is none.
  std::size_t config_at = 0;
  for (std::size_t i = 1; i < spec.command.size(); ++i) {
    if (spec.command[i] == "--config") {
      if (i + 1 == spec.command.size()) {
        throw std::invalid_argument(setup.launch.path.string() + ": " + spec.key +
                                    ".command: --config without a file");
      }
      config_at = i + 1;
    }
  }
  nlohmann::json config = nlohmann::json::object();
  fs::path config_directory = fs::current_path();
  if (config_at != 0) {
    const fs::path original = fs::absolute(spec.command[config_at]);
    config = load_json_file(original);
    config_directory = original.parent_path();
  }
  if (!config.is_object()) {
    throw std::invalid_argument(spec.name + ": its config is not a JSON object");
  }
  const bool scene_data = config.contains("workcell") || config.contains("model_directory");
  if (!simulator && !scene_data) {
    return;  // this stage does not load the scene: its config stays as it is
  }
  absolutize_paths(config, config_directory);
  if (config.contains("workcell")) {
    config["workcell"] = workcell.string();
  }
  if (config.contains("model_directory")) {
    config["model_directory"] = models.string();
  }
  if (simulator) {
    setup.simulator_service = spec.name;
    config["scenario"] = setup.scenario_file.string();
    config["time_scale"] = options.time_scale;
    config["repeat"] = options.repeat;
    const nlohmann::json* rate =
        config.contains("frame_rate_hz") ? &config["frame_rate_hz"] : nullptr;
    setup.playback = sensor_sim::make_playback(
        setup.scenario, rate != nullptr && rate->is_number() ? rate->get<double>() : 30.0,
        options.repeat);
    setup.scenario_duration_s = setup.playback.duration_s;
    config.erase("ground_truth_file");  // --ground-truth below
    spec.command.insert(spec.command.end(), {"--ground-truth", setup.truth_file.string()});
  }
  const fs::path copy = setup.run_directory / file_name(spec.name);
  std::ofstream out(copy);
  out << config.dump(2) << '\n';
  if (!out) {
    throw std::runtime_error("cannot write " + copy.string());
  }
  if (config_at != 0) {
    spec.command[config_at] = copy.string();
  } else {
    spec.command.insert(spec.command.begin() + 1, {"--config", copy.string()});
  }
}

}  // namespace

fs::path deploy_directory(const launch::Environment& environment) {
  std::error_code ec;
  const fs::path bin = fs::read_symlink("/proc/self/exe", ec).parent_path();
  const fs::path installed = bin / kInstalledDataFromBin;
  if (!ec && fs::is_regular_file(installed / "launch" / "pipeline.json", ec)) {
    return installed.lexically_normal();
  }
  return fs::path(environment.at("APO_SOURCE_DIR")) / "deploy";
}

fs::path resolve_scenario(const std::string& name_or_path, const fs::path& deploy) {
  const bool is_path =
      name_or_path.find('/') != std::string::npos || name_or_path.ends_with(".json");
  const fs::path directory = deploy / "scenarios";
  const fs::path file = is_path ? fs::path(name_or_path) : directory / (name_or_path + ".json");
  std::error_code ec;
  if (fs::is_regular_file(file, ec)) {
    return fs::absolute(file).lexically_normal();
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(directory, ec)) {
    if (entry.path().extension() == ".json") {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  std::string shipped;
  for (const std::string& name : names) {
    shipped += (shipped.empty() ? "" : ", ") + name;
  }
  throw std::invalid_argument("no scenario '" + name_or_path + "' (" + file.string() +
                              " does not exist; shipped: " + shipped + ")");
}

DemoSetup prepare_demo(const DemoSetupOptions& options) {
  launch::Environment environment = launch::launch_environment();
  const fs::path deploy = deploy_directory(environment);
  DemoSetup setup;
  setup.scenario_file = resolve_scenario(options.scenario, deploy);
  setup.scenario = sensor_sim::load_scenario(setup.scenario_file);
  if (options.repeat > 1) {
    if (const auto problem = sensor_sim::first_not_returning(setup.scenario)) {
      throw std::invalid_argument("--repeat: scenario '" + setup.scenario.name +
                                  "' cannot repeat: " + *problem);
    }
  }

  environment["APO_DOMAIN_ID"] = std::to_string(options.domain_id);
  environment["APO_RECOGNIZER"] = options.recognizer;
  if (!options.profile_file.empty()) {
    environment["APO_FASTDDS_PROFILE"] = fs::absolute(options.profile_file).string();
  }
  const fs::path launch_file =
      options.launch_file.empty() ? deploy / "launch" / "pipeline.json" : options.launch_file;
  setup.launch = launch::load_launch_file(launch_file, environment);

  // Every program must exist before anything starts (names the stage that is not built).
  int simulators = 0;
  for (const launch::ServiceSpec& spec : setup.launch.services) {
    launch::resolve_executable(setup.launch, spec);
    simulators += fs::path(spec.command.at(0)).filename() == "apo-sensor-sim" ? 1 : 0;
  }
  if (simulators != 1) {
    throw std::invalid_argument(launch_file.string() + " has " + std::to_string(simulators) +
                                " apo-sensor-sim services, the demo needs one");
  }

  setup.run_directory = make_run_directory();
  setup.truth_file = setup.run_directory / "ground_truth.json";
  setup.log_file = setup.run_directory / "pipeline.log";
  fs::create_directories(setup.run_directory / "state");
  const fs::path workcell = fs::absolute(setup.scenario.workcell_file).lexically_normal();
  const fs::path models = fs::absolute(setup.scenario.model_directory).lexically_normal();

  try {
    for (launch::ServiceSpec& spec : setup.launch.services) {
      adapt_service(spec, options, setup, workcell, models);
    }
  } catch (...) {
    std::error_code ec;
    fs::remove_all(setup.run_directory, ec);
    throw;
  }
  return setup;
}

}  // namespace apo::cli

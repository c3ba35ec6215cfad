// The JSON loaders: the input's first byte chooses a loader, the rest is the document's text.
//
//   0 object model        object_model_from_json (deploy/models/*.json)
//   1 workcell            Workcell::from_json against the shipped models
//   2 scenario            sensor_sim::scenario_from_json (paths remapped, below)
//   3 launch file         launch::parse_launch_file
//   4..10 service config  segmenter, planner, executor, relation classifier, sensor simulator,
//                         recorder, recognizer (the fitter's own keys excepted)
//   11 world model        world_model_from_json + WorldModel::validate (`apo classify/plan`)
//   12..20 message JSON   msg::from_json of each topic type + msg::validate (`apo topic pub`)
//
// A loader may reject its input only with the error it documents (ParamError, LaunchFileError,
// JsonError) naming what was wrong; any other exception escaping it is a finding, and so is
// anything ASan or UBSan sees.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <typeinfo>

#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/params.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/executor/params.hpp"
#include "apo/launch/launch_file.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/types.hpp"
#include "apo/msg/validate.hpp"
#include "apo/planner/params.hpp"
#include "apo/recognizer/params.hpp"
#include "apo/recorder/params.hpp"
#include "apo/relation_classifier/params.hpp"
#include "apo/segmenter/params.hpp"
#include "apo/sensor_sim/params.hpp"
#include "apo/sensor_sim/scenario.hpp"

namespace {

using namespace apo;
namespace fs = std::filesystem;

const fs::path kDeploy = APO_SOURCE_DIR "/deploy";
const std::string kSource = "fuzz.json";

const ModelLibrary& models() {
  static const ModelLibrary library = ModelLibrary::load_directory(kDeploy / "models");
  return library;
}

// A scenario names its workcell and model directory by path. The fuzzer must not make it read
// arbitrary files of this machine (/dev/zero would never end), so any string there is replaced
// by one of a few paths: the shipped ones, or one that does not exist.
void remap_paths(nlohmann::json& j) {
  if (!j.is_object()) {
    return;
  }
  const auto remap = [&](const char* key, std::initializer_list<const char*> choices) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_string()) {
      return;
    }
    const std::size_t h = std::hash<std::string>{}(it->get<std::string>());
    *it = *(choices.begin() + h % choices.size());
  };
  remap("workcell", {"../workcells/paper.json", "../workcells/kit.json", "../workcells/none.json"});
  remap("models", {"../models", "../none"});
}

template <msg::Message T>
void message(const nlohmann::json& j) {
  (void)msg::validate(msg::from_json<T>(j));
}

void load(unsigned selector, std::string_view text) {
  if (selector == 3) {
    // The launch file parses its own text (its errors are LaunchFileErrors).
    const launch::Environment env{{"APO_BIN_DIR", "/nonexistent/bin"},
                                  {"APO_SOURCE_DIR", APO_SOURCE_DIR},
                                  {"HOME", "/root"}};
    (void)launch::parse_launch_file(text, "fuzz.json", env);
    return;
  }
  nlohmann::json j = parse_json(text, kSource);
  switch (selector) {
    case 0:
      (void)object_model_from_json(j, kSource);
      break;
    case 1:
      (void)Workcell::from_json(j, kSource, models());
      break;
    case 2:
      remap_paths(j);
      (void)sensor_sim::scenario_from_json(j, kSource, kDeploy / "scenarios");
      break;
    case 4:
      (void)segmenter::params_from_json(j, kSource);
      break;
    case 5:
      (void)planner::planner_config_from_json(j, kSource, kDeploy);
      break;
    case 6:
      (void)executor::executor_config_from_json(j, kSource, kDeploy);
      break;
    case 7:
      (void)relation_classifier::params_from_json(j, kSource, kDeploy);
      break;
    case 8:
      (void)sensor_sim::params_from_json(j, kSource, kDeploy);
      break;
    case 9:
      (void)recorder::recorder_params_from_json(j, kSource);
      break;
    case 10: {
      ParamReader reader(j, kSource);
      (void)recognizer::read_recognizer_params(reader, kDeploy);
      reader.finish();
      break;
    }
    case 11: {
      const WorldModel world = world_model_from_json(j, kSource);
      (void)world.validate(models());
      break;
    }
    case 12: message<msg::Image>(j); break;
    case 13: message<msg::RangeImage>(j); break;
    case 14: message<msg::CaptureRequest>(j); break;
    case 15: message<msg::SegmentEvent>(j); break;
    case 16: message<msg::WorldModel>(j); break;
    case 17: message<msg::RelationTransition>(j); break;
    case 18: message<msg::TaskPlan>(j); break;
    case 19: message<msg::ExecutionResult>(j); break;
    case 20: message<msg::ServiceStatus>(j); break;
    default:
      break;
  }
}

constexpr unsigned kLoaders = 21;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)models();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) {
    return 0;
  }
  const unsigned selector = data[0] % kLoaders;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    load(selector, text);
  } catch (const ParamError&) {
  } catch (const launch::LaunchFileError&) {
  } catch (const msg::JsonError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_json: loader %u threw %s: %s\n", selector, typeid(e).name(),
                 e.what());
    std::abort();
  }
  return 0;
}

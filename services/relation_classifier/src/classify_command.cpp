#include "apo/relation_classifier/classify_command.hpp"

#include <filesystem>
#include <iostream>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/params.hpp"
#include "apo/common/workcell.hpp"
#include "apo/relation_classifier/observation_correction.hpp"
#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/relation_classifier/json.hpp"
#include "apo/relation_classifier/params.hpp"

namespace apo::relation_classifier {
namespace {

constexpr const char* kUsage =
    "usage: apo classify [--models DIR] [--workcell FILE] [--pre FILE] [--no-correction] FILE|-\n"
    "  Classifies the assembly relation of a world model's manipulated object (and the path\n"
    "  from its pre relation), or of bare contact normals {\"normals\": [[x, y, z], ...]}.\n"
    "  FILE - reads standard input. Prints JSON on standard output.\n"
    "  --models DIR     object models (default: the source tree's deploy/models)\n"
    "  --workcell FILE  workcell with the start places (default: deploy/workcells/paper.json)\n"
    "  --pre FILE       the pre world model (default: the object came from the warehouse)\n"
    "  --no-correction  use the observed poses as they are (no fine localization or repair)\n";

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Options {
  std::string input;
  std::filesystem::path models = RelationClassifierParams::default_model_directory();
  std::filesystem::path workcell = RelationClassifierParams::default_workcell_file();
  std::optional<std::filesystem::path> pre;
  bool correct = true;
  bool help = false;
};

Options parse(const std::vector<std::string>& args) {
  Options o;
  bool have_input = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) {
        throw UsageError(a + " needs a value");
      }
      return args[++i];
    };
    if (a == "-h" || a == "--help") {
      o.help = true;
    } else if (a == "--models") {
      o.models = value();
    } else if (a == "--workcell") {
      o.workcell = value();
    } else if (a == "--no-correction") {
      o.correct = false;
    } else if (a == "--pre") {
      o.pre = value();
    } else if (a.size() > 1 && a[0] == '-') {
      throw UsageError("unknown option '" + a + "'");
    } else if (have_input) {
      throw UsageError("more than one input file");
    } else {
      o.input = a;
      have_input = true;
    }
  }
  if (!have_input && !o.help) {
    throw UsageError("no input file (use - for standard input)");
  }
  return o;
}

nlohmann::json read_document(const std::string& input, std::istream& in) {
  if (input == "-") {
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return parse_json(text, "stdin");
  }
  return load_json_file(input);
}

nlohmann::json classify_normals(const nlohmann::json& document, const std::string& source) {
  ParamReader reader(document, source);
  std::vector<Eigen::Vector3d> normals;
  reader.require("normals", normals);
  reader.finish();
  const Classification c = classify(normals);
  nlohmann::json j = classification_to_json(c);
  nlohmann::json contacts = nlohmann::json::array();
  for (const Eigen::Vector3d& n : normals) {
    contacts.push_back({{"normal_W", {n.x(), n.y(), n.z()}}});
  }
  j["contacts"] = std::move(contacts);
  return j;
}

nlohmann::json classify_world(const WorldModel& post, const Options& options,
                              const std::string& source) {
  const ShapeLibrary shapes(ModelLibrary::load_directory(options.models));
  const Workcell workcell = Workcell::load(options.workcell, shapes.models());
  std::optional<WorldModel> pre;
  if (options.pre) {
    pre = world_model_from_json(load_json_file(*options.pre), options.pre->string());
  }
  if (!post.manipulated_instance_id || post.manipulated_instance_id->empty()) {
    throw InputError(source + ": no manipulated object is marked (key \"manipulated\")");
  }
  const Scene scene = make_scene(post, *post.manipulated_instance_id, shapes, source);
  // As the service does: the observation corrected from its contacts (against the pre world as
  // observed, or the workcell's scene), unless --no-correction.
  FineLocalizationParams correction;
  correction.enabled = options.correct;
  const CorrectionState before =
      pre ? observed_correction_state(*pre, &workcell) : observed_correction_state(post, &workcell);
  const Transition t = correct_task(pre ? &*pre : nullptr, post, before, shapes, &workcell,
                                    IdentificationParams{}, correction)
                           .transition;
  const RelationState& state = t.post;

  nlohmann::json j = relation_state_to_json(state);
  j["manipulated_instance_id"] = scene.instance_id;
  j["model_id"] = scene.model_id;
  nlohmann::json contacts = nlohmann::json::array();
  for (const ContactPair& c : state.contacts) {
    const ObjectInstance* other = post.find(c.environment_instance_id);
    const auto other_shape = shapes.find(other->model_id);
    contacts.push_back(contact_to_json(c, &scene.shape->shape(), &other_shape->shape()));
  }
  j["contacts"] = std::move(contacts);
  const nlohmann::json tj = transition_to_json(t);
  const bool no_path = t.status != TransitionStatus::kOk && t.reason.rfind("no path: ", 0) == 0;
  if (no_path) {
    j["path_error"] = t.reason.substr(9);
  } else if (t.status != TransitionStatus::kOk) {
    j["status"] = tj.at("status");
    j["reason"] = tj.at("reason");
  } else {
    for (const char* key : {"pre_in_scene", "X_WO_pre", "pre", "path"}) {
      j[key] = tj.at(key);
    }
  }
  j["X_WO_post"] = tj.at("X_WO_post");
  for (const char* key : {"world", "repairs"}) {
    if (!tj.at(key).empty()) {
      j[key] = tj.at(key);
    }
  }
  return j;
}

}  // namespace

int classify_command(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                     std::ostream& err) {
  Options options;
  try {
    options = parse(args);
  } catch (const UsageError& e) {
    err << "apo classify: " << e.what() << "\n" << kUsage;
    return 2;
  }
  if (options.help) {
    out << kUsage;
    return 0;
  }
  try {
    const std::string source = options.input == "-" ? "stdin" : options.input;
    const nlohmann::json document = read_document(options.input, in);
    nlohmann::json result;
    if (document.is_object() && document.contains("normals")) {
      if (options.pre) {
        throw UsageError("--pre needs a world model, not normals");
      }
      result = classify_normals(document, source);
    } else {
      result = classify_world(world_model_from_json(document, source), options, source);
    }
    out << result.dump(2) << "\n";
    return 0;
  } catch (const UsageError& e) {
    err << "apo classify: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    err << "apo classify: " << e.what() << "\n";
    return 1;
  }
}

int classify_command(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    args.emplace_back(argv[i]);
  }
  return classify_command(args, std::cin, std::cout, std::cerr);
}

}  // namespace apo::relation_classifier

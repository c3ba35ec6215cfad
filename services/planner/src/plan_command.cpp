#include "apo/planner/plan_command.hpp"

#include <filesystem>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/params.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/msg/json.hpp"
#include "apo/planner/params.hpp"
#include "apo/planner/planner.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "conversions.hpp"

namespace apo::planner {
namespace {

constexpr const char* kUsage =
    "usage: apo plan --post FILE [--pre FILE] [--models DIR] [--workcell FILE] [--config FILE]\n"
    "  Plans the robot program for the task between two world models: identifies the relation\n"
    "  transition of the post world's manipulated object, instantiates the task models and\n"
    "  chooses a grasp. Prints the plan as JSON (the form of apo/plan/task_plan) on standard\n"
    "  output; exits 1 if no plan exists (the failed plan says why). FILE - reads standard input.\n"
    "  --post FILE      the world model after the task, its manipulated object marked\n"
    "  --pre FILE       the world model before it (default: the workcell's initial scene; the\n"
    "                   object came from the warehouse table)\n"
    "  --models DIR     object models (default: the source tree's deploy/models)\n"
    "  --workcell FILE  the workcell (default: deploy/workcells/paper.json)\n"
    "  --config FILE    planner parameters, as the service's config/planner.json\n";

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Options {
  std::optional<std::string> post;
  std::optional<std::string> pre;
  std::optional<std::filesystem::path> models;
  std::optional<std::filesystem::path> workcell;
  std::optional<std::filesystem::path> config;
  bool help = false;
};

Options parse(const std::vector<std::string>& args) {
  Options o;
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
    } else if (a == "--post") {
      o.post = value();
    } else if (a == "--pre") {
      o.pre = value();
    } else if (a == "--models") {
      o.models = value();
    } else if (a == "--workcell") {
      o.workcell = value();
    } else if (a == "--config") {
      o.config = value();
    } else {
      throw UsageError("unexpected argument '" + a + "'");
    }
  }
  if (!o.help && !o.post) {
    throw UsageError("--post FILE is required");
  }
  if (o.pre && o.post && *o.pre == "-" && *o.post == "-") {
    throw UsageError("only one of --pre and --post can read standard input");
  }
  return o;
}

WorldModel read_world(const std::string& file, std::istream& in, const ModelLibrary& models,
                      const char* what) {
  nlohmann::json j;
  std::string source = file;
  if (file == "-") {
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    source = "stdin";
    j = parse_json(text, source);
  } else {
    j = load_json_file(file);
  }
  WorldModel world = world_model_from_json(j, source);
  if (const std::vector<std::string> problems = world.validate(models); !problems.empty()) {
    throw ParamError(source + " (" + what + " world model): " + problems.front());
  }
  return world;
}

}  // namespace

int plan_command(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                 std::ostream& err) {
  Options options;
  try {
    options = parse(args);
  } catch (const UsageError& e) {
    err << "apo plan: " << e.what() << '\n' << kUsage;
    return 2;
  }
  if (options.help) {
    out << kUsage;
    return 0;
  }
  try {
    PlannerConfig config;
    if (options.config) {
      config = planner_config_from_json(load_json_file(*options.config), options.config->string(),
                                        std::filesystem::absolute(*options.config).parent_path());
    }
    const ModelLibrary models =
        ModelLibrary::load_directory(options.models.value_or(config.model_directory));
    const Workcell workcell =
        Workcell::load(options.workcell.value_or(config.workcell_file), models);
    const WorldModel post = read_world(*options.post, in, models, "post");
    std::optional<WorldModel> pre;
    if (options.pre) {
      pre = read_world(*options.pre, in, models, "pre");
    }
    const relation_classifier::Transition transition = relation_classifier::identify_transition(
        pre ? &*pre : nullptr, post, relation_classifier::ShapeLibrary(models), &workcell);
    const WorldModel initial = initial_world_model(workcell, post.segment_id);
    const TaskPlan plan =
        plan_task(transition, pre ? *pre : initial, post, models, workcell, config.planner);
    out << msg::to_json(to_msg(plan, post.segment_id != 0 ? post.segment_id : 1)).dump(2) << '\n';
    if (!plan.ok()) {
      err << "apo plan: no plan: " << plan.reason << '\n';
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    err << "apo plan: " << e.what() << '\n';
    return 1;
  }
}

int plan_command(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    args.emplace_back(argv[i]);
  }
  return plan_command(args, std::cin, std::cout, std::cerr);
}

}  // namespace apo::planner

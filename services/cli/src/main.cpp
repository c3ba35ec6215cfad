// apo: the user CLI, with subcommands in the style of git and ros2.

#include <cstring>
#include <iostream>
#include <string_view>

#include "apo/bag/bag.hpp"
#include "apo/launch/launch.hpp"
#include "apo/planner/plan_command.hpp"
#include "apo/relation_classifier/classify_command.hpp"
#include "commands.hpp"

namespace {

constexpr const char* kUsage =
    "usage: apo <command> [args]\n"
    "  demo [SCENARIO]        run the paper's demonstration through the whole pipeline\n"
    "  launch FILE            start the services of a launch file (deploy/launch/*.json)\n"
    "  topic list|echo|hz|pub inspect and inject traffic on the pipeline's topics\n"
    "  status                 live services and their counters, from their heartbeats\n"
    "  classify FILE|-        the assembly relation of a world model or of contact normals\n"
    "  plan --pre F --post F  the robot program for the task between two world models\n"
    "  bag record|play|info|reindex|check|cat   record and replay the pipeline's topics (MCAP)\n"
    "Every command takes --domain N and --profile FILE (or $APO_DOMAIN_ID, "
    "$APO_FASTDDS_PROFILE).\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string_view command = argv[1];
  // Each subcommand sees argv shifted by one: its own name is its argv[0].
  if (command == "topic") {
    return apo::cli::topic_command(argc - 1, argv + 1);
  }
  if (command == "status") {
    return apo::cli::status_command(argc - 1, argv + 1);
  }
  if (command == "launch") {
    return apo::launch::main(argc - 1, argv + 1);
  }
  if (command == "classify") {
    return apo::relation_classifier::classify_command(argc - 1, argv + 1);
  }
  if (command == "plan") {
    return apo::planner::plan_command(argc - 1, argv + 1);
  }
  if (command == "bag") {
    return apo::bag::main(argc - 1, argv + 1);
  }
  if (command == "demo") {
    return apo::cli::demo_command(argc - 1, argv + 1);
  }
  std::cerr << "apo: unknown command '" << command << "'\n" << kUsage;
  return 2;
}

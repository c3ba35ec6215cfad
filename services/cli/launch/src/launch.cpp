#include "apo/launch/launch.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <exception>
#include <iostream>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "apo/launch/launch_file.hpp"
#include "apo/launch/supervisor.hpp"

namespace apo::launch {
namespace {

constexpr int kUsageError = 2;

constexpr std::string_view kUsage =
    "usage: apo launch FILE [--print] [--only NAME[,NAME...]]...\n"
    "\n"
    "Runs the services of launch file FILE (JSON, see services/cli/launch/README.md) as child\n"
    "processes: their output is prefixed with [name], they report readiness and watchdog pings\n"
    "over $NOTIFY_SOCKET as under systemd, and failed ones are restarted. SIGINT or SIGTERM\n"
    "stops them all.\n"
    "\n"
    "  --print        print each service's expanded command line and exit (status 2 if a\n"
    "                 program does not exist)\n"
    "  --only NAMES   run only these services (comma-separated; may be repeated)\n"
    "  -h, --help     show this help\n";

// Quotes `word` for a POSIX shell when it needs it.
std::string shell_quote(std::string_view word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string_view("_@%+=:,./-").find(c) != std::string_view::npos;
  });
  if (plain) {
    return std::string(word);
  }
  std::string quoted = "'";
  for (const char c : word) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

void print_services(const LaunchFile& file) {
  for (const ServiceSpec& spec : file.services) {
    std::string line = spec.name + ":";
    // The last assignment of a name wins, as in the child's environment.
    std::vector<std::string> names;
    for (const auto& [name, value] : spec.environment) {
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        names.push_back(name);
      }
    }
    for (const std::string& name : names) {
      std::string value;
      for (const auto& [n, v] : spec.environment) {
        if (n == name) {
          value = v;
        }
      }
      line += " " + name + "=" + shell_quote(value);
    }
    for (const std::string& word : spec.command) {
      line += " " + shell_quote(word);
    }
    std::cout << line << '\n';
  }
  std::cout.flush();
}

int usage_error(const std::string& message) {
  std::cerr << "apo launch: " << message << "\n\n" << kUsage;
  return kUsageError;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file_name;
  bool print = false;
  std::vector<std::string> only;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      return 0;
    }
    if (arg == "--print") {
      print = true;
    } else if (arg == "--only" || arg.starts_with("--only=")) {
      std::string list;
      if (arg == "--only") {
        if (i + 1 >= argc) {
          return usage_error("--only needs a service name");
        }
        list = argv[++i];
      } else {
        list = std::string(arg.substr(7));
      }
      size_t begin = 0;
      while (begin <= list.size()) {
        const size_t comma = std::min(list.find(',', begin), list.size());
        if (comma > begin) {
          only.push_back(list.substr(begin, comma - begin));
        }
        begin = comma + 1;
      }
    } else if (arg.starts_with("-") && arg != "-") {
      return usage_error("unknown option " + std::string(arg));
    } else if (file_name.empty()) {
      file_name = arg;
    } else {
      return usage_error("one launch file only (got " + file_name + " and " + std::string(arg) +
                         ")");
    }
  }
  if (file_name.empty()) {
    return usage_error("no launch file given");
  }

  try {
    LaunchFile file = load_launch_file(file_name, launch_environment());
    if (!only.empty()) {
      for (const std::string& name : only) {
        const bool known = std::any_of(file.services.begin(), file.services.end(),
                                       [&](const ServiceSpec& s) { return s.name == name; });
        if (!known) {
          std::string message = "--only ";
          message += name;
          message += ": no such service in ";
          message += file_name;
          return usage_error(message);
        }
      }
      std::erase_if(file.services, [&](const ServiceSpec& s) {
        return std::find(only.begin(), only.end(), s.name) == only.end();
      });
    }
    if (print) {
      print_services(file);
      // The command lines are shown either way; a program that is not there is named, as
      // `apo launch FILE` would refuse to start, and the exit status says so.
      bool all_found = true;
      for (const ServiceSpec& spec : file.services) {
        try {
          resolve_executable(file, spec);
        } catch (const LaunchFileError& e) {
          std::cerr << "apo launch: " << e.what() << '\n';
          all_found = false;
        }
      }
      return all_found ? 0 : kUsageError;
    }
    return supervise(file);
  } catch (const LaunchFileError& e) {
    std::cerr << "apo launch: " << e.what() << '\n';
    return kUsageError;
  } catch (const std::exception& e) {
    std::cerr << "apo launch: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace apo::launch

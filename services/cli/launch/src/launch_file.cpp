#include "apo/launch/launch_file.hpp"

#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

extern char** environ;

namespace apo::launch {
namespace {

using Json = nlohmann::ordered_json;

// Set by the launcher for each child; a launch file must not set them.
constexpr std::array<std::string_view, 3> kReservedVariables = {"NOTIFY_SOCKET", "WATCHDOG_USEC",
                                                                "WATCHDOG_PID"};

constexpr std::array<std::pair<std::string_view, int>, 12> kSignals = {{
    {"SIGHUP", SIGHUP},
    {"SIGINT", SIGINT},
    {"SIGQUIT", SIGQUIT},
    {"SIGABRT", SIGABRT},
    {"SIGKILL", SIGKILL},
    {"SIGSEGV", SIGSEGV},
    {"SIGPIPE", SIGPIPE},
    {"SIGALRM", SIGALRM},
    {"SIGTERM", SIGTERM},
    {"SIGUSR1", SIGUSR1},
    {"SIGUSR2", SIGUSR2},
    {"SIGWINCH", SIGWINCH},
}};

bool is_variable_name(std::string_view name) {
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name.front()))) {
    return false;
  }
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') {
      return false;
    }
  }
  return true;
}

// Service names appear in log prefixes and socket names: keep them simple. '@' and '.' allow
// systemd-style instance names such as "recognizer@pcl".
bool is_service_name(std::string_view name) {
  if (name.empty() || name.size() > 64 || name == "launch") {
    return false;
  }
  if (!std::isalnum(static_cast<unsigned char>(name.front())) && name.front() != '_') {
    return false;
  }
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.' &&
        c != '@') {
      return false;
    }
  }
  return true;
}

// "key.name", or "name" at the top level.
std::string child_key(const std::string& key, std::string_view name) {
  std::string child = key;
  if (!child.empty()) {
    child += '.';
  }
  child += name;
  return child;
}

std::string json_quoted(std::string_view text) {
  return Json(std::string(text)).dump(-1, ' ', false, Json::error_handler_t::replace);
}

// Reads one JSON value of a launch file, building messages that name the file and the key.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw LaunchFileError(file_ + ": " + (key.empty() ? "top level" : key) + ": " + what);
  }

  void expect_type(const Json& value, const std::string& key, bool ok, const char* wanted) const {
    if (!ok) {
      fail(key, std::string("expected ") + wanted + ", got " + value.type_name());
    }
  }

  const Json& object(const Json& value, const std::string& key,
                     std::initializer_list<std::string_view> allowed) const {
    expect_type(value, key, value.is_object(), "an object");
    for (const auto& [name, unused] : value.items()) {
      bool known = false;
      for (const std::string_view a : allowed) {
        known = known || a == name;
      }
      if (!known) {
        fail(child_key(key, name), "unknown key");
      }
    }
    return value;
  }

  std::string string(const Json& value, const std::string& key) const {
    expect_type(value, key, value.is_string(), "a string");
    return value.get<std::string>();
  }

  double seconds(const Json& value, const std::string& key, bool allow_zero) const {
    expect_type(value, key, value.is_number(), "a number of seconds");
    const double s = value.get<double>();
    if (!std::isfinite(s) || s < 0.0 || (!allow_zero && s == 0.0)) {
      fail(key, std::string("expected a ") + (allow_zero ? "non-negative" : "positive") +
                    " number of seconds, got " + value.dump());
    }
    return s;
  }

  int count(const Json& value, const std::string& key) const {
    const bool ok =
        value.is_number_unsigned() || (value.is_number_integer() && value.get<long long>() >= 0);
    expect_type(value, key, ok, "a non-negative integer");
    if (value.get<unsigned long long>() > 1'000'000) {
      fail(key, "too large: " + value.dump());
    }
    return static_cast<int>(value.get<unsigned long long>());
  }

  std::string expand(const std::string& text, const std::string& key,
                     const Environment& environment) const {
    try {
      return expand_variables(text, environment);
    } catch (const std::invalid_argument& e) {
      fail(key, e.what());
    }
  }

  // "environment": {"NAME": "value"}, expanded in order; each assignment is visible to the next.
  void environment(const Json& value, const std::string& key, Environment& environment,
                   Assignments& assignments) const {
    expect_type(value, key, value.is_object(), "an object of strings");
    for (const auto& [name, item] : value.items()) {
      const std::string item_key = child_key(key, name);
      if (!is_variable_name(name)) {
        fail(item_key, "not a valid environment variable name");
      }
      for (const std::string_view reserved : kReservedVariables) {
        if (name == reserved) {
          fail(item_key, "set by the launcher for each service; cannot be set here");
        }
      }
      const std::string expanded = expand(string(item, item_key), item_key, environment);
      environment[name] = expanded;
      assignments.emplace_back(name, expanded);
    }
  }

 private:
  std::string file_;
};

ServiceSpec parse_service(const Reader& reader, const Json& value, const std::string& key,
                          Environment environment, const Assignments& file_assignments) {
  reader.object(
      value, key,
      {"name", "command", "environment", "type", "restart", "max_restarts", "restart_backoff_s",
       "restart_reset_s", "ready_timeout_s", "watchdog_s", "stop_signal", "stop_timeout_s"});
  ServiceSpec spec;
  spec.key = key;
  if (!value.contains("name")) {
    reader.fail(key + ".name", "missing (every service needs a name)");
  }
  spec.name = reader.string(value["name"], key + ".name");
  if (!is_service_name(spec.name)) {
    reader.fail(key + ".name",
                json_quoted(spec.name) +
                    " is not a valid service name (letters, digits, '_', '-', '.', '@'; at most "
                    "64 characters; not \"launch\")");
  }

  spec.environment = file_assignments;
  if (value.contains("environment")) {
    reader.environment(value["environment"], key + ".environment", environment, spec.environment);
  }

  if (!value.contains("command")) {
    reader.fail(key + ".command", "missing (every service needs a command)");
  }
  const Json& command = value["command"];
  reader.expect_type(command, key + ".command", command.is_array(), "an array of strings");
  if (command.empty()) {
    reader.fail(key + ".command", "empty (the first element is the program to run)");
  }
  for (size_t i = 0; i < command.size(); ++i) {
    const std::string item_key = key + ".command[" + std::to_string(i) + "]";
    spec.command.push_back(
        reader.expand(reader.string(command[i], item_key), item_key, environment));
  }
  if (spec.command.front().empty()) {
    reader.fail(key + ".command[0]", "empty program name");
  }

  if (value.contains("type")) {
    const std::string type = reader.string(value["type"], key + ".type");
    if (type == "notify") {
      spec.type = ServiceType::kNotify;
    } else if (type == "simple") {
      spec.type = ServiceType::kSimple;
    } else {
      reader.fail(key + ".type", "expected \"notify\" or \"simple\", got " + json_quoted(type));
    }
  }
  if (value.contains("restart")) {
    const std::string restart = reader.string(value["restart"], key + ".restart");
    if (restart == "never") {
      spec.restart = RestartPolicy::kNever;
    } else if (restart == "on-failure") {
      spec.restart = RestartPolicy::kOnFailure;
    } else if (restart == "always") {
      spec.restart = RestartPolicy::kAlways;
    } else {
      reader.fail(key + ".restart",
                  "expected \"on-failure\", \"always\" or \"never\", got " + json_quoted(restart));
    }
  }
  if (value.contains("max_restarts")) {
    spec.max_restarts = reader.count(value["max_restarts"], key + ".max_restarts");
  }
  if (value.contains("restart_backoff_s")) {
    const std::string backoff_key = key + ".restart_backoff_s";
    const Json& backoff = value["restart_backoff_s"];
    reader.expect_type(backoff, backoff_key, backoff.is_array() && backoff.size() == 2,
                       "[initial, max] seconds");
    spec.restart_backoff_initial_s = reader.seconds(backoff[0], backoff_key + "[0]", true);
    spec.restart_backoff_max_s = reader.seconds(backoff[1], backoff_key + "[1]", true);
    if (spec.restart_backoff_max_s < spec.restart_backoff_initial_s) {
      reader.fail(backoff_key,
                  "max " + backoff[1].dump() + " is below initial " + backoff[0].dump());
    }
  }
  if (value.contains("restart_reset_s")) {
    spec.restart_reset_s =
        reader.seconds(value["restart_reset_s"], key + ".restart_reset_s", false);
  }
  if (value.contains("ready_timeout_s")) {
    spec.ready_timeout_s =
        reader.seconds(value["ready_timeout_s"], key + ".ready_timeout_s", false);
  }
  if (value.contains("watchdog_s")) {
    spec.watchdog_s = reader.seconds(value["watchdog_s"], key + ".watchdog_s", true);
  }
  if (value.contains("stop_signal")) {
    const std::string name = reader.string(value["stop_signal"], key + ".stop_signal");
    spec.stop_signal = signal_from_name(name);
    if (spec.stop_signal == 0) {
      reader.fail(key + ".stop_signal", "unknown signal " + json_quoted(name));
    }
  }
  if (value.contains("stop_timeout_s")) {
    spec.stop_timeout_s = reader.seconds(value["stop_timeout_s"], key + ".stop_timeout_s", false);
  }
  return spec;
}

std::string executable_directory() {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string(".") : self.parent_path().string();
}

}  // namespace

std::string expand_variables(std::string_view text, const Environment& environment) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '$') {
      out.push_back(text[i]);
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '$') {
      out.push_back('$');
      ++i;
      continue;
    }
    if (i + 1 >= text.size() || text[i + 1] != '{') {
      throw std::invalid_argument("'$' must start ${NAME} or be written $$ (in " +
                                  json_quoted(text) + ")");
    }
    // The matching '}', skipping nested ${...} in a default.
    size_t close = i + 2;
    for (int depth = 1; close < text.size(); ++close) {
      if (text[close] == '$' && close + 1 < text.size() && text[close + 1] == '{') {
        ++depth;
        ++close;
      } else if (text[close] == '}' && --depth == 0) {
        break;
      }
    }
    if (close >= text.size()) {
      throw std::invalid_argument("unterminated ${ in " + json_quoted(text));
    }
    const std::string_view inner = text.substr(i + 2, close - i - 2);
    const size_t dash = inner.find(":-");
    const std::string_view name = inner.substr(0, dash);
    if (!is_variable_name(name)) {
      throw std::invalid_argument("invalid variable name " + json_quoted(name) + " in " +
                                  json_quoted(text));
    }
    const auto found = environment.find(std::string(name));
    if (found != environment.end()) {
      out += found->second;
    } else if (dash != std::string_view::npos) {
      out += expand_variables(inner.substr(dash + 2), environment);
    } else {
      throw std::invalid_argument("unknown variable ${" + std::string(name) + "}");
    }
    i = close;
  }
  return out;
}

Environment launch_environment() {
  Environment environment;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    const std::string_view assignment(*entry);
    const size_t equals = assignment.find('=');
    if (equals != std::string_view::npos && equals > 0) {
      environment.emplace(assignment.substr(0, equals), assignment.substr(equals + 1));
    }
  }
  for (const std::string_view reserved : kReservedVariables) {
    environment.erase(std::string(reserved));
  }
  environment.try_emplace("APO_BIN_DIR", executable_directory());
  environment.try_emplace("APO_SOURCE_DIR", APO_LAUNCH_SOURCE_DIR);
  return environment;
}

LaunchFile parse_launch_file(std::string_view text, const std::filesystem::path& path,
                             const Environment& environment) {
  const Reader reader(path.string());
  Json root;
  try {
    root = Json::parse(text);
  } catch (const Json::parse_error& e) {
    // nlohmann prefixes "[json.exception.parse_error.101] "; the position and reason follow.
    std::string what = e.what();
    if (const size_t bracket = what.find("] ");
        what.starts_with("[json.") && bracket != std::string::npos) {
      what = what.substr(bracket + 2);
    }
    throw LaunchFileError(path.string() + ": invalid JSON: " + what);
  } catch (const Json::exception& e) {
    // A number too large for a double (1e400) is out_of_range 406, not a parse_error.
    std::string what = e.what();
    if (const size_t bracket = what.find("] "); bracket != std::string::npos) {
      what = what.substr(bracket + 2);
    }
    throw LaunchFileError(path.string() + ": invalid JSON: " + what);
  }
  reader.object(root, "", {"name", "environment", "services"});

  LaunchFile file;
  file.path = path;
  file.name = path.stem().string();
  file.base_environment = environment;
  if (root.contains("name")) {
    file.name = reader.string(root["name"], "name");
  }

  Environment expansion = environment;
  Assignments file_assignments;
  if (root.contains("environment")) {
    reader.environment(root["environment"], "environment", expansion, file_assignments);
  }

  if (!root.contains("services")) {
    reader.fail("services", "missing (a launch file lists at least one service)");
  }
  const Json& services = root["services"];
  reader.expect_type(services, "services", services.is_array(), "an array of services");
  if (services.empty()) {
    reader.fail("services", "empty (a launch file lists at least one service)");
  }
  std::map<std::string, std::string> keys_by_name;
  for (size_t i = 0; i < services.size(); ++i) {
    const std::string key = "services[" + std::to_string(i) + "]";
    ServiceSpec spec = parse_service(reader, services[i], key, expansion, file_assignments);
    if (const auto [it, inserted] = keys_by_name.emplace(spec.name, key); !inserted) {
      reader.fail(key + ".name", "duplicate service name " + json_quoted(spec.name) + " (also " +
                                     it->second + ")");
    }
    file.services.push_back(std::move(spec));
  }
  return file;
}

LaunchFile load_launch_file(const std::filesystem::path& path, const Environment& environment) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw LaunchFileError(path.string() + ": cannot open: " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    throw LaunchFileError(path.string() + ": cannot read: " + std::strerror(errno));
  }
  return parse_launch_file(text.str(), path, environment);
}

int signal_from_name(std::string_view name) {
  const std::string full = name.starts_with("SIG") ? std::string(name) : "SIG" + std::string(name);
  for (const auto& [signal_name, number] : kSignals) {
    if (signal_name == full) {
      return number;
    }
  }
  return 0;
}

std::string signal_name(int signal) {
  for (const auto& [name, number] : kSignals) {
    if (number == signal) {
      return std::string(name);
    }
  }
  return "signal " + std::to_string(signal);
}

}  // namespace apo::launch

#include "apo/launch/launch_file.hpp"

#include <csignal>
#include <string>

#include <gtest/gtest.h>

namespace apo::launch {
namespace {

const Environment& test_environment() {
  static const Environment environment = {{"APO_BIN_DIR", "/opt/apo/bin"}, {"HOME", "/home/me"}};
  return environment;
}

LaunchFile parse(const std::string& text) {
  return parse_launch_file(text, "deploy/launch/test.json", test_environment());
}

// The message of the LaunchFileError that parsing `text` throws ("" if it does not throw).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const LaunchFileError& e) {
    return e.what();
  }
  return "";
}

TEST(ExpandVariablesTest, ExpandsKnownVariables) {
  EXPECT_EQ(expand_variables("${APO_BIN_DIR}/apo-x", test_environment()), "/opt/apo/bin/apo-x");
  EXPECT_EQ(expand_variables("${HOME}:${HOME}", test_environment()), "/home/me:/home/me");
  EXPECT_EQ(expand_variables("plain", test_environment()), "plain");
}

TEST(ExpandVariablesTest, DefaultsAndEscapes) {
  EXPECT_EQ(expand_variables("${NOPE:-fallback}", test_environment()), "fallback");
  EXPECT_EQ(expand_variables("${HOME:-fallback}", test_environment()), "/home/me");
  EXPECT_EQ(expand_variables("${NOPE:-}", test_environment()), "");
  EXPECT_EQ(expand_variables("cost $$5", test_environment()), "cost $5");
  EXPECT_EQ(expand_variables("${NOPE:-${HOME}/x}/y", test_environment()), "/home/me/x/y");
  EXPECT_EQ(expand_variables("${HOME:-${NOPE}}", test_environment()), "/home/me");
}

TEST(ExpandVariablesTest, RejectsUnknownAndMalformed) {
  EXPECT_THROW(expand_variables("${NOPE}", test_environment()), std::invalid_argument);
  EXPECT_THROW(expand_variables("$HOME", test_environment()), std::invalid_argument);
  EXPECT_THROW(expand_variables("${HOME", test_environment()), std::invalid_argument);
  EXPECT_THROW(expand_variables("${A:-${HOME}", test_environment()), std::invalid_argument);
  EXPECT_THROW(expand_variables("${A:-${NOPE}}", test_environment()), std::invalid_argument);
  EXPECT_THROW(expand_variables("${1X}", test_environment()), std::invalid_argument);
  EXPECT_THROW(expand_variables("trailing $", test_environment()), std::invalid_argument);
}

TEST(LaunchFileTest, ParsesEveryKey) {
  const LaunchFile file = parse(R"({
    "name": "pipeline",
    "environment": {"APO_DOMAIN_ID": "7", "CONFIG": "${HOME}/cfg"},
    "services": [{
      "name": "segmenter",
      "command": ["${APO_BIN_DIR}/apo-segmenter", "--config", "${CONFIG}/segmenter.json"],
      "environment": {"APO_DOMAIN_ID": "8", "EXTRA": "${APO_DOMAIN_ID}"},
      "type": "simple",
      "restart": "always",
      "max_restarts": 3,
      "restart_backoff_s": [0.25, 4],
      "restart_reset_s": 30,
      "ready_timeout_s": 2.5,
      "watchdog_s": 1,
      "stop_signal": "SIGINT",
      "stop_timeout_s": 3
    }]
  })");
  EXPECT_EQ(file.name, "pipeline");
  ASSERT_EQ(file.services.size(), 1u);
  const ServiceSpec& s = file.services[0];
  EXPECT_EQ(s.name, "segmenter");
  EXPECT_EQ(s.key, "services[0]");
  EXPECT_EQ(s.command, (std::vector<std::string>{"/opt/apo/bin/apo-segmenter", "--config",
                                                 "/home/me/cfg/segmenter.json"}));
  // File-level assignments first, then the service's, each expanded with the ones before.
  EXPECT_EQ(s.environment, (Assignments{{"APO_DOMAIN_ID", "7"},
                                        {"CONFIG", "/home/me/cfg"},
                                        {"APO_DOMAIN_ID", "8"},
                                        {"EXTRA", "8"}}));
  EXPECT_EQ(s.type, ServiceType::kSimple);
  EXPECT_EQ(s.restart, RestartPolicy::kAlways);
  EXPECT_EQ(s.max_restarts, 3);
  EXPECT_DOUBLE_EQ(s.restart_backoff_initial_s, 0.25);
  EXPECT_DOUBLE_EQ(s.restart_backoff_max_s, 4.0);
  EXPECT_DOUBLE_EQ(s.restart_reset_s, 30.0);
  EXPECT_DOUBLE_EQ(s.ready_timeout_s, 2.5);
  EXPECT_DOUBLE_EQ(s.watchdog_s, 1.0);
  EXPECT_EQ(s.stop_signal, SIGINT);
  EXPECT_DOUBLE_EQ(s.stop_timeout_s, 3.0);
}

TEST(LaunchFileTest, Defaults) {
  const LaunchFile file = parse(R"({"services": [{"name": "a", "command": ["/bin/true"]}]})");
  EXPECT_EQ(file.name, "test");  // the file's stem
  const ServiceSpec& s = file.services.at(0);
  EXPECT_EQ(s.type, ServiceType::kNotify);
  EXPECT_EQ(s.restart, RestartPolicy::kOnFailure);
  EXPECT_EQ(s.max_restarts, 5);
  EXPECT_DOUBLE_EQ(s.restart_backoff_initial_s, 0.5);
  EXPECT_DOUBLE_EQ(s.restart_backoff_max_s, 8.0);
  EXPECT_DOUBLE_EQ(s.ready_timeout_s, 10.0);
  EXPECT_DOUBLE_EQ(s.watchdog_s, 0.0);
  EXPECT_EQ(s.stop_signal, SIGTERM);
  EXPECT_DOUBLE_EQ(s.stop_timeout_s, 5.0);
  EXPECT_TRUE(s.environment.empty());
}

struct BadFile {
  const char* what;
  const char* text;
  const char* message;  // the expected what(), after "deploy/launch/test.json: "
};

class MalformedLaunchFileTest : public ::testing::TestWithParam<BadFile> {};

TEST_P(MalformedLaunchFileTest, NamesFileKeyAndProblem) {
  const std::string message = error_of(GetParam().text);
  EXPECT_EQ(message, std::string("deploy/launch/test.json: ") + GetParam().message);
}

INSTANTIATE_TEST_SUITE_P(
    Errors, MalformedLaunchFileTest,
    ::testing::Values(
        BadFile{"NotAnObject", R"([1])", "top level: expected an object, got array"},
        BadFile{"UnknownTopLevelKey", R"({"services": [], "servces": 1})", "servces: unknown key"},
        BadFile{"MissingServices", R"({"name": "x"})",
                "services: missing (a launch file lists at least one service)"},
        BadFile{"EmptyServices", R"({"services": []})",
                "services: empty (a launch file lists at least one service)"},
        BadFile{"ServicesWrongType", R"({"services": {}})",
                "services: expected an array of services, got object"},
        BadFile{"UnknownServiceKey",
                R"({"services": [{"name": "a", "command": ["x"], "comand": ["y"]}]})",
                "services[0].comand: unknown key"},
        BadFile{"MissingCommand", R"({"services": [{"name": "a"}]})",
                "services[0].command: missing (every service needs a command)"},
        BadFile{"EmptyCommand", R"({"services": [{"name": "a", "command": []}]})",
                "services[0].command: empty (the first element is the program to run)"},
        BadFile{"CommandWrongType", R"({"services": [{"name": "a", "command": "x --y"}]})",
                "services[0].command: expected an array of strings, got string"},
        BadFile{"CommandItemWrongType", R"({"services": [{"name": "a", "command": ["x", 3]}]})",
                "services[0].command[1]: expected a string, got number"},
        BadFile{"MissingName", R"({"services": [{"command": ["x"]}]})",
                "services[0].name: missing (every service needs a name)"},
        BadFile{"BadName", R"({"services": [{"name": "a b", "command": ["x"]}]})",
                "services[0].name: \"a b\" is not a valid service name (letters, digits, '_', "
                "'-', '.', '@'; at most 64 characters; not \"launch\")"},
        BadFile{"DuplicateName",
                R"({"services": [{"name": "a", "command": ["x"]}, {"name": "b", "command": ["x"]},
                                 {"name": "a", "command": ["y"]}]})",
                "services[2].name: duplicate service name \"a\" (also services[0])"},
        BadFile{"UnknownVariable",
                R"({"services": [{"name": "a", "command": ["${APO_BN_DIR}/x"]}]})",
                "services[0].command[0]: unknown variable ${APO_BN_DIR}"},
        BadFile{
            "UnknownVariableInEnvironment",
            R"({"environment": {"A": "${NOPE}"}, "services": [{"name": "a", "command": ["x"]}]})",
            "environment.A: unknown variable ${NOPE}"},
        BadFile{"EnvironmentValueWrongType",
                R"({"services": [{"name": "a", "command": ["x"], "environment": {"N": 3}}]})",
                "services[0].environment.N: expected a string, got number"},
        BadFile{
            "ReservedVariable",
            R"({"environment": {"NOTIFY_SOCKET": "/x"}, "services": [{"name": "a", "command": ["x"]}]})",
            "environment.NOTIFY_SOCKET: set by the launcher for each service; cannot be set "
            "here"},
        BadFile{"BadRestart",
                R"({"services": [{"name": "a", "command": ["x"], "restart": "sometimes"}]})",
                "services[0].restart: expected \"on-failure\", \"always\" or \"never\", got "
                "\"sometimes\""},
        BadFile{"BadType", R"({"services": [{"name": "a", "command": ["x"], "type": "forking"}]})",
                "services[0].type: expected \"notify\" or \"simple\", got \"forking\""},
        BadFile{"NegativeMaxRestarts",
                R"({"services": [{"name": "a", "command": ["x"], "max_restarts": -1}]})",
                "services[0].max_restarts: expected a non-negative integer, got number"},
        BadFile{"FractionalMaxRestarts",
                R"({"services": [{"name": "a", "command": ["x"], "max_restarts": 1.5}]})",
                "services[0].max_restarts: expected a non-negative integer, got number"},
        BadFile{"SecondsAsString",
                R"({"services": [{"name": "a", "command": ["x"], "watchdog_s": "5"}]})",
                "services[0].watchdog_s: expected a number of seconds, got string"},
        BadFile{"ZeroReadyTimeout",
                R"({"services": [{"name": "a", "command": ["x"], "ready_timeout_s": 0}]})",
                "services[0].ready_timeout_s: expected a positive number of seconds, got 0"},
        BadFile{"BackoffShape",
                R"({"services": [{"name": "a", "command": ["x"], "restart_backoff_s": [1]}]})",
                "services[0].restart_backoff_s: expected [initial, max] seconds, got array"},
        BadFile{"BackoffOrder",
                R"({"services": [{"name": "a", "command": ["x"], "restart_backoff_s": [2, 1]}]})",
                "services[0].restart_backoff_s: max 1 is below initial 2"},
        BadFile{"UnknownSignal",
                R"({"services": [{"name": "a", "command": ["x"], "stop_signal": "SIGFOO"}]})",
                "services[0].stop_signal: unknown signal \"SIGFOO\""}),
    [](const ::testing::TestParamInfo<BadFile>& info) { return std::string(info.param.what); });

TEST(LaunchFileTest, InvalidJsonNamesFileAndPosition) {
  const std::string message = error_of("{\"services\": [\n  {\"name\": \"a\",,}\n]}");
  EXPECT_TRUE(message.starts_with("deploy/launch/test.json: invalid JSON: parse error at line 2"))
      << message;
}

// A number beyond a double is a LaunchFileError naming the file (found by tests/fuzz: fuzz_json,
// regressions/json/launch-number-overflow), not nlohmann's out_of_range escaping.
TEST(LaunchFileTest, NumberOverflowIsInvalidJson) {
  EXPECT_EQ(error_of(R"({"services": [{"name": "a", "command": ["x"], "stop_timeout_s": 22E822}]})"),
            "deploy/launch/test.json: invalid JSON: number overflow parsing '22E822'");
}

TEST(LaunchFileTest, MissingFileIsAnError) {
  EXPECT_THROW(load_launch_file("/nonexistent/launch.json", test_environment()), LaunchFileError);
}

TEST(LaunchFileTest, SignalNames) {
  EXPECT_EQ(signal_from_name("SIGTERM"), SIGTERM);
  EXPECT_EQ(signal_from_name("INT"), SIGINT);
  EXPECT_EQ(signal_from_name("SIGNOPE"), 0);
  EXPECT_EQ(signal_name(SIGKILL), "SIGKILL");
}

}  // namespace
}  // namespace apo::launch

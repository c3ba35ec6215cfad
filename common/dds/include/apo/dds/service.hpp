#pragma once

/// The process frame every APO service shares: command line (--domain, --profile, --config),
/// clean SIGINT/SIGTERM shutdown, the heartbeat on apo/status, and sd_notify readiness and
/// watchdog. A service provides only its node: a class built from a ServiceContext that creates
/// its readers and writers and registers its handlers on the loop.

#include <signal.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/common/publication_ledger.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/writer.hpp"

namespace apo::dds {

struct ServiceInfo {
  std::string name;            // "segmenter": participant name and apo/status key
  std::string implementation;  // "" or e.g. "pcl" for interchangeable implementations
  std::string summary;         // one line for --help
};

/// What a node gets to build itself.
class ServiceContext {
 public:
  ServiceContext(const ServiceInfo& info, Participant& participant, Loop& loop,
                 nlohmann::json config, std::string config_source)
      : info_(info),
        participant_(participant),
        loop_(loop),
        config_(std::move(config)),
        config_source_(std::move(config_source)) {}

  const ServiceInfo& info() const { return info_; }
  Participant& participant() { return participant_; }
  Loop& loop() { return loop_; }
  Health& health() { return participant_.health(); }
  /// The --config file's JSON ({} without --config), and the name to use in its errors.
  const nlohmann::json& config() const { return config_; }
  const std::string& config_source() const { return config_source_; }
  /// The folder relative paths in the configuration are resolved against: the config file's
  /// own folder, or the working directory when the configuration did not come from a file.
  std::filesystem::path config_directory() const {
    const std::filesystem::path source(config_source_);
    return std::filesystem::is_regular_file(source)
               ? std::filesystem::absolute(source).parent_path()
               : std::filesystem::current_path();
  }

 private:
  const ServiceInfo& info_;
  Participant& participant_;
  Loop& loop_;
  nlohmann::json config_;
  std::string config_source_;
};

class Node {
 public:
  Node() = default;
  virtual ~Node() = default;
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;
};

using NodeFactory = std::function<std::unique_ptr<Node>(ServiceContext&)>;

/// Heartbeat writer: publishes the process's ServiceStatus (state, counters, last error) on
/// apo/status every `period`.
class StatusReporter {
 public:
  StatusReporter(Participant& participant, const ServiceInfo& info,
                 std::chrono::milliseconds period, Loop& loop);
  /// Publishes one heartbeat now with `state`.
  void publish(msg::ServiceState state);

 private:
  Participant& participant_;
  const ServiceInfo& info_;
  Writer<msg::ServiceStatus> writer_;
  std::string host_;
  int pid_;
  std::chrono::steady_clock::time_point start_;
  std::uint64_t sequence_ = 0;
};

/// Blocks SIGINT and SIGTERM in the calling thread and in every thread it creates afterwards (so
/// construct it before the participant), and turns them into Loop::stop() on a dedicated thread.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
  void start(Loop& loop);

 private:
  sigset_t set_{};
  std::thread thread_;
  std::atomic<bool> done_{false};
};

/// Parsed common command line.
struct ServiceArgs {
  DdsOptions dds;
  std::optional<std::string> config_file;
  bool help = false;
};

/// Parses argv (after environment defaults). Throws std::invalid_argument naming the bad
/// argument.
ServiceArgs parse_service_args(int argc, const char* const* argv);

/// Loads a JSON file; throws std::runtime_error naming the file and the parse error position.
nlohmann::json load_config_file(const std::string& path);

/// Says at start-up what a stage's publication ledger brought back (its README, "After a
/// restart"): a file that was ignored as a warning, also recorded in `health` for the heartbeat;
/// otherwise, when it holds segments, "[info] STAGE: N segments DONE before the restart (FILE);
/// they are not DONE or published again unless their inputs change". `done` is a past
/// participle ("planned", "executed", "classified").
void report_recovery(const PersistentLedger& ledger, Health& health, std::string_view stage,
                     std::string_view done);

/// Runs the service until SIGINT or SIGTERM. Returns the process exit code: 0 after a clean
/// stop, 1 on a startup error (printed once), 2 on a bad command line.
int service_main(int argc, char** argv, const ServiceInfo& info, const NodeFactory& make_node);

}  // namespace apo::dds

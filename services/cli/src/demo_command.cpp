// apo demo: the paper's demonstration through the whole pipeline, over real processes. The
// sensor simulator and the five stages run as separate processes under apo launch's supervisor
// (the launch file's services, pointed at the scenario); the demo listens on the pipeline's
// topics, prints each task as soon as its execution result is in (or its transition failed),
// judges it against the simulator's ground truth file, writes a JSON summary and stops every
// process it started.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/common/params.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/topics.hpp"
#include "apo/launch/launch_file.hpp"
#include "commands.hpp"
#include "demo_pipeline.hpp"
#include "demo_report.hpp"
#include "demo_setup.hpp"

namespace apo::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage =
    "usage: apo demo [SCENARIO] [--recognizer pcl|ppf] [--summary FILE] [--timeout S]\n"
    "                [--time-scale X] [--repeat N] [--launch FILE] [--restart POLICY] [--keep]\n"
    "                [--verbose]\n"
    "                [--domain N] [--profile FILE]\n"
    "Runs a demonstration scenario (default: paper, the castle onto the table, the block onto\n"
    "the castle, the stick into the block's hole) through the whole pipeline: apo-sensor-sim and\n"
    "the five stages as separate processes on DDS domain N. Prints each task when its execution\n"
    "result is in (a task whose transition failed at once); exits 0 only if every task was\n"
    "recognized and verified.\n"
    "  SCENARIO         a name from deploy/scenarios (paper, corner, slot, bridge, channel_a..d,\n"
    "                   soak) or a scenario file\n"
    "  --recognizer R   pcl (default) or ppf\n"
    "  --summary FILE   write the JSON summary here (format: services/cli/README.md)\n"
    "  --timeout S      give up after S seconds (default: the scenario's length + 60 s)\n"
    "  --time-scale X   play the scenario X times faster than real time (default 1)\n"
    "  --repeat N       play the scenario's loop N times (a cyclic scenario, e.g. soak)\n"
    "  --launch FILE    the launch file (default deploy/launch/pipeline.json)\n"
    "  --restart P      never (default: a stage that ends fails the demo), on-failure or\n"
    "                   always: the launcher restarts a stage that ends, and it recovers its\n"
    "                   state (kill one with kill -9 and watch)\n"
    "  --keep           keep the run directory (configs, ground truth, log) after a success\n"
    "  --verbose        copy the processes' output to stderr as it comes\n";

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInterrupted = 130;
constexpr auto kPollPeriod = std::chrono::milliseconds(20);
constexpr auto kStopTimeout = std::chrono::seconds(20);
constexpr std::size_t kOutputLinesOnFailure = 15;
constexpr auto kSettleAfterRestart = std::chrono::seconds(3);
constexpr auto kSettleTimeout = std::chrono::seconds(30);
constexpr auto kEndGrace = std::chrono::seconds(1);

std::string seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", s);
  return text;
}

// `text` in lines of at most `width` columns (words longer than that stay whole), each starting
// with `indent`.
std::string wrapped(const std::string& text, const std::string& indent, std::size_t width) {
  std::string out;
  std::string line = indent;
  std::size_t columns = indent.size();
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string::npos) {
      end = text.size();
    }
    const std::string word = text.substr(start, end - start);
    // Columns, not bytes: UTF-8 continuation bytes take none.
    const auto word_columns =
        static_cast<std::size_t>(std::count_if(word.begin(), word.end(), [](char c) {
          return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
        }));
    if (columns > indent.size() && columns + 1 + word_columns > width) {
      out += line + '\n';
      line = indent;
      columns = indent.size();
    }
    if (columns > indent.size()) {
      line += ' ';
      ++columns;
    }
    line += word;
    columns += word_columns;
    start = end + 1;
  }
  if (columns > indent.size()) {
    out += line + '\n';
  }
  return out;
}

// The demo's state while it runs.
class DemoRun {
 public:
  DemoRun(DemoSetup& setup, PipelineProcesses& pipeline, DemoTracker& tracker)
      : setup_(setup), pipeline_(pipeline), tracker_(tracker), start_(Clock::now()) {}

  // Reads the supervisor's news: readiness, the ground truth once the simulator is up, and any
  // stage that ends (an error: nothing may stop during the demo).
  void poll() {
    for (const PipelineEvent& e : pipeline_.poll()) {
      switch (e.kind) {
        case PipelineEvent::Kind::kStarted:
          break;
        case PipelineEvent::Kind::kReady:
          last_ready_ = Clock::now();
          if (e.service == setup_.simulator_service && !tracker_.has_truth()) {
            read_truth();
          }
          if (!up_ && pipeline_.all_ready()) {
            up_ = true;
            startup_s_ = elapsed_s();
            print_up();
          }
          break;
        case PipelineEvent::Kind::kEnded:
          if (e.line.find(", restarting in ") != std::string::npos) {
            std::cout << "  " << e.line << '\n' << std::flush;
            restarts_.push_back({{"service", e.service}, {"at_s", elapsed_s()}, {"line", e.line}});
            break;
          }
          fail("stage " + e.service + " ended during the demo: " + e.line, e.service);
          break;
        case PipelineEvent::Kind::kGone:
          fail(e.line, "");
          break;
      }
    }
  }

  void print_finished() {
    for (const std::uint64_t id : tracker_.take_finished()) {
      std::cout << tracker_.task_text(id) << std::flush;
    }
  }

  void on_status(const msg::ServiceStatus& s) { status_[s.service()] = s; }

  bool failed() const { return error_.has_value(); }
  const std::optional<std::string>& error() const { return error_; }
  void fail(const std::string& error, const std::string& stage) {
    if (error_) {
      return;  // the first error is the cause; the rest follow from it
    }
    error_ = error;
    std::cerr << "apo demo: " << error << '\n';
    if (!stage.empty()) {
      const std::vector<std::string> lines = pipeline_.recent_output(stage);
      const std::size_t from =
          lines.size() > kOutputLinesOnFailure ? lines.size() - kOutputLinesOnFailure : 0;
      if (from < lines.size()) {
        std::cerr << "  last output of " << stage << ":\n";
      }
      for (std::size_t i = from; i < lines.size(); ++i) {
        std::cerr << "    " << lines[i] << '\n';
      }
    }
  }

  // What every stage last said about itself on apo/status, for a failed run.
  void print_stage_errors() const {
    for (const auto& [name, s] : status_) {
      if (!s.last_error().empty() || s.dropped_invalid() > 0) {
        std::cerr << "  " << name << " (pid " << s.pid() << "): " << s.dropped_invalid()
                  << " invalid samples dropped"
                  << (s.last_error().empty() ? "" : "; last error: " + s.last_error()) << '\n';
      }
    }
  }

  nlohmann::json stages_json() const {
    nlohmann::json out = nlohmann::json::array();
    for (const launch::ServiceSpec& spec : setup_.launch.services) {
      nlohmann::json j = {{"name", spec.name}, {"command", spec.command}, {"pid", nullptr}};
      if (const auto pid = pipeline_.service_pids().find(spec.name);
          pid != pipeline_.service_pids().end()) {
        j["pid"] = pid->second;
      }
      if (const auto s = status_.find(spec.name); s != status_.end()) {
        j["received"] = s->second.received();
        j["published"] = s->second.published();
        j["dropped_invalid"] = s->second.dropped_invalid();
        j["last_error"] = s->second.last_error();
      }
      out.push_back(j);
    }
    return out;
  }

  const nlohmann::json& restarts() const { return restarts_; }
  // After a restart: every stage up again, and for long enough to have caught up from history
  // (so a sample it published again would have been counted).
  bool settled_after_restarts() const {
    return restarts_.empty() ||
           (pipeline_.all_ready() && Clock::now() - last_ready_ > kSettleAfterRestart);
  }

  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  std::optional<double> startup_s() const { return startup_s_; }

 private:
  void read_truth() {
    try {
      Truth truth = load_truth(setup_.truth_file);
      if (truth.tasks.size() != setup_.task_count()) {
        fail("the ground truth has " + std::to_string(truth.tasks.size()) +
                 " tasks, the scenario " + std::to_string(setup_.task_count()),
             "");
      }
      tracker_.set_truth(std::move(truth));
    } catch (const std::exception& e) {
      fail(std::string("cannot read the simulator's ground truth: ") + e.what(),
           setup_.simulator_service);
    }
  }

  void print_up() const {
    std::cout << "  pipeline up in " << seconds(*startup_s_) << " s:";
    bool first = true;
    for (const launch::ServiceSpec& spec : setup_.launch.services) {
      const auto pid = pipeline_.service_pids().find(spec.name);
      std::cout << (first ? " " : ", ") << spec.name << " (pid "
                << (pid == pipeline_.service_pids().end() ? 0 : pid->second) << ")";
      first = false;
    }
    std::cout << '\n' << std::flush;
  }

  DemoSetup& setup_;
  PipelineProcesses& pipeline_;
  DemoTracker& tracker_;
  Clock::time_point start_;
  bool up_ = false;
  std::optional<double> startup_s_;
  std::optional<std::string> error_;
  std::map<std::string, msg::ServiceStatus> status_;
  nlohmann::json restarts_ = nlohmann::json::array();
  Clock::time_point last_ready_ = Clock::now();
};

// Samples received per segment on a topic (a restarted stage must not publish one again).
nlohmann::json per_segment(const std::map<std::uint64_t, int>& counts) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [segment, n] : counts) {
    j[std::to_string(segment)] = n;
  }
  return j;
}

struct Options {
  DemoSetupOptions setup;
  dds::DdsOptions dds;
  std::optional<fs::path> summary_file;
  std::optional<double> timeout_s;
  RecognitionTolerance tolerance;
  bool keep = false;
  bool verbose = false;
};

Options parse_options(int argc, char** argv) {
  const Args args(argc, argv,
                  {"--recognizer", "--summary", "--timeout", "--time-scale", "--repeat", "--launch",
                   "--restart"},
                  {"--keep", "--verbose"});
  Options o;
  o.dds = args.dds();
  if (args.positional().size() > 1) {
    throw UsageError("one scenario only (got '" + args.positional()[0] + "' and '" +
                     args.positional()[1] + "')");
  }
  if (!args.positional().empty()) {
    o.setup.scenario = args.positional()[0];
  }
  o.setup.recognizer = args.value("--recognizer").value_or("pcl");
  if (o.setup.recognizer != "pcl" && o.setup.recognizer != "ppf") {
    throw UsageError("--recognizer: expected pcl or ppf, got '" + o.setup.recognizer + "'");
  }
  o.setup.domain_id = o.dds.domain_id;
  o.setup.profile_file = o.dds.profile_file;
  o.setup.time_scale = args.number("--time-scale", 1.0);
  if (!(o.setup.time_scale > 0.0 && o.setup.time_scale <= 100.0)) {
    throw UsageError("--time-scale: expected a number in (0, 100]");
  }
  if (args.has("--repeat")) {
    const double repeat = args.number("--repeat", 1.0);
    if (!(repeat >= 1.0 && repeat <= 100000.0 && std::floor(repeat) == repeat)) {
      throw UsageError("--repeat: expected a whole number from 1 to 100000");
    }
    o.setup.repeat = static_cast<int>(repeat);
  }
  if (args.has("--timeout")) {
    o.timeout_s = args.number("--timeout", 0.0);
    if (!(*o.timeout_s > 0.0)) {
      throw UsageError("--timeout: expected a positive number of seconds");
    }
  }
  if (const auto file = args.value("--summary")) {
    o.summary_file = *file;
  }
  if (const auto file = args.value("--launch")) {
    o.setup.launch_file = *file;
  }
  if (const auto policy = args.value("--restart")) {
    if (*policy == "never") {
      o.setup.restart = launch::RestartPolicy::kNever;
    } else if (*policy == "on-failure") {
      o.setup.restart = launch::RestartPolicy::kOnFailure;
    } else if (*policy == "always") {
      o.setup.restart = launch::RestartPolicy::kAlways;
    } else {
      throw UsageError("--restart: expected never, on-failure or always, got '" + *policy + "'");
    }
  }
  o.keep = args.has("--keep");
  o.verbose = args.has("--verbose");
  return o;
}

bool write_summary(const fs::path& file, const nlohmann::json& summary) {
  std::ofstream out(file);
  out << summary.dump(2) << '\n';
  if (!out) {
    std::cerr << "apo demo: cannot write the summary to " << file.string() << '\n';
    return false;
  }
  return true;
}

}  // namespace

int demo_command(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]) == "-h" || std::string_view(argv[i]) == "--help") {
      std::cout << kUsage;
      return kExitOk;
    }
  }
  Options options;
  try {
    options = parse_options(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "apo demo: " << e.what() << '\n' << kUsage;
    return kExitUsage;
  }

  // Everything that can be checked before a process starts: the scenario, the launch file, the
  // stages' programs and configs.
  DemoSetup setup;
  try {
    setup = prepare_demo(options.setup);
  } catch (const std::invalid_argument& e) {
    std::cerr << "apo demo: " << e.what() << '\n';
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "apo demo: " << e.what() << '\n';
    return kExitFailed;
  }
  const double timeout_s =
      options.timeout_s.value_or(60.0 + setup.scenario_duration_s / options.setup.time_scale);
  std::cout << "apo demo: scenario '" << setup.scenario.name << "', " << setup.task_count()
            << " tasks";
  if (setup.playback.passes > 1) {
    std::cout << " (tasks " << setup.playback.loop_first_task + 1 << "–"
              << setup.playback.scenario_tasks << " played " << setup.playback.passes << " times)";
  }
  std::cout << ", " << seconds(setup.scenario_duration_s) << " s of demonstration";
  if (options.setup.time_scale != 1.0) {
    std::cout << " played at " << options.setup.time_scale << "x";
  }
  std::cout << "; recognizer " << options.setup.recognizer << "; domain " << options.setup.domain_id
            << '\n';
  if (!setup.scenario.description.empty()) {
    std::cout << wrapped(setup.scenario.description, "  ", 100);
  }
  std::cout << "  run directory " << setup.run_directory.string() << '\n' << std::flush;

  DemoTracker tracker(setup.scenario.models, options.setup.time_scale, options.tolerance);
  int exit_code = kExitFailed;
  bool interrupted = false;
  nlohmann::json summary;
  std::map<std::uint64_t, int> plans_received;
  std::map<std::uint64_t, int> results_received;
  {
    // The supervisor is forked while this process has no threads yet.
    std::unique_ptr<PipelineProcesses> pipeline;
    try {
      pipeline = std::make_unique<PipelineProcesses>(setup.launch, setup.log_file);
    } catch (const std::exception& e) {
      std::cerr << "apo demo: cannot start the pipeline: " << e.what() << '\n';
      return kExitFailed;
    }
    pipeline->set_echo(options.verbose);
    DemoRun run(setup, *pipeline, tracker);
    try {
      dds::StopOnSignals stop_on_signals;  // before the participant's threads exist
      dds::Participant participant("apo-demo", options.dds);
      dds::Loop loop(&participant.health());
      dds::Reader<msg::SegmentEvent> events(participant, dds::kSegmentEvent);
      dds::Reader<msg::WorldModel> worlds(participant, dds::kWorldModel);
      dds::Reader<msg::RelationTransition> transitions(participant, dds::kRelationTransition);
      dds::Reader<msg::TaskPlan> plans(participant, dds::kTaskPlan);
      dds::Reader<msg::ExecutionResult> results(participant, dds::kExecutionResult);
      dds::Reader<msg::ServiceStatus> status(participant, dds::kStatus);
      loop.on(events, [&](msg::SegmentEvent& m) { tracker.on_event(m); });
      loop.on(worlds, [&](msg::WorldModel& m) { tracker.on_world(m); });
      loop.on(transitions, [&](msg::RelationTransition& m) {
        tracker.on_transition(m);
        run.print_finished();  // a failed transition ends its task
      });
      loop.on(plans, [&](msg::TaskPlan& m) {
        ++plans_received[m.segment_id()];
        tracker.on_plan(m);
      });
      loop.on(results, [&](msg::ExecutionResult& m) {
        ++results_received[m.segment_id()];
        tracker.on_result(m, dds::now_ns());
        run.print_finished();
      });
      loop.on(status, [&](msg::ServiceStatus& m) { run.on_status(m); });
      loop.every(kPollPeriod, [&] {
        run.poll();
        run.print_finished();  // results that came before the ground truth was read
      });
      stop_on_signals.start(loop);
      const bool finished = loop.run_until([&] { return tracker.all_done() || run.failed(); },
                                           std::chrono::duration_cast<std::chrono::nanoseconds>(
                                               std::chrono::duration<double>(timeout_s)));
      if (finished && !run.failed() && !loop.stopped() &&
          options.setup.restart != launch::RestartPolicy::kNever) {
        // A stage killed just before the last result is restarted after it: wait a moment for
        // such an end, then for the restarted stages to catch up.
        const auto done_at = Clock::now();
        loop.run_until(
            [&] {
              return (Clock::now() - done_at > kEndGrace && run.settled_after_restarts()) ||
                     run.failed();
            },
            kSettleTimeout);
      }
      interrupted = loop.stopped();
      run.poll();
      run.print_finished();
      if (interrupted) {
        run.fail("interrupted; stopping the pipeline", "");
      } else if (!finished && !run.failed()) {
        run.fail("timed out after " + seconds(timeout_s) + " s with " +
                     std::to_string(tracker.done_count()) + " of " +
                     std::to_string(setup.task_count()) + " tasks done",
                 "");
        // Where each unfinished task got stuck, and what the stages say about themselves.
        for (const std::string& line : tracker.stuck_report()) {
          std::cerr << "  " << line << '\n';
        }
        run.print_stage_errors();
      }
    } catch (const std::exception& e) {
      run.fail(e.what(), "");
    }
    const int supervisor_status = pipeline->stop(kStopTimeout);
    for (const std::uint64_t id : tracker.extra_segments()) {
      run.fail("the segmenter found a task the scenario does not have (segment " +
                   std::to_string(id) + ")",
               "");
    }

    const bool ok = !run.failed() && tracker.all_ok();
    summary = {
        {"format", "apo-demo-summary/1"},
        {"scenario", setup.scenario.name},
        {"scenario_file", setup.scenario_file.string()},
        {"recognizer", options.setup.recognizer},
        {"domain_id", options.setup.domain_id},
        {"time_scale", options.setup.time_scale},
        {"repeat", options.setup.repeat},
        {"ok", ok},
        {"error", run.error() ? nlohmann::json(*run.error()) : nlohmann::json()},
        {"interrupted", interrupted},
        {"tasks_expected", setup.task_count()},
        {"tasks_done", tracker.done_count()},
        {"tasks_ok", tracker.ok_count()},
        {"extra_segments", tracker.extra_segments()},
        {"task_models", tracker.task_models()},
        {"tasks", tracker.tasks_json()},
        {"stages", run.stages_json()},
        {"restart", options.setup.restart == launch::RestartPolicy::kNever       ? "never"
                    : options.setup.restart == launch::RestartPolicy::kOnFailure ? "on-failure"
                                                                                 : "always"},
        {"restarts", run.restarts()},
        {"samples_per_segment",
         {{"task_plan", per_segment(plans_received)},
          {"execution_result", per_segment(results_received)}}},
        {"supervisor_exit_status", supervisor_status},
        {"startup_s", run.startup_s() ? nlohmann::json(*run.startup_s()) : nullptr},
        {"wall_time_s", run.elapsed_s()},
        {"run_directory", setup.run_directory.string()}};
    exit_code = ok ? kExitOk : interrupted ? kExitInterrupted : kExitFailed;
  }

  const bool keep = options.keep || exit_code != kExitOk;
  if (!keep) {
    std::error_code ec;
    fs::remove_all(setup.run_directory, ec);
    summary["run_directory"] = nullptr;
  }
  if (options.summary_file && !write_summary(*options.summary_file, summary)) {
    exit_code = kExitFailed;
  }
  std::cout << "apo demo: " << tracker.ok_count() << " of " << setup.task_count()
            << " tasks recognized and verified";
  const std::vector<std::string> models = tracker.task_models();
  if (!models.empty()) {
    std::cout << "; task models";
    for (std::size_t i = 0; i < models.size(); ++i) {
      std::cout << (i == 0 ? " " : ", ") << models[i];
    }
  }
  std::cout << '\n';
  if (options.summary_file) {
    std::cout << "  summary " << options.summary_file->string() << '\n';
  }
  if (keep) {
    std::cout << "  configs, ground truth and log in " << setup.run_directory.string() << '\n';
  }
  return exit_code;
}

}  // namespace apo::cli

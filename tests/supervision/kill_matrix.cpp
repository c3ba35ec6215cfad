// The kill matrix of issue 10: `apo demo paper --restart on-failure` with one of its six
// processes (the simulator included) killed with SIGKILL at one of three moments of task k
// (k = 1, 2, 3): while the person moves, between the capture request and the post world model,
// and during the executor's run. The launcher restarts it with the shipped restart policy. A run
// passes when every task is recognized and verified and the demo received exactly one plan and
// one execution result per segment.
//
//   kill_matrix --all                      the 54 runs
//   kill_matrix --sample N [--seed S]      N runs drawn with a seeded generator (CI)
//   kill_matrix --case STAGE:MOMENT:K      one run (MOMENT: moving, capture, executing)
//   options: --time-scale X (default 2), --json FILE (the results), --verbose, --list (print the
//   runs, run nothing)
//
// It kills only processes it started: the demo is its child, and the stage's pid is the one the
// demo's launcher reported for that run ("[launch] NAME started (pid N)").

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <sys/prctl.h>
#include <sys/wait.h>

#include "process.hpp"
#include "test_domain.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::vector<std::string> kStages = {"sensor-sim",          "segmenter", "recognizer",
                                          "relation-classifier", "planner",   "executor"};
const std::vector<std::string> kMoments = {"moving", "capture", "executing"};
constexpr int kTasks = 3;

struct Case {
  std::string stage;
  std::string moment;
  int task = 1;
  std::string name() const { return stage + ":" + moment + ":" + std::to_string(task); }
};

struct Options {
  std::vector<Case> cases;
  double time_scale = 2.0;
  std::optional<fs::path> json_file;
  bool verbose = false;
};

struct Outcome {
  Case c;
  bool ok = false;
  bool killed = false;
  std::string reason;
  int tasks_ok = 0;
  int restarts = 0;
  double wall_s = 0.0;
  nlohmann::json samples;
};

std::vector<Case> all_cases() {
  std::vector<Case> out;
  for (const std::string& stage : kStages) {
    for (const std::string& moment : kMoments) {
      for (int k = 1; k <= kTasks; ++k) {
        out.push_back({stage, moment, k});
      }
    }
  }
  return out;
}

// The line that marks the moment of task k, and how long after it to kill [s of demonstration].
bool is_trigger(const Case& c, const std::string& line) {
  const std::string k = std::to_string(c.task);
  if (c.moment == "moving") {
    return line.find("segmenter: segment " + k + " task_started") != std::string::npos;
  }
  if (c.moment == "capture") {
    return line.find("segmenter: capture request ") != std::string::npos &&
           line.find("(post segment " + k + ")") != std::string::npos;
  }
  return line.find("executor: segment " + k + ": executing") != std::string::npos;
}

Outcome run_case(const Case& c, const Options& o) {
  Outcome out;
  out.c = c;
  const fs::path dir =
      fs::temp_directory_path() / ("apo-kill-matrix-" + std::to_string(::getpid()) + "-" + c.stage +
                                   "-" + c.moment + "-" + std::to_string(c.task));
  fs::create_directories(dir);
  const fs::path summary = dir / "summary.json";
  const std::string apo = apo::testing::bin_dir() + "/apo";
  std::vector<std::string> argv = {apo,
                                   "demo",
                                   "paper",
                                   "--restart",
                                   "on-failure",
                                   "--verbose",
                                   "--summary",
                                   summary.string(),
                                   "--domain",
                                   std::to_string(apo::testing::claimed_domain()),
                                   "--time-scale",
                                   std::to_string(o.time_scale)};
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    out.reason = "pipe failed";
    return out;
  }
  const auto start = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    std::vector<char*> args;
    for (std::string& a : argv) {
      args.push_back(a.data());
    }
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    std::perror("execv");
    ::_exit(127);
  }
  ::close(fds[1]);
  std::map<std::string, pid_t> pids;
  std::optional<Clock::time_point> kill_at;
  std::deque<std::string> recent;
  std::string buffer;
  const std::regex started(R"(^\[launch\] (\S+) started \(pid (\d+)\))");
  const auto deadline = start + std::chrono::seconds(240);
  bool eof = false;
  while (!eof && Clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    ::poll(&p, 1, 20);
    if ((p.revents & (POLLIN | POLLHUP)) != 0) {
      char chunk[4096];
      const ssize_t n = ::read(fds[0], chunk, sizeof(chunk));
      if (n <= 0) {
        eof = true;
      } else {
        buffer.append(chunk, static_cast<std::size_t>(n));
      }
    }
    for (std::size_t nl; (nl = buffer.find('\n')) != std::string::npos;) {
      const std::string line = buffer.substr(0, nl);
      buffer.erase(0, nl + 1);
      if (o.verbose) {
        std::cerr << "    | " << line << '\n';
      }
      recent.push_back(line);
      if (recent.size() > 80) {
        recent.pop_front();
      }
      std::smatch m;
      if (std::regex_search(line, m, started)) {
        pids[m[1]] = static_cast<pid_t>(std::stol(m[2]));
      }
      if (!out.killed && !kill_at && is_trigger(c, line)) {
        // While the person moves: a moment into the motion; the other moments at once.
        kill_at =
            Clock::now() + (c.moment == "moving"
                                ? std::chrono::milliseconds(static_cast<int>(600 / o.time_scale))
                                : std::chrono::milliseconds(0));
      }
    }
    if (!out.killed && kill_at && Clock::now() >= *kill_at) {
      const auto it = pids.find(c.stage);
      if (it == pids.end()) {
        out.reason = "no pid for " + c.stage;
        break;
      }
      ::kill(it->second, SIGKILL);  // a process of this run's demo, by its pid
      out.killed = true;
      if (o.verbose) {
        std::cerr << "    killed " << c.stage << " (pid " << it->second << ")\n";
      }
    }
  }
  if (!eof) {
    ::kill(pid, SIGTERM);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(fds[0]);
  out.wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  nlohmann::json s;
  try {
    std::ifstream in(summary);
    s = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    out.reason = out.reason.empty() ? std::string("no summary: ") + e.what() : out.reason;
  }
  if (s.is_object()) {
    out.tasks_ok = s.value("tasks_ok", 0);
    out.restarts = static_cast<int>(s.value("restarts", nlohmann::json::array()).size());
    out.samples = s.value("samples_per_segment", nlohmann::json::object());
    std::string why;
    if (!out.killed) {
      why = "the moment never came (no kill)";
    } else if (out.restarts < 1) {
      why = "no restart";
    } else if (!s.value("ok", false) || out.tasks_ok != kTasks) {
      why = std::to_string(out.tasks_ok) + "/3 verified: " +
            (s["error"].is_string() ? s["error"].get<std::string>() : std::string("not ok"));
    } else {
      for (const char* topic : {"task_plan", "execution_result"}) {
        for (int k = 1; k <= kTasks; ++k) {
          const nlohmann::json& t = out.samples.value(topic, nlohmann::json::object());
          const int n = t.value(std::to_string(k), 0);
          if (n != 1 && why.empty()) {
            why = std::to_string(n) + " " + topic + " samples for segment " + std::to_string(k);
          }
        }
      }
    }
    if (out.reason.empty()) {
      out.reason = why;
    }
  }
  out.ok = out.reason.empty();
  if (!out.ok && !o.verbose) {
    for (const std::string& line : recent) {
      std::cerr << "    | " << line << '\n';
    }
  }
  std::error_code ec;
  if (out.ok) {
    fs::remove_all(dir, ec);
  }
  return out;
}

int usage(const std::string& error) {
  std::cerr << "kill_matrix: " << error
            << "\nusage: kill_matrix --all | --sample N [--seed S] | --case STAGE:MOMENT:K ..."
               " [--time-scale X] [--json FILE] [--verbose] [--list]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::optional<int> sample;
  unsigned seed = 1;
  bool all = false;
  bool list = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        throw std::invalid_argument(a + " needs a value");
      }
      return argv[++i];
    };
    try {
      if (a == "--all") {
        all = true;
      } else if (a == "--list") {
        list = true;
      } else if (a == "--sample") {
        sample = std::stoi(value());
      } else if (a == "--seed") {
        seed = static_cast<unsigned>(std::stoul(value()));
      } else if (a == "--case") {
        const std::string v = value();
        const std::size_t c1 = v.find(':');
        const std::size_t c2 = v.rfind(':');
        if (c1 == std::string::npos || c1 == c2) {
          return usage("--case: expected STAGE:MOMENT:K, got '" + v + "'");
        }
        Case c{v.substr(0, c1), v.substr(c1 + 1, c2 - c1 - 1), std::stoi(v.substr(c2 + 1))};
        if (std::find(kStages.begin(), kStages.end(), c.stage) == kStages.end() ||
            std::find(kMoments.begin(), kMoments.end(), c.moment) == kMoments.end() || c.task < 1 ||
            c.task > kTasks) {
          return usage("--case: unknown stage, moment or task in '" + v + "'");
        }
        o.cases.push_back(c);
      } else if (a == "--time-scale") {
        o.time_scale = std::stod(value());
      } else if (a == "--json") {
        o.json_file = value();
      } else if (a == "--verbose") {
        o.verbose = true;
      } else {
        return usage("unknown argument '" + a + "'");
      }
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  if (all) {
    o.cases = all_cases();
  } else if (sample) {
    std::vector<Case> cases = all_cases();
    std::mt19937 rng(seed);
    std::shuffle(cases.begin(), cases.end(), rng);
    cases.resize(std::min<std::size_t>(static_cast<std::size_t>(*sample), cases.size()));
    o.cases = cases;
  }
  if (o.cases.empty()) {
    return usage("no runs (--all, --sample N or --case)");
  }
  if (list) {
    for (const Case& c : o.cases) {
      std::printf("%s\n", c.name().c_str());
    }
    return 0;
  }
  int ok = 0;
  nlohmann::json results = nlohmann::json::array();
  for (std::size_t i = 0; i < o.cases.size(); ++i) {
    const Outcome r = run_case(o.cases[i], o);
    ok += r.ok ? 1 : 0;
    std::printf(
        "[%zu/%zu] kill -9 %-19s %-9s task %d: %s (%d/3 verified, %d restarts, %.1f s)%s%s\n",
        i + 1, o.cases.size(), r.c.stage.c_str(), r.c.moment.c_str(), r.c.task,
        r.ok ? "ok" : "FAILED", r.tasks_ok, r.restarts, r.wall_s, r.ok ? "" : ": ",
        r.reason.c_str());
    std::fflush(stdout);
    results.push_back({{"stage", r.c.stage},
                       {"moment", r.c.moment},
                       {"task", r.c.task},
                       {"ok", r.ok},
                       {"reason", r.reason},
                       {"tasks_ok", r.tasks_ok},
                       {"restarts", r.restarts},
                       {"wall_s", r.wall_s},
                       {"samples_per_segment", r.samples}});
  }
  std::printf("kill matrix: %d of %zu runs ok\n", ok, o.cases.size());
  if (o.json_file) {
    std::ofstream(*o.json_file) << nlohmann::json{{"runs", results.size()},
                                                  {"ok", ok},
                                                  {"time_scale", o.time_scale},
                                                  {"results", results}}
                                       .dump(2)
                                << '\n';
  }
  return ok == static_cast<int>(o.cases.size()) ? 0 : 1;
}

// The soak of issue 10: `apo demo soak --repeat N` (deploy/scenarios/soak.json, its loop played
// N times: the block moved beside the castle and back) through the whole pipeline for a given
// time, the resident memory (VmRSS of /proc/PID/status) of every stage sampled every few seconds.
// At the end it prints per stage the RSS once the warm-up is over (5 minutes by default), at the
// end, the growth in % and the trend of a least-squares line over the samples after the warm-up,
// and the tasks demonstrated, verified and lost. Exit 0 only if no task was lost (every task of
// every pass recognized and verified, no extra segment) and no stage grew by more than
// --max-growth percent.
//
//   soak [--minutes M] (default 30)  [--warmup-minutes W] (5)  [--sample-s S] (5)
//        [--max-growth PCT] (5)  [--time-scale X] (1)  [--out DIR]  [--verbose]
//
// Not a ctest (half an hour). It starts only the demo, as its child, and signals only that child
// (by its pid; the demo stops its own pipeline); the stages' pids are the ones the demo's
// launcher reported ("[launch] NAME started (pid N)"), read only. Its DDS domain is its own
// (test_domain.hpp). In --out (default $TMPDIR/apo-soak-PID) it leaves samples.csv (time and
// VmRSS / RssAnon of every stage), demo.log (everything the demo and the stages printed),
// summary.json (the demo's) and soak.json (the figures).

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <sys/prctl.h>
#include <sys/wait.h>

#include "apo/sensor_sim/scenario.hpp"
#include "apo/sensor_sim/simulator.hpp"
#include "process.hpp"
#include "test_domain.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::vector<std::string> kStages = {"sensor-sim",          "segmenter", "recognizer",
                                          "relation-classifier", "planner",   "executor"};

volatile sig_atomic_t g_stop = 0;
void on_signal(int /*sig*/) { g_stop = 1; }

struct Options {
  double minutes = 30.0;
  double warmup_minutes = 5.0;
  double sample_s = 5.0;
  double max_growth_pct = 5.0;
  double time_scale = 1.0;
  std::optional<fs::path> out;
  bool verbose = false;
};

struct Memory {
  long rss_kib = -1;
  long anon_kib = -1;
};

// VmRSS and RssAnon of a process [KiB], or -1 if it is gone.
Memory read_memory(pid_t pid) {
  Memory m;
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) {
      m.rss_kib = std::stol(line.substr(6));
    } else if (line.rfind("RssAnon:", 0) == 0) {
      m.anon_kib = std::stol(line.substr(8));
    }
  }
  return m;
}

struct Sample {
  double t_s = 0.0;  // since the pipeline was up
  int tasks_done = 0;
  std::map<std::string, Memory> memory;
};

std::string mib(long kib) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", static_cast<double>(kib) / 1024.0);
  return text;
}

// Least-squares slope of y over t [units of y per hour].
double slope_per_hour(const std::vector<std::pair<double, double>>& points) {
  if (points.size() < 2) {
    return 0.0;
  }
  double st = 0.0;
  double sy = 0.0;
  for (const auto& [t, y] : points) {
    st += t;
    sy += y;
  }
  const double n = static_cast<double>(points.size());
  const double mt = st / n;
  const double my = sy / n;
  double num = 0.0;
  double den = 0.0;
  for (const auto& [t, y] : points) {
    num += (t - mt) * (y - my);
    den += (t - mt) * (t - mt);
  }
  return den > 0.0 ? num / den * 3600.0 : 0.0;
}

int usage(const std::string& error) {
  std::cerr << "soak: " << error
            << "\nusage: soak [--minutes M] [--warmup-minutes W] [--sample-s S] [--max-growth PCT]"
               " [--time-scale X] [--out DIR] [--verbose]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto number = [&]() -> double {
      if (i + 1 >= argc) {
        throw std::invalid_argument(a + " needs a value");
      }
      return std::stod(argv[++i]);
    };
    try {
      if (a == "--minutes") {
        o.minutes = number();
      } else if (a == "--warmup-minutes") {
        o.warmup_minutes = number();
      } else if (a == "--sample-s") {
        o.sample_s = number();
      } else if (a == "--max-growth") {
        o.max_growth_pct = number();
      } else if (a == "--time-scale") {
        o.time_scale = number();
      } else if (a == "--out") {
        if (i + 1 >= argc) {
          return usage("--out needs a value");
        }
        o.out = argv[++i];
      } else if (a == "--verbose") {
        o.verbose = true;
      } else if (a == "-h" || a == "--help") {
        return usage("help");
      } else {
        return usage("unknown argument '" + a + "'");
      }
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  if (!(o.minutes > 0.0) || !(o.warmup_minutes >= 0.0) || o.warmup_minutes >= o.minutes ||
      !(o.sample_s > 0.0) || !(o.time_scale > 0.0)) {
    return usage("need 0 <= warm-up < minutes, a positive sample period and time scale");
  }

  // As many passes of the loop as fill the time (the demo plays at the time scale).
  const char* source = std::getenv("APO_SOURCE_DIR");
  if (source == nullptr) {
    return usage("APO_SOURCE_DIR is not set (run it through tests/supervision/soak)");
  }
  const fs::path scenario_file = fs::path(source) / "deploy" / "scenarios" / "soak.json";
  const apo::sensor_sim::Scenario scenario = apo::sensor_sim::load_scenario(scenario_file);
  const apo::sensor_sim::Playback one = apo::sensor_sim::make_playback(scenario, 30.0, 1);
  const double wanted_s = o.minutes * 60.0 * o.time_scale;
  const int passes = std::max(
      1, static_cast<int>(std::ceil((wanted_s - one.duration_s) / one.period_s - 1e-9)) + 1);
  const apo::sensor_sim::Playback play = apo::sensor_sim::make_playback(scenario, 30.0, passes);

  const fs::path out =
      o.out.value_or(fs::temp_directory_path() / ("apo-soak-" + std::to_string(::getpid())));
  fs::create_directories(out);
  const fs::path summary_file = out / "summary.json";
  const int domain = apo::testing::claimed_domain();
  std::printf(
      "soak: apo demo soak --repeat %d (%zu tasks, %.1f min of demonstration at %gx) on domain "
      "%d; RSS every %g s, warm-up %g min, limit +%g %%; output in %s\n",
      passes, play.task_count(), play.duration_s / 60.0 / o.time_scale, o.time_scale, domain,
      o.sample_s, o.warmup_minutes, o.max_growth_pct, out.string().c_str());
  std::fflush(stdout);

  std::vector<std::string> args = {apo::testing::bin_dir() + "/apo",
                                   "demo",
                                   "soak",
                                   "--repeat",
                                   std::to_string(passes),
                                   "--verbose",
                                   "--summary",
                                   summary_file.string(),
                                   "--domain",
                                   std::to_string(domain),
                                   "--time-scale",
                                   std::to_string(o.time_scale)};
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    std::perror("soak: pipe");
    return 1;
  }
  struct sigaction action {};
  action.sa_handler = on_signal;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  const auto start = Clock::now();
  const pid_t demo = ::fork();
  if (demo == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    std::vector<char*> argv_c;
    for (std::string& a : args) {
      argv_c.push_back(a.data());
    }
    argv_c.push_back(nullptr);
    ::execv(argv_c[0], argv_c.data());
    std::perror("execv");
    ::_exit(127);
  }
  ::close(fds[1]);

  std::ofstream log(out / "demo.log");
  std::ofstream csv(out / "samples.csv");
  csv << "t_s,tasks_done";
  for (const std::string& s : kStages) {
    csv << ',' << s << "_rss_kib," << s << "_anon_kib";
  }
  csv << '\n';

  std::map<std::string, pid_t> pids;
  std::map<std::string, int> starts;  // a stage started more than once was restarted
  std::optional<Clock::time_point> up_at;
  std::vector<Sample> samples;
  std::deque<std::string> recent;
  std::string buffer;
  int tasks_done = 0;
  int tasks_reported_ok = 0;
  const std::regex started(R"(^\[launch\] (\S+) started \(pid (\d+)\))");
  const std::regex task_line(R"(^task (\d+)/(\d+) )");
  const auto deadline =
      start + std::chrono::seconds(static_cast<long>(play.duration_s / o.time_scale + 600.0));
  Clock::time_point next_sample = start;
  double next_progress_s = 60.0;
  bool eof = false;
  bool terminated = false;
  while (!eof) {
    if ((g_stop != 0 || Clock::now() > deadline) && !terminated) {
      std::fprintf(stderr, "soak: %s; stopping the demo (pid %d)\n",
                   g_stop != 0 ? "interrupted" : "past the deadline", static_cast<int>(demo));
      ::kill(demo, SIGTERM);  // our child; it stops the pipeline it started
      terminated = true;
    }
    pollfd p{fds[0], POLLIN, 0};
    ::poll(&p, 1, 200);
    if ((p.revents & (POLLIN | POLLHUP)) != 0) {
      char chunk[8192];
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
      log << line << '\n';
      if (o.verbose) {
        std::cerr << "    | " << line << '\n';
      }
      recent.push_back(line);
      if (recent.size() > 60) {
        recent.pop_front();
      }
      std::smatch m;
      if (std::regex_search(line, m, started)) {
        pids[m[1]] = static_cast<pid_t>(std::stol(m[2]));
        ++starts[m[1]];
      } else if (std::regex_search(line, m, task_line)) {
        ++tasks_done;
        tasks_reported_ok += line.find("recognized and verified") != std::string::npos ? 1 : 0;
      }
    }
    if (!up_at && std::all_of(kStages.begin(), kStages.end(),
                              [&](const std::string& s) { return pids.count(s) != 0; })) {
      up_at = Clock::now();
      next_sample = *up_at;
    }
    if (up_at && !eof && !terminated && Clock::now() >= next_sample) {
      next_sample += std::chrono::milliseconds(static_cast<long>(o.sample_s * 1000.0));
      Sample s;
      s.t_s = std::chrono::duration<double>(Clock::now() - *up_at).count();
      s.tasks_done = tasks_done;
      bool all = true;
      for (const std::string& stage : kStages) {
        s.memory[stage] = read_memory(pids.at(stage));
        all = all && s.memory[stage].rss_kib >= 0;
      }
      // Only while every stage runs: the demo's end (or a stage's) is not a sample.
      if (all && tasks_done < static_cast<int>(play.task_count())) {
        csv << s.t_s << ',' << s.tasks_done;
        for (const std::string& stage : kStages) {
          csv << ',' << s.memory[stage].rss_kib << ',' << s.memory[stage].anon_kib;
        }
        csv << '\n' << std::flush;
        log << std::flush;
        samples.push_back(s);
        if (s.t_s >= next_progress_s) {
          next_progress_s += 60.0;
          std::printf("[%5.1f min] %d/%zu tasks done, RSS MiB:", s.t_s / 60.0, tasks_done,
                      play.task_count());
          for (const std::string& stage : kStages) {
            std::printf(" %s %s", stage.c_str(), mib(s.memory[stage].rss_kib).c_str());
          }
          std::printf("\n");
          std::fflush(stdout);
        }
      }
    }
  }
  int status = 0;
  ::waitpid(demo, &status, 0);
  ::close(fds[0]);
  const int demo_exit = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  // Tasks, from the demo's summary.
  nlohmann::json summary;
  try {
    std::ifstream in(summary_file);
    summary = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "soak: no summary from the demo (%s)\n", e.what());
  }
  const auto expected = static_cast<int>(play.task_count());
  int verified = 0;
  int ok = 0;
  if (summary.is_object()) {
    for (const nlohmann::json& t : summary.value("tasks", nlohmann::json::array())) {
      verified += t.value("expected", false) && t.value("verified", false) ? 1 : 0;
      ok += t.value("expected", false) && t.value("ok", false) ? 1 : 0;
    }
  }
  const int lost = expected - ok;
  const int extra =
      summary.is_object()
          ? static_cast<int>(summary.value("extra_segments", nlohmann::json::array()).size())
          : 0;
  int restarts = 0;
  for (const auto& [stage, n] : starts) {
    restarts += n - 1;
  }

  // Memory: the first sample after the warm-up, the last one, the trend in between.
  std::vector<std::string> problems;
  nlohmann::json stages = nlohmann::json::array();
  const Sample* at_warmup = nullptr;
  for (const Sample& s : samples) {
    if (s.t_s >= o.warmup_minutes * 60.0) {
      at_warmup = &s;
      break;
    }
  }
  const Sample* at_end = samples.empty() ? nullptr : &samples.back();
  std::printf("\nsoak: %.1f min with the pipeline up, %zu samples; demo exit %d, %.1f min wall\n",
              at_end != nullptr ? at_end->t_s / 60.0 : 0.0, samples.size(), demo_exit,
              wall_s / 60.0);
  if (at_warmup == nullptr || at_end == nullptr || at_end == at_warmup) {
    problems.push_back("no samples after the warm-up of " + std::to_string(o.warmup_minutes) +
                       " min");
  } else {
    std::printf("%-20s %14s %14s %8s %16s %14s %12s\n", "stage", "RSS at warm-up", "RSS at end",
                "growth", "peak after w-up", "trend", "anon growth");
    for (const std::string& stage : kStages) {
      const long w = at_warmup->memory.at(stage).rss_kib;
      const long e = at_end->memory.at(stage).rss_kib;
      const long wa = at_warmup->memory.at(stage).anon_kib;
      const long ea = at_end->memory.at(stage).anon_kib;
      long peak = 0;
      std::vector<std::pair<double, double>> points;
      for (const Sample& s : samples) {
        if (s.t_s >= at_warmup->t_s) {
          peak = std::max(peak, s.memory.at(stage).rss_kib);
          points.emplace_back(s.t_s, static_cast<double>(s.memory.at(stage).rss_kib) / 1024.0);
        }
      }
      const double growth = 100.0 * static_cast<double>(e - w) / static_cast<double>(w);
      const double anon_growth =
          wa > 0 ? 100.0 * static_cast<double>(ea - wa) / static_cast<double>(wa) : 0.0;
      const double trend = slope_per_hour(points);
      std::printf("%-20s %10s MiB %10s MiB %+7.2f%% %12s MiB %+8.2f MiB/h %+11.2f%%\n",
                  stage.c_str(), mib(w).c_str(), mib(e).c_str(), growth, mib(peak).c_str(), trend,
                  anon_growth);
      if (growth > o.max_growth_pct) {
        char text[160];
        std::snprintf(text, sizeof(text), "%s grew by %.2f %% (limit %g %%)", stage.c_str(), growth,
                      o.max_growth_pct);
        problems.emplace_back(text);
      }
      stages.push_back({{"stage", stage},
                        {"pid", pids.at(stage)},
                        {"rss_warmup_kib", w},
                        {"rss_end_kib", e},
                        {"rss_peak_after_warmup_kib", peak},
                        {"growth_pct", growth},
                        {"anon_warmup_kib", wa},
                        {"anon_end_kib", ea},
                        {"anon_growth_pct", anon_growth},
                        {"trend_mib_per_h", trend},
                        {"rss_first_kib", samples.front().memory.at(stage).rss_kib}});
    }
  }
  std::printf(
      "tasks: %d demonstrated, %d verified, %d lost (%d recognized and verified); %d extra"
      " segments; %d restarts\n",
      expected, verified, lost, ok, extra, restarts);
  if (lost > 0) {
    problems.push_back(std::to_string(lost) + " of " + std::to_string(expected) + " tasks lost");
  }
  if (extra > 0) {
    problems.push_back(std::to_string(extra) + " extra segments");
  }
  if (demo_exit != 0) {
    problems.push_back("apo demo exited with " + std::to_string(demo_exit) +
                       (summary.is_object() && summary["error"].is_string()
                            ? ": " + summary["error"].get<std::string>()
                            : std::string()));
  }
  nlohmann::json result = {{"minutes", o.minutes},
                           {"warmup_minutes", o.warmup_minutes},
                           {"sample_s", o.sample_s},
                           {"time_scale", o.time_scale},
                           {"passes", passes},
                           {"domain_id", domain},
                           {"pipeline_up_s", at_end != nullptr ? at_end->t_s : 0.0},
                           {"wall_s", wall_s},
                           {"samples", samples.size()},
                           {"tasks_demonstrated", expected},
                           {"tasks_verified", verified},
                           {"tasks_ok", ok},
                           {"tasks_lost", lost},
                           {"extra_segments", extra},
                           {"restarts", restarts},
                           {"demo_exit", demo_exit},
                           {"stages", stages},
                           {"problems", problems},
                           {"ok", problems.empty()}};
  std::ofstream(out / "soak.json") << result.dump(2) << '\n';
  if (!problems.empty()) {
    if (!o.verbose && demo_exit != 0) {
      for (const std::string& line : recent) {
        std::fprintf(stderr, "    | %s\n", line.c_str());
      }
    }
    for (const std::string& p : problems) {
      std::printf("problem: %s\n", p.c_str());
    }
    std::printf("soak: FAILED (figures in %s)\n", out.string().c_str());
    return 1;
  }
  std::printf("soak: ok (figures in %s)\n", out.string().c_str());
  return 0;
}

// Execution in Bullet (apo-executor's core) of plans made by the planner's core, with their
// verification: the paper's three tasks one by one and together, every shipped scenario
// (deploy/scenarios, loaded by the sensor simulator's core and played on its true world models),
// and all of them together. realtime_x is simulated seconds per wall-clock second (the issue
// asks for at least 20x real time); sim_s the simulated time of one iteration.

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "apo/executor/executor.hpp"
#include "apo/sensor_sim/scenario.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

// The tasks of one scenario with the executor of its workcell.
struct PlayedScenario {
  std::string name;
  std::unique_ptr<Executor> executor;
  std::vector<testing::Task> tasks;
};

const Executor& paper_executor() {
  static const Executor e(testing::deploy_models(), testing::paper_workcell());
  return e;
}

std::vector<PlayedScenario> load_scenarios() {
  const std::filesystem::path dir =
      std::filesystem::path(testing::source_dir()) / "deploy" / "scenarios";
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::vector<PlayedScenario> scenarios;
  for (const std::filesystem::path& file : files) {
    const sensor_sim::Scenario s = sensor_sim::load_scenario(file);
    PlayedScenario& played = scenarios.emplace_back();
    played.name = s.name;
    played.executor = std::make_unique<Executor>(s.models, s.workcell);
    WorldModel world = initial_world_model(s.workcell);
    std::uint64_t segment = 1;
    for (const sensor_sim::ScenarioTask& task : s.tasks) {
      played.tasks.push_back(testing::make_task(world, task.instance_id, task.X_WO_goal, segment++,
                                                s.workcell, s.models));
      world = played.tasks.back().post;
    }
  }
  return scenarios;
}

const std::vector<PlayedScenario>& scenarios() {
  static const std::vector<PlayedScenario> all = load_scenarios();
  return all;
}

// Executes `tasks` with `executor` once per iteration; an unverified task is an error.
void execute(benchmark::State& state, const Executor& executor,
             const std::vector<const testing::Task*>& tasks) {
  double simulated_s = 0.0;
  for (auto _ : state) {
    for (const testing::Task* t : tasks) {
      const ExecutionReport r = executor.execute(t->plan, t->pre, t->observation());
      if (!r.verified()) {
        state.SkipWithError((t->transition.manipulated_instance_id + ": " + r.reason).c_str());
        return;
      }
      simulated_s += r.simulated_s;
    }
  }
  // A rate over the wall time: simulated seconds per second, the real-time factor.
  state.counters["realtime_x"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["sim_s"] = benchmark::Counter(simulated_s, benchmark::Counter::kAvgIterations);
  state.counters["tasks"] = static_cast<double>(tasks.size());
}

void paper(benchmark::State& state, std::size_t first, std::size_t last) {
  std::vector<const testing::Task*> tasks;
  for (std::size_t i = first; i < last; ++i) {
    tasks.push_back(&testing::paper_tasks()[i]);
  }
  execute(state, paper_executor(), tasks);
}

void bm_castle_on_the_table(benchmark::State& state) { paper(state, 0, 1); }
void bm_block_on_the_castle(benchmark::State& state) { paper(state, 1, 2); }
void bm_stick_into_the_hole(benchmark::State& state) { paper(state, 2, 3); }
void bm_paper_three_tasks(benchmark::State& state) { paper(state, 0, 3); }

BENCHMARK(bm_castle_on_the_table)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bm_block_on_the_castle)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bm_stick_into_the_hole)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(bm_paper_three_tasks)->Unit(benchmark::kMillisecond)->UseRealTime();

// Every task of one shipped scenario.
void bm_scenario(benchmark::State& state, const PlayedScenario* scenario) {
  std::vector<const testing::Task*> tasks;
  for (const testing::Task& t : scenario->tasks) {
    tasks.push_back(&t);
  }
  execute(state, *scenario->executor, tasks);
}

// Every task of every shipped scenario, in turn.
void bm_all_scenarios(benchmark::State& state) {
  double simulated_s = 0.0;
  std::size_t count = 0;
  for (auto _ : state) {
    count = 0;
    for (const PlayedScenario& s : scenarios()) {
      for (const testing::Task& t : s.tasks) {
        const ExecutionReport r = s.executor->execute(t.plan, t.pre, t.observation());
        if (!r.verified()) {
          state.SkipWithError((s.name + ": " + r.reason).c_str());
          return;
        }
        simulated_s += r.simulated_s;
        ++count;
      }
    }
  }
  state.counters["realtime_x"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["sim_s"] = benchmark::Counter(simulated_s, benchmark::Counter::kAvgIterations);
  state.counters["tasks"] = static_cast<double>(count);
}

}  // namespace
}  // namespace apo::executor

int main(int argc, char** argv) {
  using apo::executor::PlayedScenario;
  for (const PlayedScenario& s : apo::executor::scenarios()) {
    benchmark::RegisterBenchmark(("bm_scenario/" + s.name).c_str(), apo::executor::bm_scenario, &s)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  benchmark::RegisterBenchmark("bm_all_scenarios", apo::executor::bm_all_scenarios)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

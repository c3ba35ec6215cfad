#include "executor_node.hpp"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "apo/common/world_model.hpp"
#include "apo/dds/conversions.hpp"
#include "apo/dds/fingerprint.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/topics.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/validate.hpp"
#include "conversions.hpp"

namespace apo::executor {
namespace {

// How often waiting segments are looked at again (for the pre-world timeout).
constexpr std::chrono::milliseconds kPollPeriod{200};

ExecutorConfig config_from_context(const dds::ServiceContext& ctx) {
  const std::filesystem::path base = ctx.config_directory();
  return executor_config_from_json(ctx.config(), ctx.config_source(), base);
}

Executor make_executor(const ExecutorConfig& config) {
  ModelLibrary models = ModelLibrary::load_directory(config.model_directory);
  Workcell workcell = Workcell::load(config.workcell_file, models);
  return Executor(std::move(models), std::move(workcell), config.executor);
}

void warn(const std::string& text) { std::cerr << "[warn] " << text << '\n'; }

}  // namespace

ExecutorNode::ExecutorNode(dds::ServiceContext& ctx)
    : ExecutorNode(ctx, config_from_context(ctx)) {}

ExecutorNode::ExecutorNode(dds::ServiceContext& ctx, ExecutorConfig config)
    : health_(ctx.health()),
      config_(std::move(config)),
      executor_(make_executor(config_)),
      join_(initial_world_model(executor_.workcell()),
            std::chrono::duration_cast<ExecutionJoin::Clock::duration>(
                std::chrono::duration<double>(config_.pre_world_timeout_s))),
      writer_(ctx.participant(), dds::kExecutionResult),
      plans_(ctx.participant(), dds::kTaskPlan),
      transitions_(ctx.participant(), dds::kRelationTransition),
      worlds_(ctx.participant(), dds::kWorldModel) {
  dds::report_recovery(ledger_, health_, "executor", "executed");
  ctx.loop().on(plans_, [this](msg::TaskPlan& s) { on_plan(s); });
  ctx.loop().on(transitions_, [this](msg::RelationTransition& s) { on_transition(s); });
  ctx.loop().on(worlds_, [this](msg::WorldModel& s) { on_world_model(s); });
  ctx.loop().every(kPollPeriod, [this] { execute_ready(); });
}

void ExecutorNode::on_plan(const msg::TaskPlan& sample) {
  const std::uint64_t segment = sample.segment_id();
  const std::uint64_t seen = dds::content_fingerprint(sample);
  if (plans_seen_[segment] == seen) {
    return;  // a duplicate (e.g. re-sent by a restarted planner)
  }
  if (const auto unknown = dds::unknown_model(sample, executor_.models())) {
    const std::string error =
        "dropped plan of segment " + std::to_string(segment) + ": " + *unknown;
    warn(error);
    health_.count_invalid(error);
    return;
  }
  join_.add_plan(segment, plan_from_msg(sample), ExecutionJoin::Clock::now());
  plans_seen_[segment] = seen;
  plan_stamps_[segment] = sample.header().stamp_ns();
  execute_ready();
}

void ExecutorNode::on_transition(const msg::RelationTransition& sample) {
  const std::uint64_t segment = sample.segment_id();
  const std::uint64_t seen = dds::content_fingerprint(sample);
  if (transitions_seen_[segment] == seen) {
    return;
  }
  if (const auto unknown = dds::unknown_model(sample, executor_.models())) {
    const std::string error =
        "dropped transition of segment " + std::to_string(segment) + ": " + *unknown;
    warn(error);
    health_.count_invalid(error);
    return;
  }
  try {
    join_.add_observation(segment, observation_from_msg(sample));
  } catch (const std::exception& e) {
    const std::string error =
        "dropped transition of segment " + std::to_string(segment) + ": " + e.what();
    warn(error);
    health_.count_invalid(error);
    return;
  }
  transitions_seen_[segment] = seen;
  execute_ready();
}

void ExecutorNode::on_world_model(const msg::WorldModel& sample) {
  const std::pair<std::uint64_t, int> key{sample.segment_id(), static_cast<int>(sample.phase())};
  const std::uint64_t seen = dds::content_fingerprint(sample);
  if (worlds_seen_[key] == seen) {
    return;
  }
  WorldModel world = dds::from_msg(sample);
  if (const std::vector<std::string> problems = world.validate(executor_.models());
      !problems.empty()) {
    const std::string error = "dropped world model of segment " +
                              std::to_string(sample.segment_id()) + ": " + problems.front();
    warn(error);
    health_.count_invalid(error);
    return;
  }
  join_.add_world(std::move(world));
  worlds_seen_[key] = seen;
  execute_ready();
}

void ExecutorNode::execute_ready() {
  for (const ExecutionJoin::Job& job : join_.take_ready(ExecutionJoin::Clock::now())) {
    execute(job);
  }
}

std::uint64_t ExecutorNode::input_fingerprint(std::uint64_t segment) const {
  const auto seen = [segment](const std::map<std::uint64_t, std::uint64_t>& m) {
    const auto it = m.find(segment);
    return it != m.end() ? it->second : 0;
  };
  std::uint64_t h = dds::combine_fingerprints(seen(plans_seen_), seen(transitions_seen_));
  for (auto w = worlds_seen_.lower_bound({segment, std::numeric_limits<int>::min()});
       w != worlds_seen_.end() && w->first.first == segment; ++w) {
    h = dds::combine_fingerprints(h ^ static_cast<std::uint64_t>(w->first.second), w->second);
  }
  return h;
}

void ExecutorNode::execute(const ExecutionJoin::Job& job) {
  const std::uint64_t input = input_fingerprint(job.segment_id);
  if (ledger_.done_from(job.segment_id, input)) {
    return;  // executed and published before a restart, from the same inputs
  }
  std::cerr << "[info] executor: segment " << job.segment_id << ": executing\n";
  const ExecutionReport report = executor_.execute(job.plan, job.pre, job.observation);
  const std::string segment = "segment " + std::to_string(job.segment_id);
  if (!report.verified()) {
    warn(segment + " " + std::string(to_string(report.verdict)) + ": " + report.reason);
  }
  msg::ExecutionResult m = to_msg(report, job.segment_id);
  if (const msg::Validation v = msg::validate(m); !v.ok()) {
    const std::string error = "produced an invalid result for " + segment + ": " + v.error;
    warn(error);
    health_.record_error(error);
    return;
  }
  const std::uint64_t published = dds::content_fingerprint(m);
  if (published_[job.segment_id] == published || ledger_.published(job.segment_id, published)) {
    return;  // the same inputs in other samples give the same result: publish it once
  }
  const std::uint64_t stamp = plan_stamps_[job.segment_id];
  m.header().stamp_ns(stamp != 0 ? stamp : dds::now_ns());
  m.header().sequence_number(++sequence_number_);
  writer_.write(m);
  try {
    ledger_.record(job.segment_id, input, published);
  } catch (const std::exception& e) {
    warn(e.what());
    health_.record_error(e.what());
  }
  published_[job.segment_id] = published;
}

}  // namespace apo::executor

#include "planner_node.hpp"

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
#include "apo/planner/planner.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"
#include "conversions.hpp"

namespace apo::planner {
namespace {

// How often pending segments are looked at again (for the pre-world timeout).
constexpr std::chrono::milliseconds kPollPeriod{200};

PlannerConfig config_from_context(const dds::ServiceContext& ctx) {
  const std::filesystem::path base = ctx.config_directory();
  return planner_config_from_json(ctx.config(), ctx.config_source(), base);
}

void warn(const std::string& text) { std::cerr << "[warn] " << text << '\n'; }

}  // namespace

PlannerNode::PlannerNode(dds::ServiceContext& ctx) : PlannerNode(ctx, config_from_context(ctx)) {}

PlannerNode::PlannerNode(dds::ServiceContext& ctx, PlannerConfig config)
    : health_(ctx.health()),
      config_(std::move(config)),
      models_(ModelLibrary::load_directory(config_.model_directory)),
      workcell_(Workcell::load(config_.workcell_file, models_)),
      join_(initial_world_model(workcell_),
            std::chrono::duration_cast<InputJoin::Clock::duration>(
                std::chrono::duration<double>(config_.pre_world_timeout_s))),
      writer_(ctx.participant(), dds::kTaskPlan),
      transitions_(ctx.participant(), dds::kRelationTransition),
      worlds_(ctx.participant(), dds::kWorldModel) {
  dds::report_recovery(ledger_, health_, "planner", "planned");
  ctx.loop().on(transitions_, [this](msg::RelationTransition& s) { on_transition(s); });
  ctx.loop().on(worlds_, [this](msg::WorldModel& s) { on_world_model(s); });
  ctx.loop().every(kPollPeriod, [this] { plan_ready(); });
}

void PlannerNode::on_transition(const msg::RelationTransition& sample) {
  const std::uint64_t segment = sample.segment_id();
  const std::uint64_t seen = dds::content_fingerprint(sample);
  if (transitions_seen_[segment] == seen) {
    return;  // a duplicate (e.g. re-sent by a restarted classifier)
  }
  if (const auto unknown = dds::unknown_model(sample, models_)) {
    const std::string error =
        "dropped transition of segment " + std::to_string(segment) + ": " + *unknown;
    warn(error);
    health_.count_invalid(error);
    return;
  }
  try {
    join_.add_transition(segment, relation_classifier::from_msg(sample), InputJoin::Clock::now());
  } catch (const std::exception& e) {
    const std::string error =
        "dropped transition of segment " + std::to_string(segment) + ": " + e.what();
    warn(error);
    health_.count_invalid(error);
    return;
  }
  transitions_seen_[segment] = seen;
  transition_stamps_[segment] = sample.header().stamp_ns();
  plan_ready();
}

void PlannerNode::on_world_model(const msg::WorldModel& sample) {
  const std::pair<std::uint64_t, int> key{sample.segment_id(), static_cast<int>(sample.phase())};
  const std::uint64_t seen = dds::content_fingerprint(sample);
  if (worlds_seen_[key] == seen) {
    return;
  }
  WorldModel world = dds::from_msg(sample);
  if (const std::vector<std::string> problems = world.validate(models_); !problems.empty()) {
    const std::string error = "dropped world model of segment " +
                              std::to_string(sample.segment_id()) + ": " + problems.front();
    warn(error);
    health_.count_invalid(error);
    return;
  }
  join_.add_world(std::move(world));
  worlds_seen_[key] = seen;
  plan_ready();
}

void PlannerNode::plan_ready() {
  for (const InputJoin::Job& job : join_.take_ready(InputJoin::Clock::now())) {
    plan(job);
  }
}

std::uint64_t PlannerNode::input_fingerprint(std::uint64_t segment) const {
  const auto t = transitions_seen_.find(segment);
  std::uint64_t h = t != transitions_seen_.end() ? t->second : 0;
  for (auto w = worlds_seen_.lower_bound({segment, std::numeric_limits<int>::min()});
       w != worlds_seen_.end() && w->first.first == segment; ++w) {
    h = dds::combine_fingerprints(h ^ static_cast<std::uint64_t>(w->first.second), w->second);
  }
  return h;
}

void PlannerNode::plan(const InputJoin::Job& job) {
  const std::uint64_t input = input_fingerprint(job.segment_id);
  if (ledger_.done_from(job.segment_id, input)) {
    return;  // planned and published before a restart, from the same inputs
  }
  const TaskPlan plan =
      plan_task(*job.transition, *job.pre, *job.post, models_, workcell_, config_.planner);
  const std::string segment = "segment " + std::to_string(job.segment_id);
  if (!plan.ok()) {
    const std::string text = "no plan for " + segment + ": " + plan.reason;
    warn(text);
    if (plan.failure == PlanFailure::kInvalidInput) {
      health_.record_error(text);
    }
  }
  msg::TaskPlan m = to_msg(plan, job.segment_id);
  if (const msg::Validation v = msg::validate(m); !v.ok()) {
    const std::string error = "produced an invalid plan for " + segment + ": " + v.error;
    warn(error);
    health_.record_error(error);
    return;
  }
  const std::uint64_t published = dds::content_fingerprint(m);
  if (published_[job.segment_id] == published || ledger_.published(job.segment_id, published)) {
    return;  // same inputs in other samples give the same plan: publish it once
  }
  const std::uint64_t stamp = transition_stamps_[job.segment_id];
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

}  // namespace apo::planner

#pragma once

// The DDS side of apo-executor: task plans (apo/plan/task_plan), relation transitions
// (apo/relation/transition) and world models (apo/world/model) in, execution results
// (apo/execution/result) out. The join, the simulation and the verification are in the core.

#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "apo/common/publication_ledger.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/executor/executor.hpp"
#include "apo/executor/join.hpp"
#include "apo/executor/params.hpp"

namespace apo::executor {

class ExecutorNode : public dds::Node {
 public:
  // Parses ctx.config() (relative paths against the config file's folder) and loads the models
  // and the workcell; throws on any problem.
  explicit ExecutorNode(dds::ServiceContext& ctx);
  ExecutorNode(dds::ServiceContext& ctx, ExecutorConfig config);

 private:
  void on_plan(const msg::TaskPlan& sample);
  void on_transition(const msg::RelationTransition& sample);
  void on_world_model(const msg::WorldModel& sample);
  void execute_ready();
  void execute(const ExecutionJoin::Job& job);
  // Of the samples the segment's run is made from (plan, transition, pre and post world).
  std::uint64_t input_fingerprint(std::uint64_t segment) const;

  dds::Health& health_;
  ExecutorConfig config_;
  Executor executor_;
  ExecutionJoin join_;
  // Fingerprint of the last sample per key (header left out), to drop duplicates.
  std::map<std::uint64_t, std::uint64_t> plans_seen_;
  std::map<std::uint64_t, std::uint64_t> transitions_seen_;
  std::map<std::pair<std::uint64_t, int>, std::uint64_t> worlds_seen_;
  // Fingerprint of the last result published per segment (header left out).
  std::map<std::uint64_t, std::uint64_t> published_;
  std::map<std::uint64_t, std::uint64_t> plan_stamps_;
  // What was executed and published, kept across restarts ($STATE_DIRECTORY/executor.state).
  PersistentLedger ledger_{state_directory(), "executor"};
  dds::Writer<msg::ExecutionResult> writer_;
  dds::Reader<msg::TaskPlan> plans_;
  dds::Reader<msg::RelationTransition> transitions_;
  dds::Reader<msg::WorldModel> worlds_;
  std::uint64_t sequence_number_ = 0;
};

}  // namespace apo::executor

#pragma once

// The DDS side of apo-planner: relation transitions (apo/relation/transition) and world models
// (apo/world/model) in, task plans (apo/plan/task_plan) out. The join and the planning are in
// the core.

#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "apo/common/model_library.hpp"
#include "apo/common/publication_ledger.hpp"
#include "apo/common/workcell.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/planner/join.hpp"
#include "apo/planner/params.hpp"

namespace apo::planner {

class PlannerNode : public dds::Node {
 public:
  // Parses ctx.config() (relative paths against the config file's folder) and loads the models
  // and the workcell; throws on any problem.
  explicit PlannerNode(dds::ServiceContext& ctx);
  PlannerNode(dds::ServiceContext& ctx, PlannerConfig config);

 private:
  void on_transition(const msg::RelationTransition& sample);
  void on_world_model(const msg::WorldModel& sample);
  void plan_ready();
  void plan(const InputJoin::Job& job);
  // Of the samples the segment's plan is made from (transition, pre and post world).
  std::uint64_t input_fingerprint(std::uint64_t segment) const;

  dds::Health& health_;
  PlannerConfig config_;
  ModelLibrary models_;
  Workcell workcell_;
  InputJoin join_;
  // Fingerprint of the last sample per key (header left out), to drop duplicates.
  std::map<std::uint64_t, std::uint64_t> transitions_seen_;
  std::map<std::pair<std::uint64_t, int>, std::uint64_t> worlds_seen_;
  // Fingerprint of the last plan published per segment (header left out).
  std::map<std::uint64_t, std::uint64_t> published_;
  // What was planned and published, kept across restarts ($STATE_DIRECTORY/planner.state).
  PersistentLedger ledger_{state_directory(), "planner"};
  std::map<std::uint64_t, std::uint64_t> transition_stamps_;
  dds::Writer<msg::TaskPlan> writer_;
  dds::Reader<msg::RelationTransition> transitions_;
  dds::Reader<msg::WorldModel> worlds_;
  std::uint64_t sequence_number_ = 0;
};

}  // namespace apo::planner

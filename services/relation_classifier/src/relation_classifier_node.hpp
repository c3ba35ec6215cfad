#pragma once

// The DDS side of apo-relation-classifier: world models in (apo/world/model), transitions out
// (apo/relation/transition). The algorithm and the segment join are in the core.

#include <cstdint>

#include "apo/common/publication_ledger.hpp"
#include "apo/common/workcell.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/relation_classifier/contacts.hpp"
#include "apo/relation_classifier/joiner.hpp"
#include "apo/relation_classifier/observation_correction.hpp"
#include "apo/relation_classifier/params.hpp"

namespace apo::relation_classifier {

class RelationClassifierNode : public dds::Node {
 public:
  // Parses ctx.config() (relative paths against the config file's folder) and loads the models
  // and the workcell; throws on any problem.
  explicit RelationClassifierNode(dds::ServiceContext& ctx);
  RelationClassifierNode(dds::ServiceContext& ctx, RelationClassifierParams params);

 private:
  void on_world_model(const msg::WorldModel& sample);
  void publish(const CorrectedSequence::Output& output);

  dds::Health& health_;
  RelationClassifierParams params_;
  ShapeLibrary shapes_;
  Workcell workcell_;
  WorldModelJoiner joiner_;
  CorrectedSequence sequence_;
  dds::Writer<msg::RelationTransition> writer_;
  dds::Reader<msg::WorldModel> reader_;
  std::uint64_t sequence_number_ = 0;
  // What was published, kept across restarts ($STATE_DIRECTORY/relation-classifier.state): a
  // restarted classifier recomputes every segment from the world models' history (the
  // correction needs the tasks before) and publishes only transitions whose content is new.
  PersistentLedger ledger_{state_directory(), "relation-classifier"};
};

}  // namespace apo::relation_classifier

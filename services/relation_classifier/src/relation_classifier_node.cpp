#include "relation_classifier_node.hpp"

#include <filesystem>
#include <iostream>
#include <string>
#include <utility>

#include "apo/dds/conversions.hpp"
#include "apo/dds/topics.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "conversions.hpp"

namespace apo::relation_classifier {
namespace {

RelationClassifierParams params_from_context(const dds::ServiceContext& ctx) {
  const std::filesystem::path base = ctx.config_directory();
  return params_from_json(ctx.config(), ctx.config_source(), base);
}

std::string describe(const JoinedSegment& s) { return "segment " + std::to_string(s.segment_id); }

}  // namespace

RelationClassifierNode::RelationClassifierNode(dds::ServiceContext& ctx)
    : RelationClassifierNode(ctx, params_from_context(ctx)) {}

RelationClassifierNode::RelationClassifierNode(dds::ServiceContext& ctx,
                                               RelationClassifierParams params)
    : health_(ctx.health()),
      params_(std::move(params)),
      shapes_(ModelLibrary::load_directory(params_.model_directory)),
      workcell_(Workcell::load(params_.workcell_file, shapes_.models())),
      joiner_(initial_world_model(workcell_)),
      writer_(ctx.participant(), dds::kRelationTransition),
      reader_(ctx.participant(), dds::kWorldModel) {
  ctx.loop().on(reader_, [this](msg::WorldModel& sample) { on_world_model(sample); });
}

void RelationClassifierNode::on_world_model(const msg::WorldModel& sample) {
  for (const JoinedSegment& segment :
       joiner_.add(dds::from_msg(sample), sample.header().stamp_ns())) {
    handle(segment);
  }
}

void RelationClassifierNode::handle(const JoinedSegment& segment) {
  try {
    const Transition t = identify_transition(&segment.pre, segment.post, shapes_, &workcell_,
                                             params_.identification);
    msg::RelationTransition m = to_msg(t, segment.segment_id);
    m.header().stamp_ns(segment.post_stamp_ns != 0 ? segment.post_stamp_ns : dds::now_ns());
    m.header().sequence_number(++sequence_number_);
    if (const msg::Validation v = msg::validate(m); !v.ok()) {
      throw std::runtime_error("produced an invalid transition: " + v.error);
    }
    writer_.write(m);
  } catch (const InputError& e) {
    const std::string error = "dropped world model of " + describe(segment) + ": " + e.what();
    std::cerr << "[warn] " << error << '\n';
    health_.count_invalid(error);
  } catch (const std::exception& e) {
    const std::string error = "no transition for " + describe(segment) + ": " + e.what();
    std::cerr << "[warn] " << error << '\n';
    health_.record_error(error);
  }
}

}  // namespace apo::relation_classifier

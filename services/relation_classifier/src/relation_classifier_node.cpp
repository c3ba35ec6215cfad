#include "relation_classifier_node.hpp"

#include <filesystem>
#include <iostream>
#include <string>
#include <utility>

#include "apo/dds/conversions.hpp"
#include "apo/dds/topics.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"

namespace apo::relation_classifier {
namespace {

RelationClassifierParams params_from_context(const dds::ServiceContext& ctx) {
  const std::filesystem::path base = ctx.config_directory();
  return params_from_json(ctx.config(), ctx.config_source(), base);
}

std::string describe(std::uint64_t segment_id) { return "segment " + std::to_string(segment_id); }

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
      sequence_(shapes_, workcell_, params_.identification, params_.correction),
      writer_(ctx.participant(), dds::kRelationTransition),
      reader_(ctx.participant(), dds::kWorldModel) {
  dds::report_recovery(ledger_, health_, "relation-classifier", "classified");
  ctx.loop().on(reader_, [this](msg::WorldModel& sample) { on_world_model(sample); });
}

void RelationClassifierNode::on_world_model(const msg::WorldModel& sample) {
  for (JoinedSegment& segment : joiner_.add(dds::from_msg(sample), sample.header().stamp_ns())) {
    for (const CorrectedSequence::Output& output : sequence_.add(std::move(segment))) {
      publish(output);
    }
  }
}

void RelationClassifierNode::publish(const CorrectedSequence::Output& output) {
  const std::string segment = describe(output.segment_id);
  if (!output.transition) {
    const std::string error = "dropped world model of " + segment + ": " + output.input_error;
    std::cerr << "[warn] " << error << '\n';
    health_.count_invalid(error);
    return;
  }
  const Transition& t = *output.transition;
  if (t.status != TransitionStatus::kOk) {
    const std::string error = "transition of " + segment + " failed: " + t.reason;
    std::cerr << "[warn] " << error << '\n';
    health_.record_error(error);
  }
  for (const ContactRepair& r : t.repairs) {
    std::cerr << "[info] " << segment << ": " << (r.added ? "added" : "dropped") << " contact of '"
              << t.manipulated_instance_id << "' face " << r.contact.manipulated_face << " with '"
              << r.contact.environment_instance_id << "' face " << r.contact.environment_face
              << " (" << r.reason << ")\n";
  }
  try {
    msg::RelationTransition m = to_msg(t, output.segment_id);
    // The content without the header (stamps and sequence numbers differ between duplicates).
    msg::RelationTransition bare = m;
    bare.header(msg::Header());
    const std::uint64_t content = fnv1a64(msg::to_json(bare).dump());
    if (ledger_.published(output.segment_id, content)) {
      return;  // published before a restart, with this content
    }
    m.header().stamp_ns(output.stamp_ns != 0 ? output.stamp_ns : dds::now_ns());
    m.header().sequence_number(++sequence_number_);
    if (const msg::Validation v = msg::validate(m); !v.ok()) {
      throw std::runtime_error("produced an invalid transition: " + v.error);
    }
    writer_.write(m);
    ledger_.record(output.segment_id, 0, content);
  } catch (const std::exception& e) {
    const std::string error = "no transition for " + segment + ": " + e.what();
    std::cerr << "[warn] " << error << '\n';
    health_.record_error(error);
  }
}

}  // namespace apo::relation_classifier

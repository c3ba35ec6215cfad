#include "apo/planner/task_model.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <stdexcept>

#include "apo/planner/demons.hpp"

namespace apo::planner {
namespace {

using K = TaskModelKind;
using M = MotionMacro;
using R = Relation;

// The frames. Demons per slot: goal, approach direction, approach configuration, entry.
constexpr std::array<AbstractTaskModel, 15> kModels{{
    {K::kSToA, R::kS, R::kA, M::kMoveToContact, true,
     "pure attaching motion along the inverse contact normal until face contact occurs",
     goal_from_next, direction_attach_toward_new_contact, approach_guarded, entry_before_approach},
    {K::kSToB, R::kS, R::kB, M::kInsertBetween, true,
     "fit the object across the gap between the two faces, then translate along them",
     goal_from_next, direction_along_contact_plane, approach_fitting, entry_before_approach},
    {K::kAToB, R::kA, R::kB, M::kMove, true,
     "translate along A's constraint plane to the goal; the second contact occurs by itself",
     goal_from_next, direction_along_contact_plane, approach_fitting, entry_before_approach},
    {K::kAToC, R::kA, R::kC, M::kMoveToContact, true,
     "maintaining motion of A toward the new plane, perpendicular to the planes' intersection line",
     goal_from_next, direction_attach_toward_new_contact, approach_guarded, entry_before_approach},
    {K::kBToD, R::kB, R::kD, M::kMoveToContact, true,
     "maintaining motion of B, pure attaching toward the third plane", goal_from_next,
     direction_attach_toward_new_contact, approach_guarded, entry_before_approach},
    {K::kSToE, R::kS, R::kE, M::kInsertInto, true,
     "align the object with the insert axis, then translate along the axis", goal_from_next,
     direction_along_insert_axis, approach_fitting, entry_before_approach},
    {K::kAToE, R::kA, R::kE, M::kInsertBetween, true,
     "A already constrains one DOF of E; fit the object to the hole along A's plane",
     goal_from_next, direction_along_insert_axis, approach_fitting, entry_before_approach},
    {K::kBToE, R::kB, R::kE, M::kInsertBetween, true, "as A-to-E", goal_from_next,
     direction_along_insert_axis, approach_fitting, entry_before_approach},
    {K::kCToE, R::kC, R::kE, M::kMove, true, "the maintaining motion of C is along the insert axis",
     goal_from_next, direction_along_insert_axis, approach_fitting, entry_before_approach},
    {K::kDToE, R::kD, R::kE, M::kMove, true, "as C-to-E", goal_from_next,
     direction_along_insert_axis, approach_fitting, entry_before_approach},
    {K::kCToF, R::kC, R::kF, M::kMoveToContact, true,
     "maintaining motion of C until tridirectional contact occurs", goal_from_next,
     direction_attach_toward_new_contact, approach_guarded, entry_before_approach},
    {K::kDToG, R::kD, R::kG, M::kMoveToContact, true,
     "maintaining motion of D along its line until tetradirectional contact occurs", goal_from_next,
     direction_attach_toward_new_contact, approach_guarded, entry_before_approach},
    {K::kEToH, R::kE, R::kH, M::kMoveToContact, true,
     "move along the insert axis until tetradirectional contact occurs", goal_from_next,
     direction_attach_toward_new_contact, approach_guarded, entry_before_approach},
    {K::kAToS, R::kA, R::kS, M::kMove, false,
     "detach from the support (warehouse table) along its contact normal to the departure",
     goal_departure, direction_detach, approach_detach, entry_given},
    {K::kSToS, R::kS, R::kS, M::kMove, false,
     "transport through the free space above the transport height: up, across, down",
     goal_from_next, direction_transport, approach_transport, entry_transport},
}};

constexpr std::array<std::string_view, 15> kNames{"S-to-A", "S-to-B", "A-to-B", "A-to-C", "B-to-D",
                                                  "S-to-E", "A-to-E", "B-to-E", "C-to-E", "D-to-E",
                                                  "C-to-F", "D-to-G", "E-to-H", "A-to-S", "S-to-S"};

// Depth-first enumeration of the chains of assembly arcs (the graph of Fig. 10 is acyclic: every
// arc adds constraint).
void extend(Relation at, Relation to, std::vector<TaskModelKind>& chain,
            std::vector<std::vector<TaskModelKind>>& chains) {
  if (at == to) {
    chains.push_back(chain);
    return;
  }
  for (const AbstractTaskModel& model : kModels) {
    if (model.assembly_arc && model.from_relation == at) {
      chain.push_back(model.kind);
      extend(model.to_relation, to, chain, chains);
      chain.pop_back();
    }
  }
}

}  // namespace

std::span<const AbstractTaskModel> task_models() { return kModels; }

const AbstractTaskModel& task_model(TaskModelKind kind) {
  const auto i = static_cast<std::size_t>(kind);
  if (i >= kModels.size()) {
    throw std::out_of_range("task_model: invalid TaskModelKind");
  }
  return kModels[i];
}

const AbstractTaskModel* find_task_model(Relation from, Relation to) {
  for (const AbstractTaskModel& model : kModels) {
    if (model.from_relation == from && model.to_relation == to) {
      return &model;
    }
  }
  return nullptr;
}

std::vector<std::vector<TaskModelKind>> find_chains(Relation from, Relation to) {
  std::vector<std::vector<TaskModelKind>> chains;
  std::vector<TaskModelKind> chain;
  extend(from, to, chain, chains);
  // Depth-first order is already lexicographic in TaskModelKind; a stable sort by length keeps it.
  std::stable_sort(chains.begin(), chains.end(),
                   [](const auto& a, const auto& b) { return a.size() < b.size(); });
  return chains;
}

std::string_view to_string(TaskModelKind kind) {
  const auto i = static_cast<std::size_t>(kind);
  return i < kNames.size() ? kNames[i] : std::string_view();
}

std::string_view to_string(MotionMacro macro) {
  switch (macro) {
    case MotionMacro::kMove:
      return "move";
    case MotionMacro::kMoveToContact:
      return "move-to-contact";
    case MotionMacro::kInsertBetween:
      return "insert-between";
    case MotionMacro::kInsertInto:
      return "insert-into";
  }
  return {};
}

}  // namespace apo::planner

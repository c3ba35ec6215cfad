#pragma once

/// The abstract task models of Ikeuchi & Suehiro (1994), §III-D: the procedure graph of Fig. 10
/// with the motion macros of Table II and Fig. 11, represented as frames (Fig. 12). A frame's
/// filled slots are its relation transition and its action (the macro); its empty slots (goal,
/// approach direction, approach configuration, entry configuration) are filled by the demons
/// attached to them when the model is instantiated (demons.hpp).

#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "apo/relation_classifier/relation.hpp"

namespace apo::planner {

using relation_classifier::Relation;

/// The thirteen task models of Fig. 10 plus the warehouse detach and the transport of §IV-D.
/// Same order as the IDL enum apo::msg::TaskModel.
enum class TaskModelKind {
  kSToA,
  kSToB,
  kAToB,
  kAToC,
  kBToD,
  kSToE,
  kAToE,
  kBToE,
  kCToE,
  kDToE,
  kCToF,
  kDToG,
  kEToH,
  kAToS,  // detach from a support, e.g. the warehouse table (a priori knowledge, §IV-D)
  kSToS,  // transport through the free space above the transport height (§IV-D)
};

/// The four motion macros of Table II. Same order as the IDL enum apo::msg::MotionMacro.
enum class MotionMacro { kMove, kMoveToContact, kInsertBetween, kInsertInto };

struct DemonInput;
struct PlanStep;

/// A demon fills one or more slots of `step` from `input`. It returns an empty string on success
/// and otherwise says why the slot cannot be filled (the plan then fails with that reason).
using SlotDemon = std::string (*)(const DemonInput& input, PlanStep& step);

/// An abstract task model: a frame (Fig. 12). The relation and action slots are filled; the
/// demons fill the rest when the model is instantiated, in the order goal, approach direction,
/// approach configuration, entry configuration (the model is instantiated goal first, §IV-D).
/// The grasp slot is shared by every model of a plan (the robot does not regrasp) and is filled
/// once the whole chain is instantiated (grasp.hpp).
struct AbstractTaskModel {
  TaskModelKind kind;
  Relation from_relation;
  Relation to_relation;
  MotionMacro macro;
  /// True for the thirteen arcs of Fig. 10 (assembly transitions); false for A-to-S and S-to-S.
  bool assembly_arc;
  /// Table II's reason for the macro, in one sentence.
  std::string_view rationale;
  SlotDemon goal_demon;
  SlotDemon approach_direction_demon;
  SlotDemon approach_demon;
  SlotDemon entry_demon;
};

/// The fifteen task models in TaskModelKind order.
std::span<const AbstractTaskModel> task_models();

/// The frame of `kind`.
const AbstractTaskModel& task_model(TaskModelKind kind);

/// The task model of the arc from -> to: one of the thirteen arcs of Fig. 10, or A-to-S, or
/// S-to-S; nullptr if there is none (e.g. S to F, which needs a chain).
const AbstractTaskModel* find_task_model(Relation from, Relation to);

/// Every chain of assembly arcs (Fig. 10) from `from` to `to`, shortest first and, among equally
/// long chains, in TaskModelKind order of their first differing model. S to F gives
/// [[S-to-A, A-to-C, C-to-F]]; from == to gives one empty chain; no chain gives none.
std::vector<std::vector<TaskModelKind>> find_chains(Relation from, Relation to);

/// "S-to-A", ..., "S-to-S" (the names of the IDL's JSON form).
std::string_view to_string(TaskModelKind kind);

/// "move", "move-to-contact", "insert-between", "insert-into".
std::string_view to_string(MotionMacro macro);

}  // namespace apo::planner

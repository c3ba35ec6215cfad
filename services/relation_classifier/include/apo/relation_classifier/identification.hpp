#pragma once

/// Task identification (Sec. IV-C, IV-D): the relation of the manipulated object in a world
/// model, and the transition a task achieved with the chain of relations that the simulated
/// disassembly passes through (Sec. III-C, Table I).

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/contacts.hpp"
#include "apo/relation_classifier/relation.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

/// A world model that cannot be analysed: unknown model, bad pose, no or missing manipulated
/// object, interpenetrating objects. The message names the world model, the object and the
/// problem.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// No path can be given: the disassembly could not be simulated to free space (e.g. relation I
/// admits no translation), or the object's start place is unknown.
class PathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How the disassembly is simulated.
struct PathParams {
  /// A direct detach motion moves the object this far from the contacts it breaks [m] (less if
  /// it would run into something, more if needed to clear the contact tolerance).
  double detach_distance_m = 0.01;
  /// A lateral motion stops this far past the contact boundary it crosses [m] (less if another
  /// event comes sooner).
  double lateral_margin_m = 0.005;
  /// Lateral motions whose first contact boundary is farther than this are not considered [m].
  double max_lateral_travel_m = 1.0;
  /// At most this many motions per simulated disassembly.
  int max_steps = 12;
};

/// Every tolerance of task identification, with the defaults of the paper's setup.
struct IdentificationParams {
  ContactParams contacts;
  ClassifierParams classifier;
  PathParams path;
};

/// The manipulated object of a world model and its environment (every other object).
struct Scene {
  std::string instance_id;
  std::string model_id;
  std::shared_ptr<const ContactShape> shape;
  Pose X_WO = Pose::Identity();
  Environment environment;
};

/// The scene of object `instance_id` in `world`. `what` names the world model in messages
/// ("post world model").
/// @throws InputError if the world model is invalid against the library (unknown model,
/// non-finite or non-rigid pose, duplicate ids, ...) or `instance_id` is not among its objects.
Scene make_scene(const WorldModel& world, std::string_view instance_id, const ShapeLibrary& shapes,
                 std::string_view what = "world model");

/// The relation state of a set of contacts: classify() of their normals, with the contacts.
RelationState relation_state(std::vector<ContactPair> contacts,
                             const ClassifierParams& params = {});

/// The relation of the scene's manipulated object at its pose.
/// @throws InputError if it penetrates an environmental object by more than the contact
/// distance tolerance.
RelationState identify_relation(const Scene& scene, const IdentificationParams& params = {});

/// A relation the simulated disassembly reached, the configuration where it first held, and the
/// disassembly motion that left it toward the next step (zero for the last step).
struct DisassemblyStep {
  RelationState state;
  Pose X_WO = Pose::Identity();
  Eigen::Vector3d motion_W = Eigen::Vector3d::Zero();
};

/// How a simulated disassembly ended.
enum class DisassemblyEnd {
  kFreeSpace,  // reached S
  kStopped,    // the stop predicate accepted a state
  kStuck,      // no motion breaks a contact without collision (or max_steps ran out)
};

struct Disassembly {
  /// The scene's relation first, then one step per change of relation.
  std::vector<DisassemblyStep> steps;
  DisassemblyEnd end = DisassemblyEnd::kStuck;
  /// Why it got stuck; empty otherwise.
  std::string reason;
};

/// Simulates disassembling the scene's object from its pose by translations, with the criteria
/// of Sec. III-C: (1) if a direct detach motion exists (a pure detaching direction, an extreme
/// ray of the admissible cone, that breaks contacts at once), take it; (2) otherwise a lateral
/// motion along a maintaining direction until a contact face's boundary is crossed; (3) among
/// candidates, the one that least reduces the contacts (distinct contact directions, then
/// contact area, then contact pairs; then the shorter motion). Each motion is carried out on the
/// geometry: the object is translated, contacts are recomputed, and the new relation is
/// classified; motions that would bring a face of the object onto an environment face it moves
/// toward are rejected. Along a maintaining axis the contacts break where the faces' extents
/// along the axis end (the vertex projection of Sec. IV-D): all at once gives S directly (the
/// stick: S-to-E), otherwise an intermediate relation. Repeats until S, until `stop` (if given)
/// accepts a state, or until stuck. Every state reached, also those that keep the relation, is
/// passed to `stop`; among the candidates of one criterion, one that `stop` accepts is taken
/// first (the observed pre relation decides between equally good motions).
Disassembly simulate_disassembly(
    const Scene& scene, const RelationState& initial, const IdentificationParams& params = {},
    const std::function<bool(const RelationState&, const Pose&)>& stop = {});

/// The transition the task of `post` achieved for its manipulated object.
///
/// Pre: the object's relation in `pre` if it was in that scene; S (pre_in_scene false) if `pre`
/// is null, lacks the object, or has it resting on the workcell's warehouse table (where the
/// paper's system does not observe); X_WO_pre is then its pose there, or its start pose in the
/// workcell (matched by instance id, else by model id).
///
/// Path (assembly order, pre first, post last): the simulated disassembly of the post
/// configuration, reversed, with motion_W the assembly direction (the negated disassembly
/// motion). The object not in the pre scene: [S, ..., post], the S step at the free
/// configuration near the goal where the disassembly reached S. The object in the pre scene:
/// if the disassembly reaches the pre relation with the same contact faces and the same
/// orientation (e.g. a block slid on the table into a corner), the path starts there with the
/// pre configuration, e.g. [A, C]; if the post itself matches, [post] when the poses are equal,
/// else [pre, post] (a lateral move). Otherwise the pre configuration's own disassembly comes
/// first: [pre, ..., S, S, ..., post], two consecutive S steps being a transport through free
/// space.
/// @throws InputError for an invalid world model (see make_scene, identify_relation) or a post
/// without a manipulated object.
/// @throws PathError if a disassembly gets stuck, or the object is neither in the pre scene nor
/// among the workcell's start objects.
Transition identify_transition(const WorldModel* pre, const WorldModel& post,
                               const ShapeLibrary& shapes, const Workcell* workcell,
                               const IdentificationParams& params = {});

}  // namespace apo::relation_classifier

#pragma once

/// Correcting observation errors task by task: fine localization from the identified face
/// contacts, the operation dependency list (ODL) that keeps each placed object's pose relative
/// to the objects it was put against, and the repair of wrongly identified contacts.
///
/// For the task of segment k (correct_task):
///  1. The environment is the corrected world after segment k - 1 (CorrectionState); the
///     manipulated object is where the recognizer observed it.
///  2. Its contacts with the environment are identified (contacts.hpp) and its pose corrected
///     onto them (fine_localization.hpp), solved together with the earlier objects it touches and
///     their ODL ancestors: each earlier object keeps its own contacts and may move only along
///     the directions they leave free, its deviation measured against its parent's correction.
///     Objects depending on a moved one move with it.
///  3. The contact set is consistent when the solve converges, every contact equation holds
///     within the residual tolerance, no corrected object penetrates another, no correction
///     exceeds its bound, exactly the assumed contacts are found at the corrected pose, and the
///     object is supported against gravity. An inconsistent set is repaired by the smallest
///     change that is consistent: contacts dropped (noise made two faces look touching) or added
///     (a face within the repair distance that the observation missed), fewer changes first,
///     then the smaller deviation from the observations. Support is the one soft test: an object
///     that nothing consistent can support is kept as observed.
///  4. The transition is identified (identification.hpp) in the corrected worlds; it carries the
///     corrected world with the observed poses beside it, the ODL, and the repairs. A task whose
///     contacts cannot be made consistent, or that has no path, gives a failed transition.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/contacts.hpp"
#include "apo/relation_classifier/fine_localization.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/relation_classifier/joiner.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

/// The corrected world and the operation dependency list after a task: per object, its observed
/// and corrected pose, and the objects and faces it was put against.
struct CorrectionState {
  struct Entry {
    std::string model_id;
    Pose X_WO = Pose::Identity();  // corrected
    Pose X_WO_observed = Pose::Identity();
    bool fixed = false;  // a fixed object of the workcell: never corrected
    std::string depends_on;
    std::uint64_t placed_in_segment = 0;
    std::vector<FaceContact> contacts;
  };
  std::map<std::string, Entry, std::less<>> objects;
};

/// The a-priori scene: the workcell's fixed objects and start objects, exact, with no ODL.
CorrectionState initial_correction_state(const Workcell& workcell);

/// A state that trusts `world` as observed (no ODL): where the state after the previous task is
/// not known.
CorrectionState observed_correction_state(const WorldModel& world, const Workcell* workcell);

/// The outcome of one task.
struct CorrectedTask {
  /// status kFailed (with the reason) when the contacts cannot be made consistent or no path
  /// exists; X_WO_post is then the observed pose.
  Transition transition;
  /// The state after the task, for the next one.
  CorrectionState after;
  /// Wall time of the correction and the repair alone (before the path is identified) [s].
  double correction_time_s = 0.0;
};

/// Corrects the task whose post world is `post` against `before` and identifies its transition
/// (see the file comment). `pre` may be null (the object came from the warehouse).
/// @throws InputError for world models that cannot be analysed (see identify_transition).
CorrectedTask correct_task(const WorldModel* pre, const WorldModel& post,
                           const CorrectionState& before, const ShapeLibrary& shapes,
                           const Workcell* workcell, const IdentificationParams& identification,
                           const FineLocalizationParams& params);

/// The tasks of a demonstration in segment order, each corrected against the state its
/// predecessor left: the relation classifier service's core. Segments may arrive in any order
/// and again; a segment whose predecessor's state is not known yet is corrected against its
/// observed pre world, and again when that state comes.
class CorrectedSequence {
 public:
  CorrectedSequence(const ShapeLibrary& shapes, const Workcell& workcell,
                    IdentificationParams identification, FineLocalizationParams params,
                    std::size_t max_segments = 4096);

  struct Output {
    std::uint64_t segment_id = 0;
    std::uint64_t stamp_ns = 0;
    /// The transition to publish (its content changed), or
    std::optional<Transition> transition;
    /// why the segment's world models cannot be used (InputError).
    std::string input_error;
  };

  /// Adds a joined segment; returns the segments whose transition is new or changed, ascending.
  std::vector<Output> add(JoinedSegment segment);

 private:
  const ShapeLibrary& shapes_;
  const Workcell& workcell_;
  IdentificationParams identification_;
  FineLocalizationParams params_;
  std::size_t max_segments_;
  std::map<std::uint64_t, JoinedSegment> segments_;
  std::map<std::uint64_t, CorrectionState> after_;
  // Fingerprints (fnv1a64) of the content last put out per segment.
  std::map<std::uint64_t, std::uint64_t> published_;
};

}  // namespace apo::relation_classifier

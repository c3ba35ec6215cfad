#include "apo/relation_classifier/observation_correction.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iterator>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "apo/common/state_file.hpp"
#include "apo/relation_classifier/json.hpp"

namespace apo::relation_classifier {
namespace {

using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

// A contact of the manipulated object: (its face, the other object, the other's face).
using Key = std::tuple<int, std::string, int>;

Key key_of(const ContactPair& c) {
  return {c.manipulated_face, c.environment_instance_id, c.environment_face};
}

std::string mm(double metres) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f mm", metres * 1e3);
  return buffer;
}

std::string deg(double radians) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f deg", radians * 180.0 / kPi);
  return buffer;
}

// Poses the recognizer carried over unchanged (it copies them; a new observation differs).
bool same_observation(const Pose& a, const Pose& b) {
  const PoseError e = pose_error(a, b);
  return e.translation_m <= 1e-9 && e.rotation_rad <= 1e-9;
}

// The objects of one task's correction, by index.
struct Objects {
  std::vector<std::string> ids;
  std::vector<std::shared_ptr<const ContactShape>> shapes;
  std::vector<Pose> X_WO;  // before the correction
  std::vector<bool> fixed;
  std::vector<int> parent;                         // ODL parent index, or -1
  std::vector<std::vector<FaceContact>> contacts;  // ODL contacts (none for the manipulated one)
  std::map<std::string, int, std::less<>> index;
  int manipulated = -1;

  int find(std::string_view id) const {
    const auto it = index.find(id);
    return it == index.end() ? -1 : it->second;
  }

  // The environment of object `self` at poses X: every other object.
  Environment environment(int self, const std::vector<Pose>& X) const {
    std::vector<EnvironmentObject> others;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (static_cast<int>(i) != self) {
        others.push_back({ids[i], shapes[i], X[i]});
      }
    }
    return Environment(std::move(others));
  }
};

// One candidate contact set of the manipulated object, corrected and tested.
struct Attempt {
  std::vector<ContactPair> contacts;
  std::vector<ContactRepair> repairs;
  std::vector<Pose> X_WO;      // every object after the correction
  std::vector<bool> variable;  // the objects the solve moved
  bool solved_only = false;    // solved, equations and bounds hold, geometry not tested yet
  bool consistent = false;
  bool supported = false;
  std::string problem;  // why it is inconsistent
  double cost = 0.0;
  /// The contacts at the corrected pose, and whether they differ from `contacts`.
  std::vector<ContactPair> found;
  bool found_differs = false;
};

std::string face_name(const ContactShape& shape, int face) {
  return shape.shape().face_label(face);
}

std::string describe(const Objects& objects, const ContactPair& c) {
  const int other = objects.find(c.environment_instance_id);
  const std::string other_face =
      other >= 0 ? face_name(*objects.shapes[static_cast<std::size_t>(other)], c.environment_face)
                 : std::to_string(c.environment_face);
  return "face " +
         face_name(*objects.shapes[static_cast<std::size_t>(objects.manipulated)],
                   c.manipulated_face) +
         " of '" + objects.ids[static_cast<std::size_t>(objects.manipulated)] + "' on '" +
         c.environment_instance_id + "' face " + other_face;
}

// Whether a contact faces up enough to bear the object's weight.
bool supported_by(const std::vector<ContactPair>& contacts, double angle_tolerance_rad) {
  return std::any_of(contacts.begin(), contacts.end(), [&](const ContactPair& c) {
    return c.normal_W.z() > std::sin(angle_tolerance_rad);
  });
}

// The smallest face index of `shape` coplanar with `face` (same outward normal and offset).
int plane_of(const ContactShape& shape, int face) {
  const std::vector<Face>& faces = shape.shape().faces;
  const Face& f = faces[static_cast<std::size_t>(face)];
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (faces[i].normal_O.dot(f.normal_O) > 1.0 - 1e-9 &&
        std::abs(faces[i].offset_m - f.offset_m) < 1e-7) {
      return static_cast<int>(i);
    }
  }
  return face;
}

// Contacts grouped by (plane of the manipulated face, other object, plane of its face), in order
// of first appearance.
std::vector<std::vector<ContactPair>> group_contacts(const Objects& objects,
                                                     const std::vector<ContactPair>& contacts) {
  std::vector<std::vector<ContactPair>> groups;
  std::vector<Key> keys;
  const ContactShape& mine = *objects.shapes[static_cast<std::size_t>(objects.manipulated)];
  for (const ContactPair& c : contacts) {
    const int other = objects.find(c.environment_instance_id);
    const Key k{plane_of(mine, c.manipulated_face), c.environment_instance_id,
                other >= 0
                    ? plane_of(*objects.shapes[static_cast<std::size_t>(other)], c.environment_face)
                    : c.environment_face};
    const auto it = std::find(keys.begin(), keys.end(), k);
    if (it == keys.end()) {
      keys.push_back(k);
      groups.push_back({c});
    } else {
      groups[static_cast<std::size_t>(it - keys.begin())].push_back(c);
    }
  }
  return groups;
}

bool has(const std::vector<ContactPair>& set, const ContactPair& c) {
  return std::any_of(set.begin(), set.end(),
                     [&](const ContactPair& d) { return key_of(d) == key_of(c); });
}

class Corrector {
 public:
  /// `facing`: the face pairs of the manipulated object with opposite normals near it, whose
  /// faces it must not be pushed through.
  Corrector(const Objects& objects, const IdentificationParams& identification,
            const FineLocalizationParams& params, const std::vector<ContactPair>& facing)
      : objects_(objects), identification_(identification), params_(params), facing_(facing) {}

  /// Solves the set and tests what the solution itself tells: the contact equations and the
  /// correction bounds. `solved_only` is then true if those hold and finish() must follow.
  /// `start`: where the solve starts (the solution of a set with fewer contacts), or null.
  Attempt solve(std::vector<ContactPair> contacts, std::vector<ContactRepair> repairs,
                const std::vector<Pose>* start = nullptr) const {
    Attempt a;
    a.contacts = std::move(contacts);
    a.repairs = std::move(repairs);
    a.supported = supported_by(a.contacts, identification_.classifier.angle_tolerance_rad);
    const int m = objects_.manipulated;
    const std::size_t n = objects_.ids.size();

    // The variables: the manipulated object, the movable objects it touches, their ancestors.
    std::vector<bool> variable(n, false);
    variable[static_cast<std::size_t>(m)] = true;
    for (const ContactPair& c : a.contacts) {
      for (int o = objects_.find(c.environment_instance_id); o >= 0;
           o = objects_.parent[static_cast<std::size_t>(o)]) {
        if (objects_.fixed[static_cast<std::size_t>(o)] || variable[static_cast<std::size_t>(o)]) {
          break;
        }
        variable[static_cast<std::size_t>(o)] = true;
      }
    }
    LocalizationProblem problem;
    for (std::size_t i = 0; i < n; ++i) {
      LocalizedObject o;
      o.instance_id = objects_.ids[i];
      o.shape = objects_.shapes[i];
      o.X_WO = objects_.X_WO[i];
      o.variable = variable[i];
      const int p = objects_.parent[i];
      o.parent = variable[i] && p >= 0 && variable[static_cast<std::size_t>(p)] ? p : -1;
      problem.objects.push_back(std::move(o));
    }
    for (const ContactPair& c : a.contacts) {
      problem.contacts.push_back(
          {m, c.manipulated_face, objects_.find(c.environment_instance_id), c.environment_face});
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!variable[i] || static_cast<int>(i) == m) {
        continue;
      }
      for (const FaceContact& f : objects_.contacts[i]) {
        const int other = objects_.find(f.other_instance_id);
        if (other >= 0 && other != static_cast<int>(i)) {
          problem.contacts.push_back({static_cast<int>(i), f.face, other, f.other_face});
        }
      }
    }
    if (start != nullptr) {
      problem.start = *start;
    }
    const LocalizationResult result = localize(problem, params_);
    a.cost = result.deviation_cost;
    a.X_WO = carry_dependents(result.X_WO, variable);
    a.variable = std::move(variable);
    a.problem = check_equations(a, result);
    a.solved_only = a.problem.empty();
    return a;
  }

  /// The pose of the manipulated object nearest to its observation that lies inside none of the
  /// `faces` partners (the earlier objects stay).
  Pose push_out(const std::vector<ContactPair>& faces) const {
    const int m = objects_.manipulated;
    LocalizationProblem problem;
    for (std::size_t i = 0; i < objects_.ids.size(); ++i) {
      LocalizedObject o;
      o.instance_id = objects_.ids[i];
      o.shape = objects_.shapes[i];
      o.X_WO = objects_.X_WO[i];
      o.variable = static_cast<int>(i) == m;
      problem.objects.push_back(std::move(o));
    }
    for (const ContactPair& c : faces) {
      problem.contacts.push_back({m, c.manipulated_face, objects_.find(c.environment_instance_id),
                                  c.environment_face, ContactKind::kKeepOut});
    }
    return localize(problem, params_).X_WO[static_cast<std::size_t>(m)];
  }

  /// Solves and tests the set completely.
  Attempt evaluate(std::vector<ContactPair> contacts, std::vector<ContactRepair> repairs) const {
    Attempt a = solve(std::move(contacts), std::move(repairs));
    finish(a);
    return a;
  }

  /// The tests that need the geometry at the corrected poses (penetration, the contacts found
  /// there), for an attempt whose equations and bounds hold.
  void finish(Attempt& a) const {
    if (a.solved_only) {
      a.problem = check_geometry(a);
      a.solved_only = false;
    }
    a.consistent = a.problem.empty();
  }

 private:
  // Objects that are no variables move with their nearest moved ancestor.
  std::vector<Pose> carry_dependents(const std::vector<Pose>& solved,
                                     const std::vector<bool>& variable) const {
    const std::size_t n = solved.size();
    std::vector<Pose> X = solved;
    std::vector<int> done(n, 0);  // 0 not yet, 1 in progress, 2 done
    const std::function<void(std::size_t)> settle = [&](std::size_t i) {
      if (done[i] == 2 || variable[i]) {
        done[i] = 2;
        return;
      }
      done[i] = 1;
      const int p = objects_.parent[i];
      if (p >= 0 && done[static_cast<std::size_t>(p)] != 1) {
        const auto pi = static_cast<std::size_t>(p);
        settle(pi);
        X[i] = X[pi] * objects_.X_WO[pi].inverse() * objects_.X_WO[i];
      }
      done[i] = 2;
    };
    for (std::size_t i = 0; i < n; ++i) {
      settle(i);
    }
    return X;
  }

  std::string check_equations(const Attempt& a, const LocalizationResult& result) const {
    const std::vector<bool>& variable = a.variable;
    // Convergence itself is not asked for: what counts is whether the equations hold.
    for (const ContactResidual& r : result.residuals) {
      const std::string& object = objects_.ids[static_cast<std::size_t>(r.contact.object)];
      const std::string& other = objects_.ids[static_cast<std::size_t>(r.contact.other)];
      const std::string what =
          "face " +
          face_name(*objects_.shapes[static_cast<std::size_t>(r.contact.object)], r.contact.face) +
          " of '" + object + "' on '" + other + "' face " +
          face_name(*objects_.shapes[static_cast<std::size_t>(r.contact.other)],
                    r.contact.other_face);
      if (r.distance_m > params_.residual_tolerance_m ||
          r.angle_rad > params_.residual_tolerance_rad) {
        return what + " stays " + mm(r.distance_m) + " / " + deg(r.angle_rad) +
               " off after correction: the contacts contradict each other";
      }
      if (r.paired && r.gap_m < -params_.penetration_tolerance_m) {
        return what + ": the clearance is " + mm(-2.0 * r.gap_m) + " too narrow";
      }
    }
    for (std::size_t i = 0; i < variable.size(); ++i) {
      if (!variable[i]) {
        continue;
      }
      const PoseError e = pose_error(objects_.X_WO[i], a.X_WO[i]);
      if (e.translation_m > params_.max_correction_m ||
          e.rotation_rad > params_.max_correction_rad) {
        return "correcting '" + objects_.ids[i] + "' would move it by " + mm(e.translation_m) +
               " / " + deg(e.rotation_rad) + ", more than the bound (" +
               mm(params_.max_correction_m) + " / " + deg(params_.max_correction_rad) +
               "): a wrong observation";
      }
    }
    return {};
  }

  std::string check_geometry(Attempt& a) const {
    const int m = objects_.manipulated;
    const std::vector<bool>& variable = a.variable;
    for (std::size_t i = 0; i < variable.size(); ++i) {
      if (!variable[i]) {
        continue;
      }
      const Environment around = objects_.environment(static_cast<int>(i), a.X_WO);
      if (const auto p = find_penetration(*objects_.shapes[i], a.X_WO[i], around,
                                          params_.penetration_tolerance_m)) {
        return "corrected, '" + objects_.ids[i] + "' " + *p;
      }
    }
    if (const auto p = face_through_face(a.X_WO)) {
      return "corrected, '" + objects_.ids[static_cast<std::size_t>(m)] + "' " + *p;
    }
    // Exactly the assumed contacts at the corrected pose.
    const Environment around = objects_.environment(m, a.X_WO);
    a.found = find_contacts(*objects_.shapes[static_cast<std::size_t>(m)],
                            a.X_WO[static_cast<std::size_t>(m)], around, identification_.contacts);
    const std::vector<ContactPair>& found = a.found;
    std::set<Key> want;
    for (const ContactPair& c : a.contacts) {
      want.insert(key_of(c));
    }
    std::set<Key> dropped;
    for (const ContactRepair& r : a.repairs) {
      if (!r.added) {
        dropped.insert(key_of(r.contact));
      }
    }
    std::set<Key> got;
    for (const ContactPair& c : found) {
      got.insert(key_of(c));
      if (want.count(key_of(c)) == 0 && dropped.count(key_of(c)) == 0) {
        a.found_differs = true;
        return "at the corrected pose " + describe(objects_, c) + " is a contact too";
      }
    }
    for (const ContactPair& c : a.contacts) {
      if (got.count(key_of(c)) == 0) {
        a.found_differs = true;
        return "at the corrected pose " + describe(objects_, c) + " is no contact";
      }
    }
    return {};
  }

  // The vertex test misses a face pushed through a face with no vertex inside (a stick 2 mm into
  // the wall of its hole, its corners above and below the block): the middle of each facing
  // pair's overlap, and its corners half-way to the middle, must not lie inside the partner.
  std::optional<std::string> face_through_face(const std::vector<Pose>& X) const {
    const auto m = static_cast<std::size_t>(objects_.manipulated);
    const ContactShape& shape = *objects_.shapes[m];
    double worst = params_.penetration_tolerance_m;
    std::optional<std::string> result;
    for (const ContactPair& c : facing_) {
      const int o = objects_.find(c.environment_instance_id);
      if (o < 0) {
        continue;
      }
      const auto e = static_cast<std::size_t>(o);
      const std::vector<Vector3d> corners = overlap_vertices_O(
          shape, X[m], c.manipulated_face, *objects_.shapes[e], X[e], c.environment_face);
      if (corners.empty()) {
        continue;
      }
      Vector3d middle = Vector3d::Zero();
      for (const Vector3d& p : corners) {
        middle += p;
      }
      middle /= static_cast<double>(corners.size());
      const Pose X_EO = X[e].inverse() * X[m];
      const auto test = [&](const Vector3d& p_O) {
        const double depth = depth_inside(objects_.shapes[e]->shape(), X_EO * p_O, worst);
        if (depth > worst) {
          worst = depth;
          result = "penetrates '" + c.environment_instance_id + "' by " + mm(depth) +
                   " (its face " + face_name(shape, c.manipulated_face) + " lies inside face " +
                   face_name(*objects_.shapes[e], c.environment_face) + ")";
        }
      };
      test(middle);
      for (const Vector3d& p : corners) {
        test(0.5 * (p + middle));
      }
    }
    return result;
  }

  const Objects& objects_;
  const IdentificationParams& identification_;
  const FineLocalizationParams& params_;
  const std::vector<ContactPair>& facing_;
};

// Every way to change the contact set by exactly `changes` drops and additions.
void for_each_change(std::size_t contacts, std::size_t candidates, int changes,
                     const std::function<void(const std::vector<std::size_t>&,
                                              const std::vector<std::size_t>&)>& f) {
  const std::size_t total = contacts + candidates;
  std::vector<std::size_t> pick;
  const std::function<void(std::size_t)> recurse = [&](std::size_t from) {
    if (static_cast<int>(pick.size()) == changes) {
      std::vector<std::size_t> drops;
      std::vector<std::size_t> adds;
      for (std::size_t p : pick) {
        (p < contacts ? drops : adds).push_back(p < contacts ? p : p - contacts);
      }
      f(drops, adds);
      return;
    }
    for (std::size_t i = from; i < total; ++i) {
      pick.push_back(i);
      recurse(i + 1);
      pick.pop_back();
    }
  };
  recurse(0);
}

// The transition of Part I: poses as observed. The world lists them as their own corrections.
CorrectedTask identify_as_observed(const WorldModel* pre, const WorldModel& post,
                                   const CorrectionState& before, const ShapeLibrary& shapes,
                                   const Workcell* workcell,
                                   const IdentificationParams& identification) {
  CorrectedTask out;
  out.after = before;
  const std::string& id = *post.manipulated_instance_id;
  try {
    out.transition = identify_transition(pre, post, shapes, workcell, identification);
  } catch (const PathError& e) {
    Transition& t = out.transition;
    t.status = TransitionStatus::kFailed;
    t.reason = std::string("no path: ") + e.what();
    t.manipulated_instance_id = id;
    t.model_id = post.find(id)->model_id;
    t.X_WO_post = post.find(id)->X_WO;
  }
  for (const ObjectInstance& o : post.objects) {
    CorrectionState::Entry& e = out.after.objects[o.instance_id];
    e.model_id = o.model_id;
    e.X_WO = o.X_WO;
    e.X_WO_observed = o.X_WO;
    if (o.instance_id == id) {
      e.placed_in_segment = post.segment_id;
    }
    out.transition.world.push_back(
        {o.instance_id, o.model_id, o.X_WO, o.X_WO, e.depends_on, e.placed_in_segment, e.contacts});
  }
  return out;
}

}  // namespace

CorrectionState initial_correction_state(const Workcell& workcell) {
  CorrectionState state;
  for (const PlacedObject& o : workcell.fixed_objects) {
    state.objects[o.instance_id] = {o.model_id, o.X_WO, o.X_WO, true, "", 0, {}};
  }
  for (const PlacedObject& o : workcell.start_objects) {
    state.objects[o.instance_id] = {o.model_id, o.X_WO, o.X_WO, false, "", 0, {}};
  }
  return state;
}

CorrectionState observed_correction_state(const WorldModel& world, const Workcell* workcell) {
  CorrectionState state;
  for (const ObjectInstance& o : world.objects) {
    const bool fixed =
        workcell != nullptr &&
        std::any_of(workcell->fixed_objects.begin(), workcell->fixed_objects.end(),
                    [&](const PlacedObject& f) { return f.instance_id == o.instance_id; });
    state.objects[o.instance_id] = {o.model_id, o.X_WO, o.X_WO, fixed, "", 0, {}};
  }
  return state;
}

CorrectedTask correct_task(const WorldModel* pre, const WorldModel& post,
                           const CorrectionState& before, const ShapeLibrary& shapes,
                           const Workcell* workcell, const IdentificationParams& identification,
                           const FineLocalizationParams& params) {
  if (!post.manipulated_instance_id || post.manipulated_instance_id->empty()) {
    throw InputError("post world model of segment " + std::to_string(post.segment_id) +
                     ": no manipulated object is marked");
  }
  const std::string& id = *post.manipulated_instance_id;
  make_scene(post, id, shapes, "post world model");  // validates the world model
  if (pre != nullptr) {
    if (const std::vector<std::string> problems = pre->validate(shapes.models());
        !problems.empty()) {
      throw InputError("pre world model: " + problems.front());
    }
  }

  if (!params.enabled) {
    return identify_as_observed(pre, post, before, shapes, workcell, identification);
  }

  const auto started = std::chrono::steady_clock::now();
  // The objects: the environment where the state has it, the manipulated object as observed.
  Objects objects;
  for (const ObjectInstance& o : post.objects) {
    // The state's correction holds while the recognizer still reports the pose it corrected; a
    // pose observed anew replaces it (and the object's ODL entry).
    const auto entry = before.objects.find(o.instance_id);
    const bool known = entry != before.objects.end() && entry->second.model_id == o.model_id &&
                       same_observation(entry->second.X_WO_observed, o.X_WO);
    const bool fixed =
        known ? entry->second.fixed
              : workcell != nullptr &&
                    std::any_of(
                        workcell->fixed_objects.begin(), workcell->fixed_objects.end(),
                        [&](const PlacedObject& f) { return f.instance_id == o.instance_id; });
    objects.index[o.instance_id] = static_cast<int>(objects.ids.size());
    objects.ids.push_back(o.instance_id);
    objects.shapes.push_back(shapes.find(o.model_id));
    objects.X_WO.push_back(o.instance_id == id || !known ? o.X_WO : entry->second.X_WO);
    objects.fixed.push_back(fixed);
  }
  objects.manipulated = objects.find(id);
  objects.parent.assign(objects.ids.size(), -1);
  objects.contacts.assign(objects.ids.size(), {});
  for (std::size_t i = 0; i < objects.ids.size(); ++i) {
    const auto entry = before.objects.find(objects.ids[i]);
    if (static_cast<int>(i) == objects.manipulated || entry == before.objects.end() ||
        !same_observation(entry->second.X_WO_observed, post.objects[i].X_WO)) {
      continue;
    }
    // The manipulated object was moved: what was put against it no longer depends on it.
    if (entry->second.depends_on != id) {
      objects.parent[i] = objects.find(entry->second.depends_on);
    }
    for (const FaceContact& f : entry->second.contacts) {
      if (f.other_instance_id != id) {
        objects.contacts[i].push_back(f);
      }
    }
  }

  const auto m = static_cast<std::size_t>(objects.manipulated);
  const Pose X_WO_observed = objects.X_WO[m];
  const Environment environment = objects.environment(objects.manipulated, objects.X_WO);
  const std::vector<ContactPair> observed =
      find_contacts(*objects.shapes[m], X_WO_observed, environment, identification.contacts);
  ContactParams loose = identification.contacts;
  loose.distance_tolerance_m = std::max(loose.distance_tolerance_m, params.repair_distance_m);
  loose.angle_tolerance_rad = std::max(loose.angle_tolerance_rad, params.repair_angle_rad);
  std::vector<ContactPair> candidates;
  {
    std::set<Key> have;
    for (const ContactPair& c : observed) {
      have.insert(key_of(c));
    }
    for (ContactPair& c : find_contacts(*objects.shapes[m], X_WO_observed, environment, loose)) {
      if (have.count(key_of(c)) == 0) {
        candidates.push_back(std::move(c));
      }
    }
  }

  // Face pairs with opposite normals within twice the repair window: what a correction must not
  // push the object through, and what an outlier is pushed out of. Wider than the repair window
  // since a tilted face lies deeper inside at one end.
  ContactParams wide = loose;
  wide.distance_tolerance_m = 2.0 * loose.distance_tolerance_m;
  const std::vector<ContactPair> facing =
      find_contacts(*objects.shapes[m], X_WO_observed, environment, wide);
  const Corrector corrector(objects, identification, params, facing);
  // An attempt with the set `to`, its differences from the observed set recorded as repairs.
  const auto attempt = [&](std::vector<ContactPair> to, const std::string& why_added,
                           const std::string& why_dropped,
                           const std::vector<Pose>* start = nullptr) {
    std::vector<ContactRepair> repairs;
    for (const ContactPair& c : observed) {
      if (!has(to, c)) {
        repairs.push_back({c, false, why_dropped});
      }
    }
    for (const ContactPair& c : to) {
      if (!has(observed, c)) {
        repairs.push_back({c, true, why_added});
      }
    }
    return corrector.solve(std::move(to), std::move(repairs), start);
  };
  // Of solved attempts, the first by `rank` that is consistent: the geometry tests, the costly
  // part, run only until one passes.
  const auto first_consistent = [&](std::vector<Attempt>& solved, const auto& rank) {
    std::sort(solved.begin(), solved.end(),
              [&](const Attempt& a, const Attempt& b) { return rank(a) < rank(b); });
    std::optional<Attempt> best;
    for (Attempt& a : solved) {
      corrector.finish(a);
      if (a.consistent) {
        best = std::move(a);
        break;
      }
    }
    return best;
  };

  const Attempt as_observed = corrector.evaluate(observed, {});
  const std::string first_problem = as_observed.problem;

  // The observed and the candidate contacts that are not in `set`.
  const auto candidates_besides = [&](const std::vector<ContactPair>& set) {
    std::vector<ContactPair> out;
    for (const ContactPair& c : observed) {
      if (!has(set, c)) {
        out.push_back(c);
      }
    }
    for (const ContactPair& c : candidates) {
      if (!has(set, c) && !has(out, c)) {
        out.push_back(c);
      }
    }
    return out;
  };
  // Repairs change whole groups of coplanar face pairs (a block's bottom is four trapezoids on
  // the table, one contact), starting from `base`: groups of it dropped, groups of the other
  // candidates added, fewer changes first, supported sets first, then the smaller deviation.
  const auto repair_from = [&](const std::vector<ContactPair>& base, bool base_consistent,
                               const std::string& why) {
    const std::vector<std::vector<ContactPair>> present = group_contacts(objects, base);
    const std::vector<std::vector<ContactPair>> missing =
        group_contacts(objects, candidates_besides(base));
    const auto changed_set = [&](const std::vector<std::size_t>& drops,
                                 const std::vector<std::size_t>& adds) {
      std::vector<ContactPair> set;
      for (std::size_t g = 0; g < present.size(); ++g) {
        if (std::find(drops.begin(), drops.end(), g) == drops.end()) {
          set.insert(set.end(), present[g].begin(), present[g].end());
        }
      }
      for (std::size_t g : adds) {
        set.insert(set.end(), missing[g].begin(), missing[g].end());
      }
      return set;
    };
    std::optional<Attempt> best;
    for (int changes = 1; changes <= params.max_repair_changes && !best; ++changes) {
      std::vector<Attempt> solved;
      for_each_change(
          present.size(), missing.size(), changes,
          [&](const std::vector<std::size_t>& drops, const std::vector<std::size_t>& adds) {
            Attempt a = attempt(changed_set(drops, adds), "missed by the observation: " + why,
                                "spurious: " + why);
            if (a.solved_only && (a.supported || !base_consistent)) {
              solved.push_back(std::move(a));
            }
          });
      best = first_consistent(
          solved, [](const Attempt& x) { return std::make_pair(x.supported ? 0 : 1, x.cost); });
    }
    return best;
  };
  // The contacts where the correction put it: faces that only looked touching (an edge strip of
  // a face observed a little low) part, faces it was brought onto join.
  const auto refine = [&](Attempt a) {
    for (int round = 0; round < 3 && !a.consistent && a.found_differs; ++round) {
      Attempt refined =
          attempt(a.found, "a contact at the corrected pose", "no contact at the corrected pose");
      corrector.finish(refined);
      a = std::move(refined);
    }
    return a;
  };
  Attempt chosen = refine(as_observed);
  if (!chosen.consistent) {
    chosen = as_observed;
  }
  if (!chosen.consistent || !chosen.supported) {
    const std::string why =
        chosen.consistent ? "nothing supported '" + id + "' against gravity" : first_problem;
    if (std::optional<Attempt> best = repair_from(observed, chosen.consistent, why)) {
      chosen = std::move(*best);
    }
  }
  // An outlier: an observation so far off that the object lies inside its neighbours (3 mm into
  // a wall that leaves 0.2 mm of clearance) gives contacts that no repair of a few changes mends.
  // The pose nearest to the observation that keeps out of every face within the repair window is
  // the start instead; the contacts found there are repaired as the observed ones are. So is an
  // observation that nothing consistent near it supported.
  if (!chosen.consistent || !chosen.supported) {
    const Pose pushed = corrector.push_out(facing);
    const std::vector<ContactPair> start =
        find_contacts(*objects.shapes[m], pushed, environment, identification.contacts);
    Attempt a = refine([&] {
      Attempt s = attempt(start, "pushed out of its neighbours: " + first_problem,
                          "pushed out of its neighbours: " + first_problem);
      corrector.finish(s);
      return s;
    }());
    if (!a.consistent || !a.supported) {
      const std::string why = a.consistent ? "nothing supported '" + id + "' against gravity"
                                           : "pushed out of its neighbours: " + first_problem;
      if (std::optional<Attempt> best = repair_from(a.contacts, a.consistent, why)) {
        a = std::move(*best);
      }
    }
    // Only a supported outcome: one that drops every contact says no more than the failure.
    if (a.consistent && a.supported) {
      chosen = std::move(a);
    }
  }
  const std::vector<std::vector<ContactPair>> missing =
      group_contacts(objects, candidates_besides({}));
  // Faces within the observation error of a contact are one: a group of candidate contacts whose
  // addition keeps the set consistent and costs the observations at most snap_chi2 more is
  // added (a stick whose wall the noise moved 1.2 mm away is still between both walls).
  if (chosen.consistent) {
    for (int round = 0; round < 3; ++round) {
      std::vector<Attempt> solved;
      for (const std::vector<ContactPair>& group : missing) {
        if (has(chosen.contacts, group.front())) {
          continue;
        }
        std::vector<ContactPair> set = chosen.contacts;
        set.insert(set.end(), group.begin(), group.end());
        // From the set's solution: one contact more moves it little.
        Attempt a = attempt(std::move(set), "", "", &chosen.X_WO);
        if (a.solved_only && a.cost - chosen.cost <= params.snap_chi2) {
          solved.push_back(std::move(a));
        }
      }
      std::optional<Attempt> best =
          first_consistent(solved, [](const Attempt& x) { return x.cost; });
      if (!best) {
        break;
      }
      const double best_delta = best->cost - chosen.cost;
      char delta[64];
      std::snprintf(delta, sizeof delta, "%.1f", best_delta);
      for (ContactRepair& r : best->repairs) {
        // Earlier repairs keep their reasons; the new ones say why.
        for (const ContactRepair& old : chosen.repairs) {
          if (key_of(old.contact) == key_of(r.contact) && old.added == r.added) {
            r.reason = old.reason;
          }
        }
        if (r.reason.empty()) {
          r.reason = r.added ? std::string(
                                   "missed by the observation: within its error "
                                   "(chi-square +") +
                                   delta + ")"
                             : "spurious";
        }
      }
      chosen = std::move(*best);
    }
  }

  CorrectedTask out;
  out.correction_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  out.after = before;
  for (auto& [other, entry] : out.after.objects) {
    if (entry.depends_on == id) {
      entry.depends_on.clear();
    }
    std::erase_if(entry.contacts, [&](const FaceContact& f) { return f.other_instance_id == id; });
  }
  Transition& t = out.transition;
  const auto fail = [&](const std::string& reason) {
    t.status = TransitionStatus::kFailed;
    t.reason = reason;
    t.manipulated_instance_id = id;
    t.model_id = post.find(id)->model_id;
    t.X_WO_post = X_WO_observed;
    t.post = relation_state(observed, identification.classifier);
    CorrectionState::Entry& e = out.after.objects[id];
    e = {t.model_id, X_WO_observed, X_WO_observed, false, "", post.segment_id, {}};
  };
  if (!chosen.consistent) {
    fail("the contacts of '" + id + "' admit no consistent configuration: " + first_problem);
    return out;
  }

  // The corrected worlds.
  WorldModel post_corrected = post;
  for (ObjectInstance& o : post_corrected.objects) {
    o.X_WO = chosen.X_WO[static_cast<std::size_t>(objects.find(o.instance_id))];
  }
  std::optional<WorldModel> pre_corrected;
  if (pre != nullptr) {
    pre_corrected = *pre;
    for (ObjectInstance& o : pre_corrected->objects) {
      const int i = objects.find(o.instance_id);
      if (o.instance_id == id) {
        const auto entry = before.objects.find(id);
        if (entry != before.objects.end() && entry->second.model_id == o.model_id) {
          o.X_WO = entry->second.X_WO;
        }
      } else if (i >= 0) {
        o.X_WO = chosen.X_WO[static_cast<std::size_t>(i)];
      }
    }
  }
  try {
    t = identify_transition(pre_corrected ? &*pre_corrected : nullptr, post_corrected, shapes,
                            workcell, identification);
  } catch (const PathError& e) {
    fail(std::string("no path: ") + e.what());
    return out;
  }
  t.repairs = chosen.repairs;
  // A dropped contact may still lie within the contact tolerance: it is not one.
  const auto is_dropped = [&](const ContactPair& c) {
    return std::any_of(chosen.repairs.begin(), chosen.repairs.end(), [&](const ContactRepair& r) {
      return !r.added && key_of(r.contact) == key_of(c);
    });
  };
  if (std::any_of(t.post.contacts.begin(), t.post.contacts.end(), is_dropped)) {
    std::vector<ContactPair> kept = t.post.contacts;
    std::erase_if(kept, is_dropped);
    t.post = relation_state(std::move(kept), identification.classifier);
    if (!t.path.empty()) {
      t.path.back().relation = t.post.relation;
    }
  }

  // The state after the task and the ODL entry of the manipulated object.
  for (std::size_t i = 0; i < objects.ids.size(); ++i) {
    CorrectionState::Entry& e = out.after.objects[objects.ids[i]];
    const ObjectInstance* o = post.find(objects.ids[i]);
    e.model_id = o->model_id;
    e.X_WO = chosen.X_WO[i];
    const auto old_entry = before.objects.find(objects.ids[i]);
    if (static_cast<int>(i) == objects.manipulated || old_entry == before.objects.end() ||
        !same_observation(old_entry->second.X_WO_observed, o->X_WO)) {
      e.X_WO_observed = o->X_WO;
      e.fixed = objects.fixed[i];
      if (static_cast<int>(i) != objects.manipulated) {
        e.depends_on.clear();
        e.contacts.clear();
      }
    }
  }
  CorrectionState::Entry& me = out.after.objects[id];
  me.placed_in_segment = post.segment_id;
  me.contacts.clear();
  std::map<std::string, double> area;
  for (const ContactPair& c : chosen.contacts) {
    me.contacts.push_back({c.manipulated_face, c.environment_instance_id, c.environment_face});
    const int other = objects.find(c.environment_instance_id);
    if (other >= 0 && !objects.fixed[static_cast<std::size_t>(other)]) {
      area[c.environment_instance_id] += c.overlap_area_m2;
    }
  }
  me.depends_on.clear();
  double most = 0.0;
  for (const auto& [other, a] : area) {
    if (a > most) {
      most = a;
      me.depends_on = other;
    }
  }
  for (const ObjectInstance& o : post.objects) {
    const CorrectionState::Entry& e = out.after.objects.at(o.instance_id);
    t.world.push_back(
        {o.instance_id, o.model_id, o.X_WO, e.X_WO, e.depends_on, e.placed_in_segment, e.contacts});
  }
  return out;
}

CorrectedSequence::CorrectedSequence(const ShapeLibrary& shapes, const Workcell& workcell,
                                     IdentificationParams identification,
                                     FineLocalizationParams params, std::size_t max_segments)
    : shapes_(shapes),
      workcell_(workcell),
      identification_(std::move(identification)),
      params_(std::move(params)),
      max_segments_(max_segments) {}

std::vector<CorrectedSequence::Output> CorrectedSequence::add(JoinedSegment segment) {
  const std::uint64_t first = segment.segment_id;
  segments_[first] = std::move(segment);
  std::vector<Output> out;
  for (auto it = segments_.find(first); it != segments_.end(); ++it) {
    const std::uint64_t k = it->first;
    const JoinedSegment& s = it->second;
    CorrectionState before;
    if (const auto previous = after_.find(k - 1); k > 1 && previous != after_.end()) {
      before = previous->second;
    } else if (k <= 1) {
      before = initial_correction_state(workcell_);
    } else {
      before = observed_correction_state(s.pre, &workcell_);
    }
    Output o;
    o.segment_id = k;
    o.stamp_ns = s.post_stamp_ns;
    std::string content;
    try {
      CorrectedTask task =
          correct_task(&s.pre, s.post, before, shapes_, &workcell_, identification_, params_);
      after_[k] = std::move(task.after);
      content = transition_to_json(task.transition).dump();
      o.transition = std::move(task.transition);
    } catch (const InputError& e) {
      after_[k] = std::move(before);
      o.input_error = e.what();
      content = std::string("error: ") + e.what();
    }
    const std::uint64_t fingerprint = fnv1a64(content);
    std::uint64_t& last = published_[k];
    if (last != fingerprint) {
      last = fingerprint;
      out.push_back(std::move(o));
    }
    // Later segments depend on this one's state only through an unbroken chain.
    if (const auto next = std::next(it); next != segments_.end() && next->first != k + 1) {
      break;
    }
  }
  while (segments_.size() > max_segments_) {
    const std::uint64_t oldest = segments_.begin()->first;
    segments_.erase(oldest);
    after_.erase(oldest);
    published_.erase(oldest);
  }
  return out;
}

}  // namespace apo::relation_classifier

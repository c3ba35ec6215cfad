#include "apo/planner/planner.hpp"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "apo/planner/demons.hpp"
#include "apo/planner/geometry.hpp"
#include "apo/planner/grasp.hpp"
#include "apo/planner/task_model.hpp"
#include "apo/relation_classifier/corrected_world.hpp"

namespace apo::planner {
namespace {

using Eigen::Vector3d;
using relation_classifier::Classification;
using relation_classifier::ContactPair;
using relation_classifier::to_letter;
using relation_classifier::Transition;

// The object moved when its pose changed by more than this.
constexpr double kMovedTranslationM = 1e-4;
constexpr double kMovedRotationRad = 1e-3;
// Contact directions closer than 3 degrees are one direction (as the classifier merges them).
constexpr double kSameDirectionCosine = 0.9986;
// At most this many distinct new directions are searched for nested subsets (2^12 masks).
constexpr std::size_t kMaxSubsetGroups = 12;

// A planning failure, thrown inside this file and returned as a failed plan by plan_task.
struct Failed {
  PlanFailure kind;
  std::string reason;
};

std::string letter(Relation r) { return std::string(1, to_letter(r)); }

using ContactKey = std::tuple<std::string, int, int>;

ContactKey key(const ContactFace& c) {
  return {c.environment_instance_id, c.environment_face, c.manipulated_face};
}

bool contains(const std::vector<ContactFace>& set, const ContactFace& c) {
  return std::any_of(set.begin(), set.end(),
                     [&](const ContactFace& s) { return key(s) == key(c); });
}

// A relation on the way to the goal and the contacts that form it.
struct Node {
  Relation relation = Relation::kS;
  std::vector<ContactFace> contacts;
  std::optional<Pose> X_WO;              // where it holds, if the path says
  Vector3d motion_W = Vector3d::Zero();  // observed assembly motion leaving it
};

Classification classify_contacts(const std::vector<ContactFace>& contacts) {
  std::vector<Vector3d> normals;
  normals.reserve(contacts.size());
  for (const ContactFace& c : contacts) {
    normals.push_back(c.environment_W.normal_W);
  }
  return relation_classifier::classify(normals);
}

// A model of the chain before instantiation.
struct ChainEntry {
  const AbstractTaskModel* model = nullptr;
  Node from;
  Node to;
  Vector3d observed_W = Vector3d::Zero();
  bool pre_environment = false;    // checked against the pre world (detach, transport)
  std::optional<Pose> entry_X_WO;  // fixed start (object already there)
};

class Planner {
 public:
  Planner(const Transition& t, const WorldModel& pre, const WorldModel& post,
          const ModelLibrary& models, const Workcell& workcell, const PlannerParams& params)
      : t_(t), pre_(pre), post_(post), models_(models), workcell_(workcell), params_(params) {}

  void run(TaskPlan& plan);

 private:
  [[noreturn]] void fail(PlanFailure kind, const std::string& what) const {
    throw Failed{kind, t_.manipulated_instance_id + ": " + what};
  }

  void check_input();
  std::vector<PlacedModel> environment(const WorldModel& world, const char* which) const;
  ContactFace contact_face(const ContactPair& pair, const std::vector<PlacedModel>& env,
                           const char* which) const;
  std::vector<ContactFace> touching(const std::vector<ContactFace>& candidates,
                                    const Pose& X_WO) const;
  std::optional<std::vector<std::vector<ContactFace>>> nested_subsets(
      const std::vector<ContactFace>& lo, const std::vector<ContactFace>& hi,
      std::span<const Relation> relations) const;
  std::vector<Node> path_nodes();
  void add_pick(const Node& support, const Vector3d& observed);
  void add_transport(const Node& from);
  void expand(const std::vector<Node>& nodes);
  void add_pair(const Node& from, const Node& to);
  void instantiate(std::vector<PlanStep>& steps) const;
  DemonInput demon_input(std::size_t j, const std::vector<PlanStep>& steps) const;

  const Transition& t_;
  const WorldModel& pre_;
  const WorldModel& post_;
  const ModelLibrary& models_;
  const Workcell& workcell_;
  const PlannerParams& params_;
  const ObjectModel* object_ = nullptr;
  ContactTolerances tolerances_;
  std::vector<PlacedModel> env_pre_;
  std::vector<PlacedModel> env_post_;
  std::vector<ChainEntry> chain_;
};

void Planner::check_input() {
  if (t_.manipulated_instance_id.empty()) {
    throw Failed{PlanFailure::kInvalidInput, "the transition names no manipulated object"};
  }
  object_ = models_.find(t_.model_id);
  if (object_ == nullptr) {
    fail(PlanFailure::kInvalidInput, "unknown model '" + t_.model_id + "'");
  }
  const ObjectInstance* in_post = post_.find(t_.manipulated_instance_id);
  if (in_post == nullptr) {
    fail(PlanFailure::kInvalidInput,
         "not in the post world model of segment " + std::to_string(post_.segment_id));
  }
  if (in_post->model_id != t_.model_id) {
    fail(PlanFailure::kInvalidInput, "the post world model says model '" + in_post->model_id +
                                         "', the transition '" + t_.model_id + "'");
  }
  if (!is_rigid(t_.X_WO_pre, 1e-6) || !is_rigid(t_.X_WO_post, 1e-6)) {
    fail(PlanFailure::kInvalidInput, "X_WO_pre or X_WO_post is not a rigid transform");
  }
  if (t_.path.empty()) {
    fail(PlanFailure::kInvalidInput, "the transition has no path");
  }
  for (std::size_t k = 0; k < t_.path.size(); ++k) {
    if (!is_rigid(t_.path[k].X_WO, 1e-6) || !t_.path[k].motion_W.allFinite()) {
      fail(PlanFailure::kInvalidInput, "path[" + std::to_string(k) + "] is not finite and rigid");
    }
  }
  if (t_.path.front().relation != t_.pre.relation || t_.path.back().relation != t_.post.relation) {
    fail(PlanFailure::kInvalidInput, "the path runs " + letter(t_.path.front().relation) + " ... " +
                                         letter(t_.path.back().relation) +
                                         " but the transition is " + letter(t_.pre.relation) +
                                         "-to-" + letter(t_.post.relation));
  }
  if (!t_.pre_in_scene && t_.pre.relation != Relation::kS) {
    fail(PlanFailure::kInvalidInput,
         "came from the warehouse table, so its pre relation must be "
         "S, not " +
             letter(t_.pre.relation));
  }
  if (t_.post.relation == Relation::kS) {
    fail(PlanFailure::kNoChain,
         "touches nothing after the task (relation S); no task model "
         "ends in free space");
  }
}

std::vector<PlacedModel> Planner::environment(const WorldModel& world, const char* which) const {
  std::vector<PlacedModel> env;
  const auto add = [&](const std::string& id, const std::string& model_id, const Pose& X) {
    const ObjectModel* model = models_.find(model_id);
    if (model == nullptr) {
      fail(PlanFailure::kInvalidInput, std::string("the ") + which + " world's object '" + id +
                                           "' has unknown model '" + model_id + "'");
    }
    env.push_back({id, model, X});
  };
  for (const ObjectInstance& o : world.objects) {
    if (o.instance_id != t_.manipulated_instance_id) {
      add(o.instance_id, o.model_id, o.X_WO);
    }
  }
  // The workcell's tables are known a priori even where a world model leaves them out.
  for (const PlacedObject& fixed : workcell_.fixed_objects) {
    if (world.find(fixed.instance_id) == nullptr &&
        fixed.instance_id != t_.manipulated_instance_id) {
      add(fixed.instance_id, fixed.model_id, fixed.X_WO);
    }
  }
  return env;
}

ContactFace Planner::contact_face(const ContactPair& pair, const std::vector<PlacedModel>& env,
                                  const char* which) const {
  const auto it = std::find_if(env.begin(), env.end(), [&](const PlacedModel& p) {
    return p.instance_id == pair.environment_instance_id;
  });
  if (it == env.end()) {
    fail(PlanFailure::kInvalidInput, std::string("a ") + which + " contact names '" +
                                         pair.environment_instance_id + "', which is not in the " +
                                         which + " world model");
  }
  const int faces = static_cast<int>(it->model->shape.faces.size());
  if (pair.environment_face < 0 || pair.environment_face >= faces) {
    fail(PlanFailure::kInvalidInput, std::string("a ") + which + " contact names face " +
                                         std::to_string(pair.environment_face) + " of '" +
                                         pair.environment_instance_id + "', which has " +
                                         std::to_string(faces) + " faces");
  }
  const int own = static_cast<int>(object_->shape.faces.size());
  if (pair.manipulated_face < 0 || pair.manipulated_face >= own) {
    fail(PlanFailure::kInvalidInput, std::string("a ") + which + " contact names face " +
                                         std::to_string(pair.manipulated_face) + " of model '" +
                                         object_->id + "', which has " + std::to_string(own) +
                                         " faces");
  }
  return {pair.environment_instance_id, pair.environment_face, pair.manipulated_face,
          it->model->shape.face_in_world(pair.environment_face, it->X_WO)};
}

std::vector<ContactFace> Planner::touching(const std::vector<ContactFace>& candidates,
                                           const Pose& X_WO) const {
  std::vector<ContactFace> result;
  for (const ContactFace& c : candidates) {
    const FacePolygon m = object_->shape.face_in_world(c.manipulated_face, X_WO);
    const double area = face_contact_area(m, c.environment_W, tolerances_);
    if (area > 0.0 && area >= tolerances_.min_area_m2) {
      result.push_back(c);
    }
  }
  return result;
}

std::optional<std::vector<std::vector<ContactFace>>> Planner::nested_subsets(
    const std::vector<ContactFace>& lo, const std::vector<ContactFace>& hi,
    std::span<const Relation> relations) const {
  // The contacts hi adds to lo, grouped by direction.
  struct Group {
    Vector3d direction;
    std::vector<ContactFace> contacts;
  };
  std::vector<Group> groups;
  for (const ContactFace& c : hi) {
    if (contains(lo, c)) {
      continue;
    }
    const Vector3d& n = c.environment_W.normal_W;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return g.direction.dot(n) > kSameDirectionCosine;
    });
    if (it == groups.end()) {
      groups.push_back({n, {c}});
    } else {
      it->contacts.push_back(c);
    }
  }
  if (groups.size() > kMaxSubsetGroups) {
    return std::nullopt;
  }
  // Candidate masks: fewest new directions first, then supports first (contacts whose normals
  // point up: an object is set down before it is pushed sideways), then mask order.
  std::vector<std::uint32_t> masks;
  for (std::uint32_t m = 0; m < (1u << groups.size()); ++m) {
    masks.push_back(m);
  }
  const auto support = [&](std::uint32_t m) {
    double z = 0.0;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if ((m >> g) & 1u) {
        z += groups[g].direction.z();
      }
    }
    return z;
  };
  std::stable_sort(masks.begin(), masks.end(), [&](std::uint32_t a, std::uint32_t b) {
    const int pa = std::popcount(a);
    const int pb = std::popcount(b);
    if (pa != pb) {
      return pa < pb;
    }
    return support(a) > support(b) + 1e-12;
  });
  const auto contacts_of = [&](std::uint32_t m) {
    std::vector<ContactFace> set = lo;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if ((m >> g) & 1u) {
        set.insert(set.end(), groups[g].contacts.begin(), groups[g].contacts.end());
      }
    }
    return set;
  };
  const std::uint32_t all = (1u << groups.size()) - 1u;
  std::vector<std::uint32_t> chosen;
  // Depth-first: each subset strictly grows the previous one and stays short of all of hi.
  const auto search = [&](const auto& self, std::size_t j, std::uint32_t previous) -> bool {
    if (j == relations.size()) {
      return true;
    }
    for (std::uint32_t m : masks) {
      if ((m & previous) != previous || m == previous || m == all) {
        continue;
      }
      if (classify_contacts(contacts_of(m)).relation != relations[j]) {
        continue;
      }
      chosen.push_back(m);
      if (self(self, j + 1, m)) {
        return true;
      }
      chosen.pop_back();
    }
    return false;
  };
  if (!search(search, 0, 0u)) {
    return std::nullopt;
  }
  std::vector<std::vector<ContactFace>> subsets;
  for (std::uint32_t m : chosen) {
    subsets.push_back(contacts_of(m));
  }
  return subsets;
}

std::vector<Node> Planner::path_nodes() {
  const auto& path = t_.path;
  const std::size_t n = path.size();
  std::vector<Node> nodes(n);
  for (std::size_t k = 0; k < n; ++k) {
    nodes[k].relation = path[k].relation;
    nodes[k].X_WO = path[k].X_WO;
    Vector3d motion = path[k].motion_W;
    if (motion.norm() < 1e-9 && k + 1 < n) {
      motion = path[k + 1].X_WO.translation() - path[k].X_WO.translation();
    }
    nodes[k].motion_W = motion.norm() > 1e-9 ? Vector3d(motion.normalized()) : Vector3d::Zero();
  }
  nodes.back().X_WO = t_.X_WO_post;
  for (const ContactPair& pair : t_.post.contacts) {
    nodes.back().contacts.push_back(contact_face(pair, env_post_, "post"));
  }
  const Classification post = classify_contacts(nodes.back().contacts);
  if (post.relation != t_.post.relation) {
    fail(PlanFailure::kInvalidInput, "its post contacts form relation " + letter(post.relation) +
                                         ", the transition says " + letter(t_.post.relation));
  }
  for (std::size_t k = n - 1; k-- > 0;) {
    if (k == 0 && t_.pre_in_scene) {
      break;  // the pre relation's own contacts, below
    }
    std::vector<ContactFace> active = touching(nodes[k + 1].contacts, path[k].X_WO);
    if (classify_contacts(active).relation != nodes[k].relation) {
      const Relation wanted[] = {nodes[k].relation};
      auto subsets = nested_subsets({}, nodes[k + 1].contacts, wanted);
      if (nodes[k].relation == Relation::kS) {
        active.clear();
      } else if (subsets) {
        active = subsets->front();
      } else {
        fail(PlanFailure::kInvalidInput,
             "path[" + std::to_string(k) + "] is relation " + letter(nodes[k].relation) +
                 ", which no subset of the contacts of path[" + std::to_string(k + 1) + "] forms");
      }
    }
    nodes[k].contacts = std::move(active);
  }
  if (t_.pre_in_scene) {
    Node pre;
    pre.relation = t_.pre.relation;
    pre.X_WO = t_.X_WO_pre;
    pre.motion_W = nodes.front().motion_W;
    for (const ContactPair& pair : t_.pre.contacts) {
      pre.contacts.push_back(contact_face(pair, env_pre_, "pre"));
    }
    if (const Relation r = classify_contacts(pre.contacts).relation; r != t_.pre.relation) {
      fail(PlanFailure::kInvalidInput, "its pre contacts form relation " + letter(r) +
                                           ", the transition says " + letter(t_.pre.relation));
    }
    if (n == 1) {
      nodes.insert(nodes.begin(), pre);  // [pre, post]: same relation, maybe other contacts
    } else {
      nodes.front() = pre;
    }
  }
  return nodes;
}

void Planner::add_pick(const Node& support, const Vector3d& observed) {
  if (support.relation != Relation::kA) {
    fail(PlanFailure::kNoChain,
         "must be picked up from relation " + letter(support.relation) +
             ", but the only disassembly task model is A-to-S (detach from a support)");
  }
  ChainEntry detach;
  detach.model = &task_model(TaskModelKind::kAToS);
  detach.from = support;
  detach.to.relation = Relation::kS;
  detach.observed_W = observed;
  detach.pre_environment = true;
  detach.entry_X_WO = support.X_WO;
  chain_.push_back(detach);
  add_transport(Node{});
}

void Planner::add_transport(const Node& from) {
  ChainEntry transport;
  transport.model = &task_model(TaskModelKind::kSToS);
  transport.from = from;
  transport.pre_environment = true;
  chain_.push_back(transport);
}

void Planner::add_pair(const Node& from, const Node& to) {
  if (const AbstractTaskModel* arc = find_task_model(from.relation, to.relation);
      arc != nullptr && arc->assembly_arc) {
    chain_.push_back({arc, from, to, from.motion_W, false, std::nullopt});
    return;
  }
  for (const auto& models : find_chains(from.relation, to.relation)) {
    if (models.empty()) {
      continue;
    }
    std::vector<Relation> intermediate;
    for (std::size_t i = 0; i + 1 < models.size(); ++i) {
      intermediate.push_back(task_model(models[i]).to_relation);
    }
    const auto subsets = nested_subsets(from.contacts, to.contacts, intermediate);
    if (!subsets) {
      continue;
    }
    Node previous = from;
    for (std::size_t i = 0; i < models.size(); ++i) {
      Node next = to;
      if (i + 1 < models.size()) {
        next = Node{intermediate[i], (*subsets)[i], std::nullopt, from.motion_W};
      }
      chain_.push_back(
          {&task_model(models[i]), previous, next, from.motion_W, false, std::nullopt});
      previous = next;
    }
    return;
  }
  fail(PlanFailure::kNoChain,
       "no task model achieves " + letter(from.relation) + "-to-" + letter(to.relation) +
           " and no chain of task models in the procedure graph (Fig. 10) leads from " +
           letter(from.relation) + " to " + letter(to.relation) + " through its contacts");
}

void Planner::expand(const std::vector<Node>& nodes) {
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
    const Node& from = nodes[k];
    const Node& to = nodes[k + 1];
    const bool kept = std::all_of(from.contacts.begin(), from.contacts.end(),
                                  [&](const ContactFace& c) { return contains(to.contacts, c); });
    bool moved = false;
    if (from.X_WO && to.X_WO) {
      const PoseError e = pose_error(*from.X_WO, *to.X_WO, object_->symmetries);
      moved = e.translation_m > kMovedTranslationM || e.rotation_rad > kMovedRotationRad;
    }
    if (from.relation == Relation::kS && to.relation == Relation::kS) {
      // Transport through free space (the classifier's [..., S, S, ...]), once after a detach.
      if (chain_.empty() || chain_.back().model->kind != TaskModelKind::kSToS) {
        add_transport(from);
      }
    } else if (to.relation == Relation::kS) {
      add_pick(from, from.motion_W);  // detach (A-to-S) and transport
    } else if (!kept || (from.relation == to.relation && moved)) {
      // Picked up and put down elsewhere (its contacts are not kept, or it moved within one
      // relation, e.g. across the table): detach, transport, assemble from S. How it came down
      // onto the new place was not observed: the demons go by the contacts' geometry.
      add_pick(from, from.motion_W);
      add_pair(Node{}, to);
    } else {
      add_pair(from, to);
    }
  }
}

DemonInput Planner::demon_input(std::size_t j, const std::vector<PlanStep>& steps) const {
  const ChainEntry& entry = chain_[j];
  DemonInput in;
  in.model = entry.model;
  in.params = &params_;
  in.object = object_;
  in.from = classify_contacts(entry.from.contacts);
  in.to = classify_contacts(entry.to.contacts);
  for (const ContactFace& c : entry.to.contacts) {
    (contains(entry.from.contacts, c) ? in.kept_contacts : in.changed_contacts).push_back(c);
  }
  if (entry.model->kind == TaskModelKind::kAToS) {
    in.changed_contacts = entry.from.contacts;  // the contacts it breaks
  }
  in.observed_motion_W = entry.observed_W;
  if (entry.model->kind != TaskModelKind::kAToS) {
    in.goal_X_WO = j + 1 == chain_.size() ? t_.X_WO_post : steps[j + 1].entry_X_WO;
  }
  in.entry_X_WO = entry.entry_X_WO;
  in.transport_height_m = params_.transport_height_m.value_or(workcell_.transport_height_m);
  return in;
}

void Planner::instantiate(std::vector<PlanStep>& steps) const {
  steps.assign(chain_.size(), PlanStep{});
  for (std::size_t j = chain_.size(); j-- > 0;) {
    const AbstractTaskModel& model = *chain_[j].model;
    DemonInput in = demon_input(j, steps);
    if (model.kind == TaskModelKind::kSToS) {
      // It starts at the departure of the detach before it (computed by that model's goal
      // demon: the detach depends on nothing after it), or where the object is in free space.
      if (j > 0 && chain_[j - 1].model->kind == TaskModelKind::kAToS) {
        PlanStep departure;
        const AbstractTaskModel& detach = *chain_[j - 1].model;
        if (std::string error = detach.goal_demon(demon_input(j - 1, steps), departure);
            !error.empty()) {
          fail(PlanFailure::kGeometry, error);
        }
        in.entry_X_WO = departure.goal_X_WO;
      } else if (j == 0 && chain_[j].from.X_WO) {
        in.entry_X_WO = chain_[j].from.X_WO;
      } else {
        fail(PlanFailure::kGeometry, "S-to-S has no start: neither a detach nor a known place");
      }
    }
    PlanStep& step = steps[j];
    step.task_model = model.kind;
    step.macro = model.macro;
    step.from_relation = model.from_relation;
    step.to_relation = model.to_relation;
    for (SlotDemon demon : {model.goal_demon, model.approach_direction_demon, model.approach_demon,
                            model.entry_demon}) {
      if (std::string error = demon(in, step); !error.empty()) {
        fail(PlanFailure::kGeometry, error);
      }
    }
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    steps[i].index = i;
  }
}

void Planner::run(TaskPlan& plan) {
  check_input();
  tolerances_ = {params_.contact_distance_m, params_.contact_angle_rad,
                 params_.contact_min_area_m2};
  env_pre_ = environment(pre_, "pre");
  env_post_ = environment(post_, "post");
  std::vector<Node> nodes = path_nodes();

  const PoseError moved = pose_error(t_.X_WO_pre, t_.X_WO_post, object_->symmetries);
  const bool has_moved =
      moved.translation_m > kMovedTranslationM || moved.rotation_rad > kMovedRotationRad;
  if (!t_.pre_in_scene) {
    // A priori (§IV-D): the object rests on the warehouse table in relation A.
    Node support;
    support.X_WO = t_.X_WO_pre;
    for (const ContactPair& pair :
         find_face_contacts(*object_, t_.X_WO_pre, env_pre_, tolerances_)) {
      support.contacts.push_back(contact_face(pair, env_pre_, "pre"));
    }
    support.relation = classify_contacts(support.contacts).relation;
    if (support.contacts.empty()) {
      fail(PlanFailure::kInvalidInput,
           "touches nothing at its start place, so it cannot be "
           "detached from the warehouse table");
    }
    add_pick(support, nodes.front().motion_W);
  } else if (t_.path.size() == 1 && !has_moved) {
    fail(PlanFailure::kNothingToDo, "did not move (relation " + letter(t_.pre.relation) +
                                        " before and after); there is no task to repeat");
  }
  expand(nodes);
  if (t_.pre_in_scene && !chain_.empty() && chain_.front().model->assembly_arc) {
    chain_.front().entry_X_WO = t_.X_WO_pre;
  }
  if (chain_.empty()) {
    fail(PlanFailure::kNothingToDo, "its relation did not change; there is no task to repeat");
  }

  instantiate(plan.steps);

  // The grasp slot: one grasp for the whole chain, clear of the environment everywhere.
  std::vector<ConvexBody> bodies_pre;
  std::vector<ConvexBody> bodies_post;
  for (const PlacedModel& p : env_pre_) {
    for (ConvexBody& b : convex_bodies(p)) {
      bodies_pre.push_back(std::move(b));
    }
  }
  for (const PlacedModel& p : env_post_) {
    for (ConvexBody& b : convex_bodies(p)) {
      bodies_post.push_back(std::move(b));
    }
  }
  std::vector<const std::vector<ConvexBody>*> environments;
  for (const ChainEntry& entry : chain_) {
    environments.push_back(entry.pre_environment ? &bodies_pre : &bodies_post);
  }
  GraspChoice choice = choose_grasp(*object_, workcell_.gripper, plan.steps, environments, params_);
  plan.rejected_grasps = std::move(choice.rejected);
  if (!choice.grasp) {
    std::string reason = "no collision-free grasp among the " +
                         std::to_string(object_->grasps.size()) + " candidates of model '" +
                         object_->id + "'";
    for (const GraspRejection& r : plan.rejected_grasps) {
      reason += "; " + r.grasp_id + " " + r.reason;
    }
    throw Failed{PlanFailure::kNoGrasp, t_.manipulated_instance_id + ": " + reason};
  }
  plan.grasp = *choice.grasp;
  plan.status = PlanStatus::kOk;
  plan.failure = PlanFailure::kNone;
}

}  // namespace

TaskPlan plan_task(const Transition& transition, const WorldModel& pre_world,
                   const WorldModel& post_world, const ModelLibrary& models,
                   const Workcell& workcell, const PlannerParams& params) {
  TaskPlan plan;
  plan.manipulated_instance_id = transition.manipulated_instance_id;
  plan.model_id = transition.model_id;
  plan.goal_relation = transition.post.relation;
  if (transition.status == relation_classifier::TransitionStatus::kFailed) {
    plan.status = PlanStatus::kFailed;
    plan.failure = PlanFailure::kTransitionFailed;
    plan.reason = "transition failed: " + transition.reason;
    return plan;
  }
  // The classifier's fine localization corrected the recognizer's poses (Transition::world);
  // the environment is planned against where the contacts say the objects are.
  const WorldModel pre = relation_classifier::corrected_world(pre_world, transition);
  const WorldModel post = relation_classifier::corrected_world(post_world, transition);
  try {
    Planner(transition, pre, post, models, workcell, params).run(plan);
  } catch (const Failed& failed) {
    plan.status = PlanStatus::kFailed;
    plan.failure = failed.kind;
    plan.reason = failed.reason;
    plan.grasp = Grasp{};
    if (failed.kind != PlanFailure::kNoGrasp) {
      plan.steps.clear();
    }
  }
  return plan;
}

}  // namespace apo::planner

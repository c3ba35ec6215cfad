#include "scenes.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "apo/planner/geometry.hpp"
#include "apo/planner/planner.hpp"
#include "apo/relation_classifier/relation.hpp"

namespace apo::planner::testing {
namespace {

using relation_classifier::classify;
using relation_classifier::ContactPair;
using relation_classifier::RelationState;

std::vector<PlacedModel> placed(const WorldModel& world, const ModelLibrary& models,
                                const std::string& except) {
  std::vector<PlacedModel> env;
  for (const ObjectInstance& o : world.objects) {
    if (o.instance_id != except) {
      env.push_back({o.instance_id, &models.get(o.model_id), o.X_WO});
    }
  }
  return env;
}

RelationState state_of(const std::vector<ContactPair>& contacts) {
  std::vector<Eigen::Vector3d> normals;
  for (const ContactPair& c : contacts) {
    normals.push_back(c.normal_W);
  }
  const auto classification = classify(normals);
  RelationState s;
  s.relation = classification.relation;
  s.dof = classification.dof;
  s.contacts = contacts;
  s.region = classification.region;
  return s;
}

}  // namespace

std::string source_dir() {
  if (const char* dir = std::getenv("APO_SOURCE_DIR"); dir != nullptr && *dir != '\0') {
    return dir;
  }
  return PLANNER_TEST_SOURCE_DIR;
}

const ModelLibrary& deploy_models() {
  static const ModelLibrary models =
      ModelLibrary::load_directory(std::filesystem::path(source_dir()) / "deploy" / "models");
  return models;
}

const Workcell& paper_workcell() {
  static const Workcell workcell = Workcell::load(
      std::filesystem::path(source_dir()) / "deploy" / "workcells" / "paper.json", deploy_models());
  return workcell;
}

Pose at(double x, double y, double z, double roll, double pitch, double yaw) {
  return make_pose_rpy(Eigen::Vector3d(x, y, z), roll, pitch, yaw);
}

TaskPlan Scene::plan(const PlannerParams& params) const {
  return plan_task(transition, pre, post, models, workcell, params);
}

std::string Scene::path_letters() const {
  std::string letters;
  for (const auto& step : transition.path) {
    letters += relation_classifier::to_letter(step.relation);
  }
  return letters;
}

SceneBuilder::SceneBuilder() : models_(deploy_models()), workcell_(paper_workcell()) {}

SceneBuilder& SceneBuilder::box(const std::string& id, const Eigen::Vector3d& min_W,
                                const Eigen::Vector3d& max_W) {
  const Eigen::Vector3d centre = (min_W + max_W) / 2.0;
  const Eigen::Vector3d half = (max_W - min_W) / 2.0;
  ObjectModel model;
  model.id = "fixture_" + id;
  model.shape = make_box(-half, half);
  model.convex_parts.push_back(make_box_part("box", -half, half));
  model.mass_kg = 1.0;
  models_.add(model, "test fixture " + id);
  fixtures_.push_back({id, model.id, at(centre.x(), centre.y(), centre.z()), 0.0, 1.0, false});
  return *this;
}

SceneBuilder& SceneBuilder::object(const std::string& id, const std::string& model_id,
                                   const Pose& X_WO) {
  fixtures_.push_back({id, model_id, X_WO, 0.0, 1.0, false});
  return *this;
}

Scene SceneBuilder::from_warehouse(const std::string& id, const std::vector<Pose>& path) const {
  const PlacedObject* start = workcell_.find(id);
  if (start == nullptr) {
    throw std::invalid_argument("no start object " + id);
  }
  return make(id, start->model_id, path, true);
}

Scene SceneBuilder::in_scene(const std::string& id, const std::string& model_id,
                             const std::vector<Pose>& path) const {
  return make(id, model_id, path, false);
}

Scene SceneBuilder::make(const std::string& id, const std::string& model_id,
                         const std::vector<Pose>& path, bool from_warehouse) const {
  Scene scene{models_, workcell_, initial_world_model(workcell_, 1), {}, {}};
  for (const ObjectInstance& o : fixtures_) {
    scene.pre.objects.push_back(o);
  }
  auto& t = scene.transition;
  t.manipulated_instance_id = id;
  t.model_id = model_id;
  t.pre_in_scene = !from_warehouse;
  if (from_warehouse) {
    t.X_WO_pre = scene.pre.find(id)->X_WO;
  } else {
    t.X_WO_pre = path.front();
    scene.pre.objects.push_back({id, model_id, t.X_WO_pre, 0.0, 1.0, true});
  }
  scene.post = scene.pre;
  scene.post.phase = WorldPhase::kPost;
  scene.post.manipulated_instance_id = id;
  t.X_WO_post = path.back();
  scene.post.find(id)->X_WO = t.X_WO_post;
  scene.post.find(id)->observed = true;

  const ObjectModel& model = scene.models.get(model_id);
  const std::vector<PlacedModel> env = placed(scene.post, scene.models, id);
  for (std::size_t k = 0; k < path.size(); ++k) {
    relation_classifier::PathStep step;
    step.relation = state_of(find_face_contacts(model, path[k], env)).relation;
    step.X_WO = path[k];
    t.path.push_back(step);
  }
  t.post = state_of(find_face_contacts(model, t.X_WO_post, env));
  if (from_warehouse) {
    t.pre = state_of({});
  } else {
    t.pre = state_of(find_face_contacts(model, t.X_WO_pre, placed(scene.pre, scene.models, id)));
  }
  return scene;
}

}  // namespace apo::planner::testing

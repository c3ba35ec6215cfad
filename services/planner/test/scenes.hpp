#pragma once

// Test scenes for the planner: the paper's workcell and objects plus fixture boxes (walls, plates,
// guides), and transitions built by hand from them: the contacts and relations at each path
// configuration come from face contacts (geometry.hpp) and the relation classifier.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/planner/params.hpp"
#include "apo/planner/plan.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::planner::testing {

// The source tree (for deploy/).
std::string source_dir();

// The shipped models and the paper's workcell.
const ModelLibrary& deploy_models();
const Workcell& paper_workcell();

// A pose with translation (x, y, z) and rotation rotation_from_rpy(roll, pitch, yaw).
Pose at(double x, double y, double z, double roll = 0.0, double pitch = 0.0, double yaw = 0.0);

struct Scene {
  ModelLibrary models;
  Workcell workcell;
  WorldModel pre;
  WorldModel post;
  relation_classifier::Transition transition;

  TaskPlan plan(const PlannerParams& params = {}) const;
  // The relations of transition.path as letters, e.g. "SE".
  std::string path_letters() const;
};

class SceneBuilder {
 public:
  SceneBuilder();

  // A fixed axis-aligned box [min_W, max_W] named `id` (model "fixture_<id>", one convex part).
  SceneBuilder& box(const std::string& id, const Eigen::Vector3d& min_W,
                    const Eigen::Vector3d& max_W);
  // A fixed object of the library at X_WO.
  SceneBuilder& object(const std::string& id, const std::string& model_id, const Pose& X_WO);

  // The workcell start object `id` (castle-1, block-1, stick-1) is fetched from the warehouse
  // table and goes through `path` (configurations in assembly order; the last is the post).
  Scene from_warehouse(const std::string& id, const std::vector<Pose>& path) const;

  // Object `id` of model `model_id` was in the scene at path.front() and goes through `path`.
  Scene in_scene(const std::string& id, const std::string& model_id,
                 const std::vector<Pose>& path) const;

 private:
  Scene make(const std::string& id, const std::string& model_id, const std::vector<Pose>& path,
             bool from_warehouse) const;

  ModelLibrary models_;
  Workcell workcell_;
  std::vector<ObjectInstance> fixtures_;
};

}  // namespace apo::planner::testing

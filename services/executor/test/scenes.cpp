#include "scenes.hpp"

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "apo/planner/planner.hpp"
#include "apo/relation_classifier/identification.hpp"

namespace apo::executor::testing {

std::string source_dir() {
  if (const char* dir = std::getenv("APO_SOURCE_DIR"); dir != nullptr && *dir != '\0') {
    return dir;
  }
  return EXECUTOR_TEST_SOURCE_DIR;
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

std::string Task::path_letters() const {
  std::string letters;
  for (const auto& step : transition.path) {
    letters += relation_classifier::to_letter(step.relation);
  }
  return letters;
}

Task make_task(const WorldModel& pre, const std::string& instance_id, const Pose& X_WO_post,
               std::uint64_t segment, const Workcell& workcell, const ModelLibrary& models) {
  Task task;
  task.pre = pre;
  task.pre.segment_id = segment;
  task.pre.phase = WorldPhase::kPre;
  task.pre.manipulated_instance_id.reset();
  task.post = task.pre;
  task.post.phase = WorldPhase::kPost;
  task.post.manipulated_instance_id = instance_id;
  ObjectInstance* object = task.post.find(instance_id);
  if (object == nullptr) {
    throw std::invalid_argument("no object " + instance_id + " in the pre world");
  }
  object->X_WO = X_WO_post;
  object->observed = true;
  const relation_classifier::ShapeLibrary shapes(models);
  task.transition =
      relation_classifier::identify_transition(&task.pre, task.post, shapes, &workcell);
  task.plan = planner::plan_task(task.transition, task.pre, task.post, models, workcell);
  return task;
}

const std::vector<Task>& paper_tasks() {
  static const std::vector<Task> tasks = [] {
    std::vector<Task> t;
    t.push_back(
        make_task(initial_world_model(paper_workcell()), "castle-1", at(0.0, 0.0, 0.04), 1));
    t.push_back(make_task(t.back().post, "block-1", at(0.02, 0.0, 0.10), 2));
    t.push_back(make_task(t.back().post, "stick-1", at(0.02, 0.0, 0.11), 3));
    return t;
  }();
  return tasks;
}

ObjectInstance add_box(ModelLibrary& models, const std::string& id, const Eigen::Vector3d& min_W,
                       const Eigen::Vector3d& max_W) {
  const Eigen::Vector3d centre = (min_W + max_W) / 2.0;
  const Eigen::Vector3d half = (max_W - min_W) / 2.0;
  ObjectModel model;
  model.id = "fixture_" + id;
  model.shape = make_box(-half, half);
  model.convex_parts.push_back(make_box_part("box", -half, half));
  model.mass_kg = 1.0;
  models.add(model, "test fixture " + id);
  return ObjectInstance{id, model.id, at(centre.x(), centre.y(), centre.z()), 0.0, 1.0, false};
}

std::string describe(const ExecutionReport& r) {
  std::ostringstream out;
  out << to_string(r.verdict) << ": " << r.reason << "\n";
  for (const StepReport& s : r.steps) {
    out << "  step " << s.index << " " << to_string(s.status) << " " << s.duration_s << " s "
        << s.reason << "\n";
    for (const ContactEvent& e : s.contacts) {
      out << "    " << e.time_s << " s " << (e.began ? "+" : "-") << e.other_instance_id << " ("
          << e.normal_W.transpose() << ")\n";
    }
  }
  out << "  final error " << r.error.translation_m << " m, " << r.error.rotation_rad << " rad\n";
  return out.str();
}

}  // namespace apo::executor::testing

#include "apo/common/world_model.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

#include "apo/common/params.hpp"

namespace apo {
namespace {

std::string number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) {
    out += (out.empty() ? "" : ", ") + item;
  }
  return out;
}

}  // namespace

std::string_view to_string(WorldPhase phase) { return phase == WorldPhase::kPre ? "pre" : "post"; }

std::optional<WorldPhase> parse_world_phase(std::string_view name) {
  if (name == "pre") {
    return WorldPhase::kPre;
  }
  if (name == "post") {
    return WorldPhase::kPost;
  }
  return std::nullopt;
}

const ObjectInstance* WorldModel::find(std::string_view instance_id) const {
  const auto it = std::find_if(objects.begin(), objects.end(), [&](const ObjectInstance& o) {
    return o.instance_id == instance_id;
  });
  return it == objects.end() ? nullptr : &*it;
}

ObjectInstance* WorldModel::find(std::string_view instance_id) {
  return const_cast<ObjectInstance*>(std::as_const(*this).find(instance_id));
}

const ObjectInstance* WorldModel::manipulated() const {
  return manipulated_instance_id ? find(*manipulated_instance_id) : nullptr;
}

std::vector<std::string> WorldModel::validate(const ModelLibrary& models) const {
  std::vector<std::string> problems;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const ObjectInstance& o = objects[i];
    const std::string label = "objects[" + std::to_string(i) + "] '" + o.instance_id + "'";
    if (o.instance_id.empty()) {
      problems.push_back(label + ": the instance id is empty");
    } else if (!ids.insert(o.instance_id).second) {
      problems.push_back(label + ": duplicate instance id");
    }
    if (!models.contains(o.model_id)) {
      problems.push_back(label + ": unknown model '" + o.model_id +
                         "' (known: " + join(models.ids()) + ")");
    }
    if (!is_finite(o.X_WO)) {
      problems.push_back(label + ": the pose is not finite");
    } else if (!is_rigid(o.X_WO, 1e-6)) {
      problems.push_back(label + ": the pose is not a rigid transform");
    }
    if (!std::isfinite(o.fit_rms_m) || o.fit_rms_m < 0.0) {
      problems.push_back(label + ": fit_rms_m must be >= 0, got " + number(o.fit_rms_m));
    }
    if (!(o.fit_inlier_ratio >= 0.0 && o.fit_inlier_ratio <= 1.0)) {
      problems.push_back(label + ": fit_inlier_ratio must be in [0, 1], got " +
                         number(o.fit_inlier_ratio));
    }
  }
  if (manipulated_instance_id && find(*manipulated_instance_id) == nullptr) {
    problems.push_back("manipulated: '" + *manipulated_instance_id + "' is not among the objects");
  }
  return problems;
}

nlohmann::json world_model_to_json(const WorldModel& world) {
  nlohmann::json j;
  j["segment_id"] = world.segment_id;
  j["phase"] = std::string(to_string(world.phase));
  if (world.manipulated_instance_id) {
    j["manipulated"] = *world.manipulated_instance_id;
  }
  j["objects"] = nlohmann::json::array();
  for (const ObjectInstance& o : world.objects) {
    j["objects"].push_back({{"instance_id", o.instance_id},
                            {"model_id", o.model_id},
                            {"pose", pose_to_json(o.X_WO)},
                            {"fit_rms_m", o.fit_rms_m},
                            {"fit_inlier_ratio", o.fit_inlier_ratio},
                            {"observed", o.observed}});
  }
  return j;
}

WorldModel world_model_from_json(const nlohmann::json& j, const std::string& source) {
  ParamReader r(j, source);
  WorldModel world;
  r.read("segment_id", world.segment_id);
  std::string phase;
  r.require("phase", phase);
  const auto parsed_phase = parse_world_phase(phase);
  if (!parsed_phase) {
    r.fail("phase", "expected \"pre\" or \"post\", got \"" + phase + "\"");
  }
  world.phase = *parsed_phase;
  if (const nlohmann::json* manipulated = r.raw("manipulated");
      manipulated != nullptr && !manipulated->is_null()) {
    std::string id;
    r.read("manipulated", id);
    world.manipulated_instance_id = id;
  }
  for (ParamReader& o : r.require_array("objects")) {
    ObjectInstance instance;
    o.require("instance_id", instance.instance_id);
    o.require("model_id", instance.model_id);
    ParamReader pose = o.require_object("pose");
    instance.X_WO = read_pose(pose);
    o.read("fit_rms_m", instance.fit_rms_m);
    o.read("fit_inlier_ratio", instance.fit_inlier_ratio);
    o.read("observed", instance.observed);
    world.objects.push_back(std::move(instance));
  }
  r.finish();
  return world;
}

WorldModel initial_world_model(const Workcell& workcell, std::uint64_t segment_id) {
  WorldModel world;
  world.segment_id = segment_id;
  world.phase = WorldPhase::kPre;
  for (const auto* list : {&workcell.fixed_objects, &workcell.start_objects}) {
    for (const PlacedObject& placed : *list) {
      world.objects.push_back({placed.instance_id, placed.model_id, placed.X_WO, 0.0, 1.0, false});
    }
  }
  return world;
}

}  // namespace apo

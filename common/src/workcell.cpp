#include "apo/common/workcell.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "apo/common/params.hpp"

namespace apo {
namespace {

// Faces closer than this [m] count as touching, not interpenetrating; also how exactly a start
// object must sit on its support.
constexpr double kContactTolerance = 1e-4;

std::string number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

std::string join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (const auto& item : items) {
    out += (out.empty() ? "" : std::string(separator)) + item;
  }
  return out;
}

PlacedObject read_placed_object(ParamReader& r, bool start_object) {
  PlacedObject object;
  r.require("instance_id", object.instance_id);
  r.require("model_id", object.model_id);
  ParamReader pose = r.require_object("pose");
  object.X_WO = read_pose(pose);
  if (start_object) {
    r.require("rests_on", object.rests_on);
  }
  return object;
}

Sensor read_sensor(ParamReader r) {
  Sensor sensor;
  ParamReader intrinsics = r.require_object("intrinsics");
  intrinsics.require("width", sensor.intrinsics.width);
  intrinsics.require("height", sensor.intrinsics.height);
  intrinsics.require("fx", sensor.intrinsics.fx);
  intrinsics.require("fy", sensor.intrinsics.fy);
  intrinsics.require("cx", sensor.intrinsics.cx);
  intrinsics.require("cy", sensor.intrinsics.cy);
  ParamReader pose = r.require_object("pose");
  sensor.X_WS = read_pose(pose);
  r.read("min_range_m", sensor.min_range_m);
  r.read("max_range_m", sensor.max_range_m);
  return sensor;
}

void validate_sensor(const Sensor& sensor, const std::string& key,
                     std::vector<std::string>& problems) {
  const CameraIntrinsics& k = sensor.intrinsics;
  if (k.width <= 0 || k.height <= 0) {
    problems.push_back(key + ": the image size must be positive");
  }
  if (!(k.fx > 0.0) || !(k.fy > 0.0)) {
    problems.push_back(key + ": fx and fy must be positive");
  }
  if (!(k.cx >= 0.0 && k.cx <= k.width) || !(k.cy >= 0.0 && k.cy <= k.height)) {
    problems.push_back(key + ": the principal point (cx, cy) must lie in the image");
  }
  if (!is_rigid(sensor.X_WS)) {
    problems.push_back(key + ": the pose X_WS is not a rigid transform");
  }
  if (!(sensor.min_range_m > 0.0 && sensor.min_range_m < sensor.max_range_m) ||
      !std::isfinite(sensor.max_range_m)) {
    problems.push_back(key + ": need 0 < min_range_m < max_range_m");
  }
}

}  // namespace

std::optional<Eigen::Vector2d> project_to_image(const Sensor& sensor, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_S = sensor.X_WS.inverse() * p_W;
  if (!(p_S.z() > 0.0)) {
    return std::nullopt;
  }
  const CameraIntrinsics& k = sensor.intrinsics;
  const Eigen::Vector2d uv(k.fx * p_S.x() / p_S.z() + k.cx, k.fy * p_S.y() / p_S.z() + k.cy);
  // Pixel centres are at integer coordinates; the image covers [-0.5, size - 0.5).
  if (uv.x() < -0.5 || uv.x() >= k.width - 0.5 || uv.y() < -0.5 || uv.y() >= k.height - 0.5) {
    return std::nullopt;
  }
  return uv;
}

Workcell Workcell::from_json(const nlohmann::json& j, const std::string& source,
                             const ModelLibrary& models) {
  ParamReader r(j, source);
  Workcell cell;
  r.require("name", cell.name);
  r.read("description", cell.description);
  r.require("work_table", cell.work_table_instance_id);
  r.require("warehouse_table", cell.warehouse_instance_id);
  r.require("transport_height_m", cell.transport_height_m);
  for (ParamReader& o : r.require_array("fixed_objects")) {
    cell.fixed_objects.push_back(read_placed_object(o, false));
  }
  for (ParamReader& o : r.require_array("start_objects")) {
    cell.start_objects.push_back(read_placed_object(o, true));
  }
  cell.camera = read_sensor(r.require_object("camera"));
  cell.range_sensor = read_sensor(r.require_object("range_sensor"));
  ParamReader gripper = r.require_object("gripper");
  gripper.require("finger_size_m", cell.gripper.finger_size_m);
  gripper.require("palm_size_m", cell.gripper.palm_size_m);
  gripper.require("max_opening_m", cell.gripper.max_opening_m);
  r.finish();
  const std::vector<std::string> problems = cell.validate(models);
  if (!problems.empty()) {
    throw ParamError(source + ": " + join(problems, "; "));
  }
  return cell;
}

Workcell Workcell::load(const std::filesystem::path& file, const ModelLibrary& models) {
  return from_json(load_json_file(file), file.string(), models);
}

const PlacedObject* Workcell::find(std::string_view instance_id) const {
  for (const auto* list : {&fixed_objects, &start_objects}) {
    for (const PlacedObject& object : *list) {
      if (object.instance_id == instance_id) {
        return &object;
      }
    }
  }
  return nullptr;
}

std::vector<std::string> Workcell::validate(const ModelLibrary& models) const {
  std::vector<std::string> problems;
  struct Placed {
    const PlacedObject* object;
    std::string label;
    const ObjectModel* model;
  };
  std::vector<Placed> placed;
  std::set<std::string> ids;
  const auto collect = [&](const std::vector<PlacedObject>& list, const std::string& key) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      const PlacedObject& object = list[i];
      const std::string label = key + "[" + std::to_string(i) + "] '" + object.instance_id + "'";
      if (object.instance_id.empty()) {
        problems.push_back(label + ": the instance id is empty");
      } else if (!ids.insert(object.instance_id).second) {
        problems.push_back(label + ": another object has the same instance id");
      }
      const ObjectModel* model = models.find(object.model_id);
      if (model == nullptr) {
        problems.push_back(label + ": unknown model '" + object.model_id +
                           "' (known: " + join(models.ids(), ", ") + ")");
      }
      if (!is_rigid(object.X_WO)) {
        problems.push_back(label + ": the pose is not a rigid transform");
        model = nullptr;  // no geometry checks with a broken pose
      }
      placed.push_back({&object, label, model});
    }
  };
  collect(fixed_objects, "fixed_objects");
  collect(start_objects, "start_objects");

  if (!std::isfinite(transport_height_m) || transport_height_m <= 0.0) {
    problems.push_back("transport_height_m must be positive, got " + number(transport_height_m));
  }
  const auto is_fixed = [&](const std::string& id) {
    return std::any_of(fixed_objects.begin(), fixed_objects.end(),
                       [&](const PlacedObject& o) { return o.instance_id == id; });
  };
  if (!is_fixed(work_table_instance_id)) {
    problems.push_back("work_table: '" + work_table_instance_id + "' is not a fixed object");
  }
  if (!is_fixed(warehouse_instance_id)) {
    problems.push_back("warehouse_table: '" + warehouse_instance_id + "' is not a fixed object");
  }

  // Geometry, for the objects whose model and pose are fine.
  std::vector<Eigen::AlignedBox3d> boxes(placed.size());
  for (std::size_t i = 0; i < placed.size(); ++i) {
    if (placed[i].model != nullptr) {
      boxes[i] = placed[i].model->shape.bounds_in_world(placed[i].object->X_WO);
      if (boxes[i].max().z() >= transport_height_m) {
        problems.push_back(placed[i].label + ": its top (z = " + number(boxes[i].max().z()) +
                           " m) is not below transport_height_m (" + number(transport_height_m) +
                           " m)");
      }
    }
  }
  for (std::size_t i = 0; i < placed.size(); ++i) {
    for (std::size_t j = i + 1; j < placed.size(); ++j) {
      if (placed[i].model == nullptr || placed[j].model == nullptr) {
        continue;
      }
      const Eigen::Vector3d overlap =
          boxes[i].max().cwiseMin(boxes[j].max()) - boxes[i].min().cwiseMax(boxes[j].min());
      if ((overlap.array() > kContactTolerance).all()) {
        problems.push_back(placed[i].label + " and " + placed[j].label +
                           " interpenetrate: their bounding boxes overlap by (" +
                           number(overlap.x()) + ", " + number(overlap.y()) + ", " +
                           number(overlap.z()) + ") m");
      }
    }
  }
  for (std::size_t i = fixed_objects.size(); i < placed.size(); ++i) {
    const PlacedObject& object = *placed[i].object;
    const auto support = std::find_if(placed.begin(), placed.end(), [&](const Placed& p) {
      return p.object->instance_id == object.rests_on;
    });
    if (object.rests_on == object.instance_id || support == placed.end()) {
      problems.push_back(placed[i].label + ": rests_on '" + object.rests_on +
                         "' is not another object of the workcell");
      continue;
    }
    if (placed[i].model == nullptr || support->model == nullptr) {
      continue;
    }
    const Eigen::AlignedBox3d& box = boxes[i];
    const Eigen::AlignedBox3d& support_box = boxes[support - placed.begin()];
    const double gap = box.min().z() - support_box.max().z();
    const Eigen::Vector3d center = box.center();
    if (std::abs(gap) > kContactTolerance) {
      problems.push_back(placed[i].label + ": does not rest on '" + object.rests_on +
                         "': its bottom is " + number(gap) + " m above the support's top");
    } else if (center.x() < support_box.min().x() || center.x() > support_box.max().x() ||
               center.y() < support_box.min().y() || center.y() > support_box.max().y()) {
      problems.push_back(placed[i].label + ": its centre is not above '" + object.rests_on + "'");
    }
    const auto& grasps = placed[i].model->grasps;
    if (std::none_of(grasps.begin(), grasps.end(),
                     [&](const Grasp& g) { return g.opening_m <= gripper.max_opening_m; })) {
      problems.push_back(placed[i].label + ": no grasp of model '" + object.model_id +
                         "' opens at most the gripper's max_opening_m (" +
                         number(gripper.max_opening_m) + " m)");
    }
  }

  validate_sensor(camera, "camera", problems);
  validate_sensor(range_sensor, "range_sensor", problems);
  if (!(gripper.finger_size_m.array() > 0.0).all() || !gripper.finger_size_m.allFinite() ||
      !(gripper.palm_size_m.array() > 0.0).all() || !gripper.palm_size_m.allFinite()) {
    problems.push_back("gripper: finger_size_m and palm_size_m must be positive");
  }
  if (!std::isfinite(gripper.max_opening_m) || gripper.max_opening_m <= 0.0) {
    problems.push_back("gripper: max_opening_m must be positive");
  } else if (gripper.palm_size_m.y() < gripper.max_opening_m + 2.0 * gripper.finger_size_m.y()) {
    problems.push_back("gripper: the palm (y " + number(gripper.palm_size_m.y()) +
                       " m) must span the fully open fingers (" +
                       number(gripper.max_opening_m + 2.0 * gripper.finger_size_m.y()) + " m)");
  }
  return problems;
}

}  // namespace apo

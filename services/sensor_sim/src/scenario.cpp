#include "apo/sensor_sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include "apo/sensor_sim/scene.hpp"

namespace apo::sensor_sim {
namespace {

std::string fmt(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

std::filesystem::path resolve(const std::filesystem::path& base, const std::string& text) {
  const std::filesystem::path p(text);
  return (p.is_absolute() ? p : base / p).lexically_normal();
}

// Unique unit directions (up to sign) of `vectors`.
void add_direction(std::vector<Eigen::Vector3d>& directions, const Eigen::Vector3d& v) {
  if (v.norm() < 1e-9) {
    return;
  }
  const Eigen::Vector3d d = v.normalized();
  for (const Eigen::Vector3d& e : directions) {
    if (std::abs(std::abs(e.dot(d)) - 1.0) < 1e-9) {
      return;
    }
  }
  directions.push_back(d);
}

struct WorldPiece {
  std::vector<Eigen::Vector3d> vertices_W;
  std::vector<Eigen::Vector3d> face_axes;  // unique face normal directions
  std::vector<Eigen::Vector3d> edge_axes;  // unique edge directions (crosses of face normals)
};

std::vector<WorldPiece> world_pieces(const ObjectModel& model, const Pose& X_WO) {
  const RenderShape shape = make_render_shape(model);
  std::vector<WorldPiece> pieces;
  for (const ConvexPiece& piece : shape.pieces) {
    WorldPiece w;
    for (const Eigen::Vector3d& p : piece.vertices_O) {
      w.vertices_W.push_back(X_WO * p);
    }
    for (const Eigen::Vector3d& n : piece.normals_O) {
      add_direction(w.face_axes, X_WO.linear() * n);
    }
    for (std::size_t i = 0; i < w.face_axes.size(); ++i) {
      for (std::size_t j = i + 1; j < w.face_axes.size(); ++j) {
        add_direction(w.edge_axes, w.face_axes[i].cross(w.face_axes[j]));
      }
    }
    pieces.push_back(std::move(w));
  }
  return pieces;
}

// The smallest overlap of the two convex pieces' projections over the separating axes: positive
// if they interpenetrate (by that depth), otherwise minus the widest gap.
double piece_overlap(const WorldPiece& a, const WorldPiece& b) {
  double smallest = std::numeric_limits<double>::infinity();
  const auto test = [&](const Eigen::Vector3d& axis) {
    double a_min = std::numeric_limits<double>::infinity();
    double a_max = -a_min;
    double b_min = a_min;
    double b_max = -a_min;
    for (const Eigen::Vector3d& p : a.vertices_W) {
      const double s = axis.dot(p);
      a_min = std::min(a_min, s);
      a_max = std::max(a_max, s);
    }
    for (const Eigen::Vector3d& p : b.vertices_W) {
      const double s = axis.dot(p);
      b_min = std::min(b_min, s);
      b_max = std::max(b_max, s);
    }
    smallest = std::min(smallest, std::min(a_max - b_min, b_max - a_min));
  };
  for (const Eigen::Vector3d& n : a.face_axes) {
    test(n);
  }
  for (const Eigen::Vector3d& n : b.face_axes) {
    test(n);
  }
  for (const Eigen::Vector3d& ea : a.edge_axes) {
    for (const Eigen::Vector3d& eb : b.edge_axes) {
      const Eigen::Vector3d axis = ea.cross(eb);
      if (axis.norm() > 1e-9) {
        test(axis.normalized());
      }
    }
  }
  return smallest;
}

void read_timing(ParamReader& r, TaskTiming& t) {
  for (const auto& [key, value, allow_zero] :
       {std::tuple<std::string_view, double*, bool>{"pause_s", &t.pause_s, true},
        {"reach_s", &t.reach_s, false},
        {"carry_s", &t.carry_s, false},
        {"place_s", &t.place_s, false},
        {"leave_s", &t.leave_s, false}}) {
    if (r.read(key, *value) && !(*value > 0.0 || (allow_zero && *value == 0.0))) {
      r.fail(key, allow_zero ? "must not be negative" : "must be positive");
    }
  }
}

std::string known_movables(const Workcell& workcell) {
  std::string s;
  for (const PlacedObject& o : workcell.start_objects) {
    s += (s.empty() ? "" : ", ") + o.instance_id;
  }
  return s;
}

}  // namespace

void read_arm_params(ParamReader& r, ArmParams& arm) {
  r.read("shoulder_m", arm.shoulder_m);
  r.read("rest_m", arm.rest_m);
  for (const auto& [key, value] :
       {std::pair<std::string_view, double*>{"upper_arm_m", &arm.upper_arm_m},
        {"forearm_m", &arm.forearm_m},
        {"hand_m", &arm.hand_m},
        {"upper_arm_radius_m", &arm.upper_arm_radius_m},
        {"forearm_radius_m", &arm.forearm_radius_m},
        {"hand_radius_m", &arm.hand_radius_m}}) {
    if (r.read(key, *value) && !(*value > 0.0)) {
      r.fail(key, "must be positive");
    }
  }
  for (const auto& [key, value] :
       {std::pair<std::string_view, double*>{"sleeve_albedo", &arm.sleeve_albedo},
        {"skin_albedo", &arm.skin_albedo}}) {
    if (r.read(key, *value) && !(*value >= 0.0 && *value <= 1.0)) {
      r.fail(key, "must be in [0, 1]");
    }
  }
  if (r.read("tremor_m", arm.tremor_m) && !(arm.tremor_m >= 0.0)) {
    r.fail("tremor_m", "must not be negative");
  }
}

double overlap_depth(const ObjectModel& a, const Pose& X_WA, const ObjectModel& b,
                     const Pose& X_WB) {
  const std::vector<WorldPiece> pa = world_pieces(a, X_WA);
  const std::vector<WorldPiece> pb = world_pieces(b, X_WB);
  double deepest = -std::numeric_limits<double>::infinity();
  for (const WorldPiece& x : pa) {
    for (const WorldPiece& y : pb) {
      deepest = std::max(deepest, piece_overlap(x, y));
    }
  }
  return deepest;
}

Scenario scenario_from_json(const nlohmann::json& json, const std::string& source,
                            const std::filesystem::path& base_directory,
                            const PlacementTolerances& tolerances) {
  ParamReader r(json, source);
  Scenario s;
  r.require("name", s.name);
  if (s.name.empty()) {
    r.fail("name", "must not be empty");
  }
  r.read("description", s.description);

  std::string workcell_text;
  r.require("workcell", workcell_text);
  s.workcell_file = resolve(base_directory, workcell_text);
  std::string models_text;
  s.model_directory = r.read("models", models_text)
                          ? resolve(base_directory, models_text)
                          : (s.workcell_file.parent_path() / ".." / "models").lexically_normal();
  try {
    s.models = ModelLibrary::load_directory(s.model_directory);
  } catch (const ParamError& e) {
    r.fail("models", e.what());
  }
  try {
    s.workcell = Workcell::load(s.workcell_file, s.models);
  } catch (const ParamError& e) {
    r.fail("workcell", e.what());
  }

  ParamReader arm = r.object("arm");
  read_arm_params(arm, s.arm);
  if (r.read("end_s", s.end_s) && !(s.end_s >= 0.0)) {
    r.fail("end_s", "must not be negative");
  }
  TaskTiming default_timing;
  ParamReader timing = r.object("timing");
  read_timing(timing, default_timing);

  // Where every object is as the tasks are applied, for the placement checks.
  std::map<std::string, std::pair<const ObjectModel*, Pose>, std::less<>> placed;
  for (const PlacedObject& o : s.workcell.fixed_objects) {
    placed[o.instance_id] = {&s.models.get(o.model_id), o.X_WO};
  }
  for (const PlacedObject& o : s.workcell.start_objects) {
    placed[o.instance_id] = {&s.models.get(o.model_id), o.X_WO};
  }

  std::vector<ParamReader> tasks = r.require_array("tasks");
  if (tasks.empty()) {
    r.fail("tasks", "must list at least one task");
  }
  for (ParamReader& t : tasks) {
    ScenarioTask task;
    task.timing = default_timing;
    t.require("object", task.instance_id);
    const bool movable =
        std::any_of(s.workcell.start_objects.begin(), s.workcell.start_objects.end(),
                    [&](const PlacedObject& o) { return o.instance_id == task.instance_id; });
    if (!movable) {
      const bool fixed =
          std::any_of(s.workcell.fixed_objects.begin(), s.workcell.fixed_objects.end(),
                      [&](const PlacedObject& o) { return o.instance_id == task.instance_id; });
      t.fail("object", fixed ? "'" + task.instance_id + "' is a fixed object and cannot be moved"
                             : "unknown instance '" + task.instance_id +
                                   "' (movable: " + known_movables(s.workcell) + ")");
    }
    ParamReader goal = t.require_object("goal");
    task.X_WO_goal = read_pose(goal);
    t.read("approach_m", task.approach_m);
    t.read("via_m", task.via_m);
    const ObjectModel& model = *placed.at(task.instance_id).first;
    if (t.read("grasp", task.grasp_id)) {
      if (model.find_grasp(task.grasp_id) == nullptr) {
        t.fail("grasp", "model '" + model.id + "' has no grasp '" + task.grasp_id + "'");
      }
    } else if (model.grasps.empty()) {
      t.fail("object", "model '" + model.id + "' has no grasps");
    } else {
      task.grasp_id = model.grasps.front().id;
    }
    ParamReader task_timing = t.object("timing");
    read_timing(task_timing, task.timing);
    if (t.read("expected_path", task.expected_path) &&
        (task.expected_path.empty() ||
         task.expected_path.find_first_not_of("SABCDEFGHI") != std::string::npos)) {
      t.fail("expected_path", "must be relation letters (S A B C D E F G H I), e.g. \"SAC\"");
    }

    // The goal must neither be inside another object nor float.
    double nearest = -std::numeric_limits<double>::infinity();
    for (const auto& [id, other] : placed) {
      if (id == task.instance_id) {
        continue;
      }
      const double depth = overlap_depth(model, task.X_WO_goal, *other.first, other.second);
      if (depth > tolerances.penetration_m) {
        t.fail("goal", "'" + task.instance_id + "' at its goal is inside '" + id + "' (overlap " +
                           fmt(depth) + " m)");
      }
      nearest = std::max(nearest, depth);
    }
    if (nearest < -tolerances.contact_m) {
      t.fail("goal", "'" + task.instance_id + "' at its goal touches no other object (" +
                         fmt(-nearest) + " m from the nearest): nothing supports it");
    }
    placed[task.instance_id].second = task.X_WO_goal;
    s.tasks.push_back(std::move(task));
  }
  int loop_from_task = 1;
  if (r.read("loop_from_task", loop_from_task)) {
    if (loop_from_task < 1 || static_cast<std::size_t>(loop_from_task) > s.tasks.size()) {
      r.fail("loop_from_task", "must be a task number from 1 to " + std::to_string(s.tasks.size()));
    }
    s.loop_first_task = static_cast<std::size_t>(loop_from_task - 1);
    if (const auto problem = first_not_returning(s)) {
      r.fail("loop_from_task", "the loop is not cyclic: " + *problem);
    }
  }
  r.finish();
  return s;
}

std::optional<std::string> first_not_returning(const Scenario& s, const LoopTolerance& tolerance) {
  // The movable objects' poses as the tasks move them: at the loop's start and at the end.
  std::vector<Pose> at_loop;
  std::vector<Pose> at_end;
  for (const PlacedObject& o : s.workcell.start_objects) {
    at_end.push_back(o.X_WO);
  }
  for (std::size_t i = 0; i <= s.tasks.size(); ++i) {
    if (i == s.loop_first_task) {
      at_loop = at_end;
    }
    if (i == s.tasks.size()) {
      break;
    }
    for (std::size_t j = 0; j < s.workcell.start_objects.size(); ++j) {
      if (s.workcell.start_objects[j].instance_id == s.tasks[i].instance_id) {
        at_end[j] = s.tasks[i].X_WO_goal;
      }
    }
  }
  for (std::size_t j = 0; j < at_end.size(); ++j) {
    const PoseError e = pose_error(at_end[j], at_loop[j]);
    if (e.translation_m > tolerance.position_m || e.rotation_rad > tolerance.orientation_rad) {
      return "'" + s.workcell.start_objects[j].instance_id +
             "' does not return to its pose before task " + std::to_string(s.loop_first_task + 1) +
             " (it ends " + fmt(e.translation_m) + " m, " + fmt(e.rotation_rad) + " rad from it)";
    }
  }
  return std::nullopt;
}

Scenario load_scenario(const std::filesystem::path& file, const PlacementTolerances& tolerances) {
  return scenario_from_json(load_json_file(file), file.string(),
                            std::filesystem::absolute(file).parent_path(), tolerances);
}

std::filesystem::path default_scenario_directory() {
  return std::filesystem::path(APO_SENSOR_SIM_DEPLOY_DIR) / "scenarios";
}

}  // namespace apo::sensor_sim

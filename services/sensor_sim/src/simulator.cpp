#include "apo/sensor_sim/simulator.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <utility>

#include "apo/sensor_sim/arm.hpp"

namespace apo::sensor_sim {
namespace {

// The hand backs off this far along its approach direction before going to or after leaving the
// object [m].
constexpr double kHandBackOffM = 0.06;

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

// Smooth start and stop (zero velocity at both ends).
double ease_in_out(double x) {
  x = clamp01(x);
  return x * x * (3.0 - 2.0 * x);
}

// Starts at rest, ends with unit (normalized) velocity: s(0) = 0, s(1) = 1, s'(0) = 0, s'(1) = 1.
double ease_in(double x) {
  x = clamp01(x);
  return x * x * (2.0 - x);
}

// Starts with unit velocity, ends at rest.
double ease_out(double x) { return 1.0 - ease_in(1.0 - x); }

// A point moving along `points` in total time 1: time split by segment length, the first segment
// eased in and the last eased out (one segment: smooth start and stop), constant speed between.
Eigen::Vector3d along_polyline(const std::vector<Eigen::Vector3d>& points, double tau) {
  if (points.size() == 1) {
    return points.front();
  }
  std::vector<double> lengths;
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    lengths.push_back((points[i + 1] - points[i]).norm());
    total += lengths.back();
  }
  if (total <= 0.0) {
    return points.front();
  }
  tau = clamp01(tau);
  double start = 0.0;
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    const double span = lengths[i] / total;
    if (tau <= start + span || i + 1 == lengths.size()) {
      const double local = span > 0.0 ? clamp01((tau - start) / span) : 1.0;
      double s = local;
      if (lengths.size() == 1) {
        s = ease_in_out(local);
      } else if (i == 0) {
        s = ease_in(local);
      } else if (i + 1 == lengths.size()) {
        s = ease_out(local);
      }
      return points[i] + s * (points[i + 1] - points[i]);
    }
    start += span;
  }
  return points.back();
}

// Drops points that repeat the previous one.
std::vector<Eigen::Vector3d> without_repeats(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& p : points) {
    if (out.empty() || (p - out.back()).norm() > 1e-9) {
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace

Playback make_playback(const Scenario& scenario, double frame_rate_hz, int passes) {
  if (!(frame_rate_hz > 0.0) || !std::isfinite(frame_rate_hz)) {
    throw std::invalid_argument("frame rate must be positive");
  }
  if (passes < 1) {
    throw std::invalid_argument("the number of passes must be at least 1");
  }
  if (passes > 1) {
    if (const auto problem = first_not_returning(scenario)) {
      throw std::invalid_argument("scenario '" + scenario.name + "' cannot repeat: " + *problem);
    }
  }
  Playback p;
  p.passes = passes;
  p.scenario_tasks = scenario.tasks.size();
  p.loop_first_task = std::min(scenario.loop_first_task, scenario.tasks.size());
  double t = 0.0;
  for (std::size_t i = 0; i < scenario.tasks.size(); ++i) {
    if (i == p.loop_first_task) {
      p.loop_start_s = t;
    }
    t += scenario.tasks[i].timing.pause_s + scenario.tasks[i].timing.active_s();
  }
  // Whole frames, so that every pass sees the same frames of its tasks.
  p.period_frames =
      static_cast<std::uint64_t>(std::ceil((t - p.loop_start_s) * frame_rate_hz - 1e-9));
  p.period_s = static_cast<double>(p.period_frames) / frame_rate_hz;
  p.duration_s = t + (passes - 1) * p.period_s + scenario.end_s;
  return p;
}

int Playback::pass_at(double t_s) const {
  if (passes == 1 || !(period_s > 0.0) || t_s < loop_start_s + period_s) {
    return 0;
  }
  const double pass = std::floor((t_s - loop_start_s) / period_s);
  return pass >= passes - 1 ? passes - 1 : static_cast<int>(pass);
}

std::uint64_t Playback::segment_id(int pass, std::size_t task) const {
  return task + 1 + static_cast<std::uint64_t>(pass) * loop_tasks();
}

nlohmann::json ground_truth_to_json(const GroundTruth& truth) {
  nlohmann::json tasks = nlohmann::json::array();
  for (const TaskTruth& t : truth.tasks) {
    tasks.push_back({{"segment_id", t.segment_id},
                     {"pass", t.pass},
                     {"instance_id", t.instance_id},
                     {"model_id", t.model_id},
                     {"X_WO_pre", pose_to_json(t.X_WO_pre)},
                     {"X_WO_post", pose_to_json(t.X_WO_post)},
                     {"start_s", t.times.start_s},
                     {"reach_end_s", t.times.reach_end_s},
                     {"carry_end_s", t.times.carry_end_s},
                     {"place_end_s", t.times.place_end_s},
                     {"end_s", t.times.end_s},
                     {"visible", t.visible},
                     {"first_frame", t.first_frame},
                     {"last_frame", t.last_frame},
                     {"expected_path", t.expected_path}});
  }
  return {{"scenario", truth.scenario},
          {"frame_rate_hz", truth.frame_rate_hz},
          {"frame_count", truth.frame_count},
          {"duration_s", truth.duration_s},
          {"passes", truth.passes},
          {"loop_from_task", truth.loop_first_task + 1},
          {"tasks", tasks},
          {"initial_world", world_model_to_json(truth.initial_world)},
          {"final_world", world_model_to_json(truth.final_world)}};
}

void write_ground_truth(const GroundTruth& truth, const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) {
    throw std::runtime_error(file.string() +
                             ": cannot write the ground truth: " + std::strerror(errno));
  }
  out << ground_truth_to_json(truth).dump(2) << '\n';
  if (!out) {
    throw std::runtime_error(file.string() + ": writing the ground truth failed");
  }
}

Simulator::Simulator(Scenario scenario, SimulatorParams params)
    : scenario_(std::move(scenario)),
      params_(std::move(params)),
      camera_(scenario_.workcell.camera, params_.lighting) {
  if (!(params_.frame_rate_hz > 0.0) || !std::isfinite(params_.frame_rate_hz)) {
    throw std::invalid_argument("frame rate must be positive");
  }
  for (const auto* list : {&scenario_.workcell.fixed_objects, &scenario_.workcell.start_objects}) {
    for (const PlacedObject& o : *list) {
      const ObjectModel& model = scenario_.models.get(o.model_id);
      instances_.push_back({.instance_id = o.instance_id, .model = &model, .X_WO_start = o.X_WO});
      base_scene_.add(o.instance_id, model, o.X_WO);
    }
  }
  std::vector<Pose> poses;
  for (const Instance& i : instances_) {
    poses.push_back(i.X_WO_start);
  }
  settled_.push_back(poses);
  double t = 0.0;
  for (const ScenarioTask& task : scenario_.tasks) {
    const int index = base_scene_.find(task.instance_id);
    task_instance_.push_back(index);
    t += task.timing.pause_s;
    TaskTimes times;
    times.start_s = t;
    times.reach_end_s = times.start_s + task.timing.reach_s;
    times.carry_end_s = times.reach_end_s + task.timing.carry_s;
    times.place_end_s = times.carry_end_s + task.timing.place_s;
    times.end_s = times.place_end_s + task.timing.leave_s;
    times_.push_back(times);
    t = times.end_s;
    poses[static_cast<std::size_t>(index)] = task.X_WO_goal;
    settled_.push_back(poses);
  }
  playback_ = make_playback(scenario_, params_.frame_rate_hz, params_.repeat);
  duration_s_ = playback_.duration_s;
}

std::uint64_t Simulator::frame_count() const {
  return static_cast<std::uint64_t>(std::floor(duration_s_ * params_.frame_rate_hz + 1e-9)) + 1;
}

int Simulator::task_at(double t_s) const {
  for (std::size_t i = 0; i < times_.size(); ++i) {
    if (t_s >= times_[i].start_s && t_s < times_[i].end_s) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

Pose Simulator::object_pose(std::size_t task, double t_s) const {
  const ScenarioTask& spec = scenario_.tasks[task];
  const TaskTimes& times = times_[task];
  const Pose& X_pick = settled_[task][static_cast<std::size_t>(task_instance_[task])];
  const Pose& X_goal = spec.X_WO_goal;
  if (t_s <= times.reach_end_s) {
    return X_pick;
  }
  if (t_s >= times.place_end_s) {
    return X_goal;
  }
  const Eigen::Vector3d p_approach = X_goal.translation() + spec.approach_m;
  Pose X_WO = Pose::Identity();
  if (t_s < times.carry_end_s) {
    const double tau = (t_s - times.reach_end_s) / (times.carry_end_s - times.reach_end_s);
    const Eigen::Vector3d p_pick = X_pick.translation();
    const double lift =
        std::max({scenario_.workcell.transport_height_m, p_pick.z(), p_approach.z()});
    std::vector<Eigen::Vector3d> points{p_pick, {p_pick.x(), p_pick.y(), lift}};
    points.insert(points.end(), spec.via_m.begin(), spec.via_m.end());
    points.emplace_back(p_approach.x(), p_approach.y(), lift);
    points.push_back(p_approach);
    X_WO.translation() = along_polyline(without_repeats(points), tau);
    const Eigen::Quaterniond q_pick(X_pick.linear());
    const Eigen::Quaterniond q_goal(X_goal.linear());
    X_WO.linear() = q_pick.slerp(ease_in_out(tau), q_goal).toRotationMatrix();
    return X_WO;
  }
  const double tau = (t_s - times.carry_end_s) / (times.place_end_s - times.carry_end_s);
  X_WO.linear() = X_goal.linear();
  X_WO.translation() = p_approach + ease_out(tau) * (X_goal.translation() - p_approach);
  return X_WO;
}

bool Simulator::object_moving(std::size_t task, double t_s) const {
  return t_s > times_[task].reach_end_s && t_s < times_[task].place_end_s;
}

int Simulator::layer_version(std::size_t task, double t_s) const {
  const auto i = static_cast<int>(task);
  if (t_s <= times_[task].reach_end_s) {
    return 2 * i;  // the object still rests at its place
  }
  return t_s < times_[task].place_end_s ? 2 * i + 1 : 2 * i + 2;
}

DynamicScene Simulator::dynamic_scene(std::size_t task, double t_s) const {
  const ScenarioTask& spec = scenario_.tasks[task];
  const TaskTimes& times = times_[task];
  const auto instance = static_cast<std::size_t>(task_instance_[task]);
  const ObjectModel& model = *instances_[instance].model;
  const Pose X_OG = model.find_grasp(spec.grasp_id)->X_OG;
  const ArmParams& arm = scenario_.arm;

  const Pose X_WO = object_pose(task, t_s);
  Eigen::Vector3d p_WH;
  Eigen::Vector3d approach;
  if (t_s < times.reach_end_s) {
    const Pose X_WG = settled_[task][instance] * X_OG;
    approach = X_WG.linear().col(2);
    const Eigen::Vector3d grasp = X_WG.translation();
    p_WH = along_polyline({arm.rest_m, grasp - kHandBackOffM * approach, grasp},
                          (t_s - times.start_s) / (times.reach_end_s - times.start_s));
  } else if (t_s < times.place_end_s) {
    const Pose X_WG = X_WO * X_OG;
    approach = X_WG.linear().col(2);
    p_WH = X_WG.translation();
  } else {
    const Pose X_WG = spec.X_WO_goal * X_OG;
    approach = X_WG.linear().col(2);
    const Eigen::Vector3d grasp = X_WG.translation();
    p_WH = along_polyline({grasp, grasp - kHandBackOffM * approach, arm.rest_m},
                          (t_s - times.place_end_s) / (times.end_s - times.place_end_s));
  }
  DynamicScene dynamic;
  dynamic.capsules = arm_capsules(arm, p_WH + tremor(arm, t_s), approach);
  // At rest (before the lift, after the release) the object is in the static layer.
  if (object_moving(task, t_s)) {
    SceneObject object = base_scene_.objects()[instance];
    object.X_WO = X_WO;
    dynamic.objects.push_back(std::move(object));
  }
  return dynamic;
}

DynamicScene Simulator::dynamic_at(double t_s) const {
  t_s = local_time_s(t_s);
  const int task = task_at(t_s);
  return task < 0 ? DynamicScene{} : dynamic_scene(static_cast<std::size_t>(task), t_s);
}

double Simulator::local_time_s(double t_s) const {
  return t_s - playback_.pass_at(t_s) * playback_.period_s;
}

WorldModel Simulator::world_at(double t_s) const {
  WorldModel world = local_world_at(local_time_s(t_s));
  world.segment_id += static_cast<std::uint64_t>(playback_.pass_at(t_s)) * playback_.loop_tasks();
  return world;
}

WorldModel Simulator::local_world_at(double t_s) const {
  const int task = task_at(t_s);
  std::size_t done = 0;
  while (done < times_.size() && times_[done].end_s <= t_s) {
    ++done;
  }
  std::vector<Pose> poses = settled_[done];
  WorldModel world;
  world.segment_id = done + (task >= 0 ? 1 : 0);
  world.phase = task >= 0 ? WorldPhase::kPre : WorldPhase::kPost;
  if (task >= 0) {
    const auto instance = static_cast<std::size_t>(task_instance_[static_cast<std::size_t>(task)]);
    poses[instance] = object_pose(static_cast<std::size_t>(task), t_s);
    world.manipulated_instance_id = instances_[instance].instance_id;
  }
  for (std::size_t i = 0; i < instances_.size(); ++i) {
    world.objects.push_back({.instance_id = instances_[i].instance_id,
                             .model_id = instances_[i].model->id,
                             .X_WO = poses[i]});
  }
  return world;
}

const StaticLayer& Simulator::static_layer(int version) {
  if (const auto it = layers_.find(version); it != layers_.end()) {
    return it->second;
  }
  // Frames go forward: older layers are not needed again soon.
  for (auto it = layers_.begin(); it != layers_.end();) {
    it = it->first < version - 3 || it->first > version + 3 ? layers_.erase(it) : std::next(it);
  }
  const auto task = static_cast<std::size_t>(version / 2);
  Scene scene = base_scene_;
  for (std::size_t i = 0; i < instances_.size(); ++i) {
    scene.set_pose(static_cast<int>(i), settled_[task][i]);
  }
  if (version % 2 == 1) {
    scene.remove(task_instance_[task]);
  }
  return layers_.emplace(version, camera_.render_static(scene)).first->second;
}

int Simulator::render_frame(std::uint64_t frame_index, std::uint8_t* out, std::size_t step) {
  // The scene as in the same frame of the first pass; lighting and noise go on in time.
  const std::uint64_t pass =
      static_cast<std::uint64_t>(playback_.pass_at(frame_time_s(frame_index)));
  const double t = frame_time_s(frame_index - pass * playback_.period_frames);
  const int task = task_at(t);
  const FrameSpec spec{
      .time_s = frame_time_s(frame_index), .frame_index = frame_index, .seed = params_.seed};
  if (task >= 0) {
    const auto i = static_cast<std::size_t>(task);
    return camera_.render(static_layer(layer_version(i, t)), dynamic_scene(i, t), spec, out, step);
  }
  int done = 0;
  while (done < static_cast<int>(times_.size()) &&
         times_[static_cast<std::size_t>(done)].end_s <= t) {
    ++done;
  }
  return camera_.render(static_layer(2 * done), DynamicScene{}, spec, out, step);
}

RangeImageData Simulator::capture_range(double t_s, std::uint64_t seed) const {
  const WorldModel world = world_at(t_s);
  Scene scene = base_scene_;
  for (std::size_t i = 0; i < world.objects.size(); ++i) {
    scene.set_pose(static_cast<int>(i), world.objects[i].X_WO);
  }
  return render_range(scene, scenario_.workcell.range_sensor, params_.range_noise, seed);
}

GroundTruth Simulator::ground_truth() {
  GroundTruth truth;
  truth.scenario = scenario_.name;
  truth.frame_rate_hz = params_.frame_rate_hz;
  truth.frame_count = frame_count();
  truth.duration_s = duration_s_;
  const double fps = params_.frame_rate_hz;
  for (std::size_t i = 0; i < scenario_.tasks.size(); ++i) {
    const auto instance = static_cast<std::size_t>(task_instance_[i]);
    TaskTruth t;
    t.segment_id = i + 1;
    t.instance_id = instances_[instance].instance_id;
    t.model_id = instances_[instance].model->id;
    t.X_WO_pre = settled_[i][instance];
    t.X_WO_post = scenario_.tasks[i].X_WO_goal;
    t.times = times_[i];
    t.expected_path = scenario_.tasks[i].expected_path;
    const auto first = static_cast<std::uint64_t>(std::ceil(t.times.start_s * fps - 1e-9));
    const auto last = static_cast<std::uint64_t>(std::floor(t.times.end_s * fps + 1e-9));
    for (std::uint64_t k = first; k <= last; ++k) {
      const double time = frame_time_s(k);
      if (time >= t.times.end_s) {
        break;
      }
      if (camera_.count_visible(static_layer(layer_version(i, time)), dynamic_scene(i, time)) > 0) {
        if (!t.visible) {
          t.first_frame = k;
          t.visible = true;
        }
        t.last_frame = k;
      }
    }
    truth.tasks.push_back(std::move(t));
  }
  // Later passes: the loop's tasks of the first, shifted by whole periods.
  truth.passes = playback_.passes;
  truth.loop_first_task = playback_.loop_first_task;
  for (int pass = 1; pass < playback_.passes; ++pass) {
    const double shift_s = pass * playback_.period_s;
    const std::uint64_t shift_frames = static_cast<std::uint64_t>(pass) * playback_.period_frames;
    for (std::size_t i = playback_.loop_first_task; i < scenario_.tasks.size(); ++i) {
      TaskTruth t = truth.tasks[i];
      t.segment_id = playback_.segment_id(pass, i);
      t.pass = pass + 1;
      for (double* time : {&t.times.start_s, &t.times.reach_end_s, &t.times.carry_end_s,
                           &t.times.place_end_s, &t.times.end_s}) {
        *time += shift_s;
      }
      t.first_frame += shift_frames;
      t.last_frame += shift_frames;
      truth.tasks.push_back(std::move(t));
    }
  }
  truth.initial_world = world_at(0.0);
  truth.initial_world.segment_id = 1;
  truth.initial_world.phase = WorldPhase::kPre;
  truth.final_world = world_at(duration_s_);
  truth.final_world.phase = WorldPhase::kPost;
  return truth;
}

}  // namespace apo::sensor_sim

#pragma once

// One plan executed by the simulated robot in a BulletWorld: the grasp, the motion macros of
// each step with their contact monitors, the release and the settling (executor.hpp describes
// the behaviour).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/executor/execution.hpp"
#include "apo/executor/params.hpp"
#include "apo/planner/plan.hpp"
#include "apo/relation_classifier/contacts.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "bullet_world.hpp"

namespace apo::executor {

// The opening [m] at which the jaws of `grasp` touch the object: its extent along the grasp's
// closing axis.
double width_across_jaws(const ObjectModel& model, const Grasp& grasp);

class PlanRun {
 public:
  // `environment`: the fixed objects (instances of `shapes`' models). The object `instance_id`
  // of `model` starts at X_WO_start; the gripper waits open above the grasp of `plan_start_X_WO`
  // (where the plan believes the object is).
  PlanRun(const ExecutorParams& params, const relation_classifier::ShapeLibrary& shapes,
          const std::vector<ObjectInstance>& environment, const std::string& instance_id,
          const ObjectModel& model, const Pose& X_WO_start, const Pose& plan_start_X_WO,
          const Grasp& grasp, const Gripper& gripper);

  // Runs one step into `report` (status, reason, duration, contacts): the grasp first if
  // `first`, the release and settling after it if `last`. False if it failed.
  bool run_step(const planner::PlanStep& step, bool first, bool last, StepReport& report);

  Pose object_pose() const { return world_.object_pose(); }
  double time_s() const { return world_.time_s(); }

 private:
  enum class Phase { kTransit, kMacro, kRelease };

  // A contact of the object with one environmental object in one normal direction.
  struct Tracked {
    int environment = 0;
    Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();
    int missed_steps = 0;
    bool seen = false;
    bool allowed = true;       // a contact of the phase's start or of its goal
    bool target = false;       // a contact of the goal the phase did not start with
    double impulse_N_s = 0.0;  // this step's, over its points
    Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // this step's mean point
    int points = 0;                                 // this step's
    double distance_m = 0.0;                        // this step's smallest, over its points
  };
  struct Expected {
    int environment = 0;
    Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();
    int manipulated_face = -1;  // the object's face in the contact, -1 if unknown
  };
  using Failure = std::optional<std::string>;

  Failure grasp();
  Failure release();
  Failure run_macro(const planner::PlanStep& step);
  Failure move_to_contact(const planner::PlanStep& step);
  // After a guarded stop: turns the held object about the touched points so that its faces of
  // the goal's new contacts lie flat on the environment's, and presses on along d.
  Failure align_faces(const Eigen::Vector3d& d);
  Failure insert(const planner::PlanStep& step);

  // Plain straight-line motion, the held object's planned pose (or the gripper) interpolated
  // from the current command to X_WO (X_WG) at `speed`.
  Failure move_object(const Pose& X_WO, double speed, Phase phase);
  Failure move_gripper(const Pose& X_WG, double speed, Phase phase);
  // One simulation step with the gripper commanded to X_WG, then the monitors.
  Failure tick(const Pose& X_WG, Phase phase);

  // Contacts present now stay allowed (also when they end and come back); `expected` (the
  // contacts of `goal`, the macro's goal configuration) may come.
  void begin_phase(std::vector<Expected> expected, std::optional<Pose> goal = std::nullopt);
  void track(double time_s);
  bool matches(const std::vector<Expected>& contacts, int environment,
               const Eigen::Vector3d& normal_W) const;
  std::vector<Expected> contacts_at(const Pose& X_WO) const;
  Failure check_relation(const planner::PlanStep& step);
  std::string describe(int environment, const Eigen::Vector3d& normal_W) const;
  // Why `contact` is a failure, with the object's planned pose X_WO.
  std::string unexpected(const Tracked& contact, const Pose& X_WO) const;

  const ExecutorParams& params_;
  BulletWorld world_;
  relation_classifier::Scene scene_;
  Grasp grasp_;
  double closed_opening_m_ = 0.0;
  Pose X_GO_held_ = Pose::Identity();
  Pose X_WG_command_ = Pose::Identity();
  std::vector<Tracked> tracked_;
  std::vector<Expected> expected_;  // the contacts of the phase's goal
  std::vector<Expected> kept_;      // the contacts the phase started with
  std::optional<Pose> goal_;
  Eigen::Vector3d direction_ = Eigen::Vector3d::Zero();  // toward goal_ from the phase's start
  std::vector<BodyContact> contacts_;
  std::string activity_;  // what the robot is doing, for failure reasons
  bool inserting_ = false;
  StepReport* report_ = nullptr;
  double step_start_s_ = 0.0;
};

}  // namespace apo::executor

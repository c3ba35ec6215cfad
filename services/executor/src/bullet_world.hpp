#pragma once

// The Bullet world of one plan execution: the environment as fixed bodies, the manipulated
// object as a dynamic body that a servo drives while it is held, and the parallel-jaw gripper as
// a kinematic body. Every convex part is shrunk by the collision margin so that the
// margin-rounded shape matches the model (face contacts are real, a 0.2 mm clearance stays
// 0.2 mm); non-convex objects are compounds of their convex parts.

#include <btBulletDynamicsCommon.h>

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"

namespace apo::executor {

struct SimulationSettings {
  double time_step_s = 1.0 / 240.0;
  int solver_iterations = 50;
  double collision_margin_m = 1e-4;
  double friction = 0.5;
  double gravity_m_s2 = 9.81;
};

// A contact point between the object or the gripper and an environmental object.
struct BodyContact {
  bool gripper = false;  // false: the manipulated object
  int environment_index = 0;
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();  // from the environment toward ours
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();        // the point on the environment
  double distance_m = 0.0;                              // negative: penetration
  double impulse_N_s = 0.0;                             // normal impulse of the last step
};

// The convex pieces of a model as Bullet sees them: each part's corners shrunk inward by
// `margin_m` (the part's facet planes moved in, corners recomputed), in the object frame O.
// Models without parts give their shape's convex hull.
std::vector<std::vector<Eigen::Vector3d>> shrunk_parts(const ObjectModel& model, double margin_m);

class BulletWorld {
 public:
  explicit BulletWorld(const SimulationSettings& settings);
  ~BulletWorld();
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;
  BulletWorld(BulletWorld&&) = delete;
  BulletWorld& operator=(BulletWorld&&) = delete;

  // Adds a fixed object; returns its environment index (0, 1, ...).
  int add_environment(const std::string& instance_id, const ObjectModel& model, const Pose& X_WO);
  const std::string& environment_id(int index) const { return environment_ids_.at(index); }
  int environment_size() const { return static_cast<int>(environment_ids_.size()); }

  // The manipulated object, dynamic, at X_WO (at rest, under gravity).
  // Throws std::invalid_argument if the model has no mass.
  void add_object(const ObjectModel& model, const Pose& X_WO);
  // The gripper (palm and two fingers, workcell.hpp) at X_WG with the jaws `opening_m` apart.
  void add_gripper(const Gripper& gripper, double opening_m, const Pose& X_WG);

  // Held: gravity off and the servo drives the object to its target every step. Released:
  // at rest under gravity.
  void set_held(bool held);
  bool held() const { return held_; }
  // Where the servo puts the held object at the end of the next step (unless contacts stop it).
  void set_object_target(const Pose& X_WO);
  // The gripper's pose at the end of the next step.
  void set_gripper_pose(const Pose& X_WG);
  void set_gripper_opening(double opening_m);

  void step();
  double time_s() const { return time_s_; }
  double time_step_s() const { return settings_.time_step_s; }

  Pose object_pose() const;
  const Pose& gripper_pose() const { return X_WG_; }

  // Contact points of the object and the gripper with the environment closer than
  // `max_distance_m`, as of the end of the last step (distances refreshed at the new poses).
  void contacts(double max_distance_m, std::vector<BodyContact>& out);

 private:
  struct Shape {
    std::unique_ptr<btCompoundShape> compound;
    std::vector<std::unique_ptr<btCollisionShape>> children;
  };
  Shape make_shape(const ObjectModel& model) const;
  btRigidBody* add_body(std::unique_ptr<btRigidBody> body, int group, int mask);
  void update_finger_transforms();

  SimulationSettings settings_;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;

  std::vector<Shape> shapes_;
  std::vector<std::string> environment_shape_models_;  // model id of shapes_[i] (environment)
  std::vector<std::unique_ptr<btMotionState>> motion_states_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
  std::vector<std::string> environment_ids_;

  btRigidBody* object_ = nullptr;
  Pose X_OC_ = Pose::Identity();  // the object's centre-of-mass frame C (Bullet's body frame)
  Pose X_WO_target_ = Pose::Identity();
  bool held_ = false;

  btRigidBody* gripper_ = nullptr;
  btCompoundShape* gripper_shape_ = nullptr;
  Gripper gripper_params_;
  double opening_m_ = 0.0;
  Pose X_WG_ = Pose::Identity();

  double time_s_ = 0.0;
};

}  // namespace apo::executor

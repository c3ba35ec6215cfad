#include "bullet_world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "apo/common/polyhedron.hpp"

namespace apo::executor {
namespace {

// Collision filter groups: the environment meets the object and the gripper; the gripper never
// meets the object it holds (its fingers close on it).
constexpr int kEnvironmentGroup = 1 << 6;
constexpr int kObjectGroup = 1 << 7;
constexpr int kGripperGroup = 1 << 8;

// Body user indices (environment bodies carry their index, >= 0).
constexpr int kObjectIndex = -2;
constexpr int kGripperIndex = -3;

// The servo never commands more than this [m/s, rad/s] (a jammed object is not flung).
constexpr double kMaxServoSpeed = 1.0;
constexpr double kMaxServoRate = 10.0;

constexpr double kPlaneTolerance = 1e-9;

// Bullet is built in single precision.
btScalar to_bt(double v) { return static_cast<btScalar>(v); }
btVector3 to_bt(const Eigen::Vector3d& v) {
  return btVector3(to_bt(v.x()), to_bt(v.y()), to_bt(v.z()));
}
Eigen::Vector3d from_bt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

btTransform to_bt(const Pose& X) {
  const Eigen::Matrix3d& r = X.linear();
  const btMatrix3x3 basis(to_bt(r(0, 0)), to_bt(r(0, 1)), to_bt(r(0, 2)), to_bt(r(1, 0)),
                          to_bt(r(1, 1)), to_bt(r(1, 2)), to_bt(r(2, 0)), to_bt(r(2, 1)),
                          to_bt(r(2, 2)));
  return btTransform(basis, to_bt(X.translation()));
}

Pose from_bt(const btTransform& transform) {
  Eigen::Matrix3d rotation;
  const btMatrix3x3& basis = transform.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      rotation(r, c) = basis[r][c];
    }
  }
  Pose pose = Pose::Identity();
  // Bullet works in floats: re-orthonormalize so downstream rotation checks hold.
  pose.linear() = Eigen::Quaterniond(rotation).normalized().toRotationMatrix();
  pose.translation() = from_bt(transform.getOrigin());
  return pose;
}

// The corners of {p : n_k . p <= offset_k - margin for every facet k}.
std::vector<Eigen::Vector3d> shrink(const std::vector<Eigen::Vector3d>& points, double margin_m,
                                    const std::string& what) {
  const ConvexHull hull = convex_hull(points);
  if (hull.volume_m3 <= 0.0) {
    throw std::invalid_argument(what + ": convex part has no volume");
  }
  std::vector<Eigen::Vector3d> corners;
  const std::size_t n = hull.facets.size();
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      for (std::size_t c = b + 1; c < n; ++c) {
        Eigen::Matrix3d normals;
        normals.row(0) = hull.facets[a].normal.transpose();
        normals.row(1) = hull.facets[b].normal.transpose();
        normals.row(2) = hull.facets[c].normal.transpose();
        if (std::abs(normals.determinant()) < 1e-9) {
          continue;
        }
        const Eigen::Vector3d rhs(hull.facets[a].offset_m - margin_m,
                                  hull.facets[b].offset_m - margin_m,
                                  hull.facets[c].offset_m - margin_m);
        const Eigen::Vector3d p = normals.partialPivLu().solve(rhs);
        const bool inside = std::all_of(hull.facets.begin(), hull.facets.end(), [&](const auto& f) {
          return f.normal.dot(p) <= f.offset_m - margin_m + kPlaneTolerance;
        });
        const bool known = std::any_of(corners.begin(), corners.end(),
                                       [&](const auto& q) { return (q - p).norm() < 1e-9; });
        if (inside && !known) {
          corners.push_back(p);
        }
      }
    }
  }
  if (corners.size() < 4 || convex_hull(corners).volume_m3 <= 0.0) {
    throw std::invalid_argument(what + ": convex part is thinner than twice the collision margin");
  }
  return corners;
}

// True if `corners` are the 8 corners of their axis-aligned bounding box.
bool is_axis_aligned_box(const std::vector<Eigen::Vector3d>& corners) {
  if (corners.size() != 8) {
    return false;
  }
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& p : corners) {
    box.extend(p);
  }
  return std::all_of(corners.begin(), corners.end(), [&](const Eigen::Vector3d& p) {
    for (int k = 0; k < 3; ++k) {
      if (std::abs(p[k] - box.min()[k]) > 1e-9 && std::abs(p[k] - box.max()[k]) > 1e-9) {
        return false;
      }
    }
    return true;
  });
}

}  // namespace

std::vector<std::vector<Eigen::Vector3d>> shrunk_parts(const ObjectModel& model, double margin_m) {
  std::vector<std::vector<Eigen::Vector3d>> parts;
  if (model.convex_parts.empty()) {
    parts.push_back(shrink(model.shape.vertices_O, margin_m, "model '" + model.id + "'"));
  }
  for (const ConvexPart& part : model.convex_parts) {
    parts.push_back(
        shrink(part.vertices_O, margin_m, "model '" + model.id + "' part '" + part.name + "'"));
  }
  return parts;
}

BulletWorld::BulletWorld(const SimulationSettings& settings)
    : settings_(settings),
      configuration_(std::make_unique<btDefaultCollisionConfiguration>()),
      dispatcher_(std::make_unique<btCollisionDispatcher>(configuration_.get())),
      broadphase_(std::make_unique<btDbvtBroadphase>()),
      solver_(std::make_unique<btSequentialImpulseConstraintSolver>()),
      world_(std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(),
                                                       solver_.get(), configuration_.get())) {
  world_->setGravity(btVector3(0, 0, to_bt(-settings_.gravity_m_s2)));
  world_->getSolverInfo().m_numIterations = settings_.solver_iterations;
  // Same pair order for the same scene, so equal inputs give equal results.
  world_->getDispatchInfo().m_deterministicOverlappingPairs = true;
}

BulletWorld::~BulletWorld() {
  for (auto it = bodies_.rbegin(); it != bodies_.rend(); ++it) {
    world_->removeRigidBody(it->get());
  }
}

BulletWorld::Shape BulletWorld::make_shape(const ObjectModel& model) const {
  Shape shape;
  shape.compound = std::make_unique<btCompoundShape>();
  const double margin = settings_.collision_margin_m;
  for (const std::vector<Eigen::Vector3d>& corners : shrunk_parts(model, margin)) {
    if (is_axis_aligned_box(corners)) {
      Eigen::AlignedBox3d box;
      for (const Eigen::Vector3d& p : corners) {
        box.extend(p);
      }
      // btBoxShape keeps its outer size: the margin is taken from the half extents.
      auto child = std::make_unique<btBoxShape>(
          to_bt(box.sizes() / 2.0 + Eigen::Vector3d::Constant(margin)));
      child->setMargin(to_bt(margin));
      child->initializePolyhedralFeatures();
      btTransform placement;
      placement.setIdentity();
      placement.setOrigin(to_bt(box.center()));
      shape.compound->addChildShape(placement, child.get());
      shape.children.push_back(std::move(child));
    } else {
      auto child = std::make_unique<btConvexHullShape>();
      for (const Eigen::Vector3d& p : corners) {
        child->addPoint(to_bt(p), false);
      }
      child->recalcLocalAabb();
      child->setMargin(to_bt(margin));
      child->initializePolyhedralFeatures();
      btTransform placement;
      placement.setIdentity();
      shape.compound->addChildShape(placement, child.get());
      shape.children.push_back(std::move(child));
    }
  }
  shape.compound->setMargin(to_bt(margin));
  return shape;
}

btRigidBody* BulletWorld::add_body(std::unique_ptr<btRigidBody> body, int group, int mask) {
  body->setFriction(to_bt(settings_.friction));
  body->setRestitution(0.0);
  world_->addRigidBody(body.get(), group, mask);
  bodies_.push_back(std::move(body));
  return bodies_.back().get();
}

int BulletWorld::add_environment(const std::string& instance_id, const ObjectModel& model,
                                 const Pose& X_WO) {
  shapes_.push_back(make_shape(model));
  btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shapes_.back().compound.get());
  info.m_startWorldTransform = to_bt(X_WO);
  const int index = static_cast<int>(environment_ids_.size());
  auto body = std::make_unique<btRigidBody>(info);
  body->setUserIndex(index);
  add_body(std::move(body), kEnvironmentGroup, kObjectGroup | kGripperGroup);
  environment_ids_.push_back(instance_id);
  return index;
}

void BulletWorld::add_object(const ObjectModel& model, const Pose& X_WO) {
  if (!(model.mass_kg > 0.0)) {
    throw std::invalid_argument("model '" + model.id + "' has no mass to simulate");
  }
  shapes_.push_back(make_shape(model));
  btCompoundShape& compound = *shapes_.back().compound;
  // Mass per part in proportion to its volume; Bullet's body frame is the principal frame C.
  std::vector<btScalar> masses;
  double total = 0.0;
  for (int i = 0; i < compound.getNumChildShapes(); ++i) {
    btVector3 lo, hi;
    compound.getChildShape(i)->getAabb(compound.getChildTransform(i), lo, hi);
    const btVector3 size = hi - lo;
    masses.push_back(size.x() * size.y() * size.z());
    total += masses.back();
  }
  for (btScalar& m : masses) {
    m = to_bt(model.mass_kg * m / total);
  }
  btTransform principal;
  btVector3 inertia;
  compound.calculatePrincipalAxisTransform(masses.data(), principal, inertia);
  const btTransform to_principal = principal.inverse();
  for (int i = 0; i < compound.getNumChildShapes(); ++i) {
    compound.updateChildTransform(i, to_principal * compound.getChildTransform(i),
                                  i + 1 == compound.getNumChildShapes());
  }
  X_OC_ = from_bt(principal);

  btRigidBody::btRigidBodyConstructionInfo info(to_bt(model.mass_kg), nullptr, &compound, inertia);
  info.m_startWorldTransform = to_bt(X_WO * X_OC_);
  auto body = std::make_unique<btRigidBody>(info);
  body->setUserIndex(kObjectIndex);
  // The gyroscopic term would turn the servo's commanded rotation.
  body->setFlags(body->getFlags() & ~BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
  body->setActivationState(DISABLE_DEACTIVATION);
  body->setDamping(0.0, 0.0);
  object_ = add_body(std::move(body), kObjectGroup, kEnvironmentGroup);
  X_WO_target_ = X_WO;
}

void BulletWorld::add_gripper(const Gripper& gripper, double opening_m, const Pose& X_WG) {
  gripper_params_ = gripper;
  opening_m_ = opening_m;
  X_WG_ = X_WG;
  Shape shape;
  shape.compound = std::make_unique<btCompoundShape>();
  const double margin = settings_.collision_margin_m;
  for (const Eigen::Vector3d& size :
       {gripper.palm_size_m, gripper.finger_size_m, gripper.finger_size_m}) {
    auto box = std::make_unique<btBoxShape>(to_bt(size / 2.0));
    box->setMargin(to_bt(margin));
    btTransform placement;
    placement.setIdentity();
    shape.compound->addChildShape(placement, box.get());
    shape.children.push_back(std::move(box));
  }
  shape.compound->setMargin(to_bt(margin));
  gripper_shape_ = shape.compound.get();
  shapes_.push_back(std::move(shape));
  update_finger_transforms();

  motion_states_.push_back(std::make_unique<btDefaultMotionState>(to_bt(X_WG)));
  btRigidBody::btRigidBodyConstructionInfo info(0.0, motion_states_.back().get(), gripper_shape_);
  auto body = std::make_unique<btRigidBody>(info);
  body->setUserIndex(kGripperIndex);
  body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  // Bullet only reads the pose of an awake kinematic body.
  body->setActivationState(DISABLE_DEACTIVATION);
  gripper_ = add_body(std::move(body), kGripperGroup, kEnvironmentGroup);
}

void BulletWorld::update_finger_transforms() {
  const Gripper& g = gripper_params_;
  const double finger_y = opening_m_ / 2.0 + g.finger_size_m.y() / 2.0;
  const std::array<Eigen::Vector3d, 3> centres{
      Eigen::Vector3d(0.0, 0.0, -(g.finger_size_m.z() + g.palm_size_m.z()) / 2.0),
      Eigen::Vector3d(0.0, -finger_y, 0.0), Eigen::Vector3d(0.0, finger_y, 0.0)};
  for (int i = 0; i < 3; ++i) {
    btTransform placement;
    placement.setIdentity();
    placement.setOrigin(to_bt(centres[i]));
    gripper_shape_->updateChildTransform(i, placement, i == 2);
  }
}

void BulletWorld::set_held(bool held) {
  held_ = held;
  object_->setGravity(held ? btVector3(0, 0, 0) : world_->getGravity());
  object_->setLinearVelocity(btVector3(0, 0, 0));
  object_->setAngularVelocity(btVector3(0, 0, 0));
  X_WO_target_ = object_pose();
}

void BulletWorld::set_object_target(const Pose& X_WO) { X_WO_target_ = X_WO; }

void BulletWorld::set_gripper_pose(const Pose& X_WG) {
  X_WG_ = X_WG;
  gripper_->getMotionState()->setWorldTransform(to_bt(X_WG));
}

void BulletWorld::set_gripper_opening(double opening_m) {
  opening_m_ = opening_m;
  update_finger_transforms();
  world_->updateSingleAabb(gripper_);
}

void BulletWorld::step() {
  const double dt = settings_.time_step_s;
  if (held_) {
    // Dead-beat servo: the velocity that reaches the target in one step; contacts may stop it.
    const Pose X_WC = from_bt(object_->getWorldTransform());
    const Pose X_WCt = X_WO_target_ * X_OC_;  // t: where C should be
    Eigen::Vector3d v = (X_WCt.translation() - X_WC.translation()) / dt;
    if (v.norm() > kMaxServoSpeed) {
      v *= kMaxServoSpeed / v.norm();
    }
    const Eigen::AngleAxisd error(X_WCt.linear() * X_WC.linear().transpose());
    Eigen::Vector3d w = error.axis() * error.angle() / dt;
    if (w.norm() > kMaxServoRate) {
      w *= kMaxServoRate / w.norm();
    }
    object_->setLinearVelocity(to_bt(v));
    object_->setAngularVelocity(to_bt(w));
  }
  world_->stepSimulation(to_bt(dt), 0);
  time_s_ += dt;
}

Pose BulletWorld::object_pose() const {
  return from_bt(object_->getWorldTransform()) * X_OC_.inverse();
}

void BulletWorld::contacts(double max_distance_m, std::vector<BodyContact>& out) {
  out.clear();
  const int manifolds = dispatcher_->getNumManifolds();
  for (int i = 0; i < manifolds; ++i) {
    btPersistentManifold* manifold = dispatcher_->getManifoldByIndexInternal(i);
    const btCollisionObject* a = manifold->getBody0();
    const btCollisionObject* b = manifold->getBody1();
    const bool a_is_environment = a->getUserIndex() >= 0;
    const btCollisionObject* environment = a_is_environment ? a : b;
    const btCollisionObject* ours = a_is_environment ? b : a;
    if (environment->getUserIndex() < 0 ||
        (ours->getUserIndex() != kObjectIndex && ours->getUserIndex() != kGripperIndex)) {
      continue;
    }
    manifold->refreshContactPoints(a->getWorldTransform(), b->getWorldTransform());
    for (int j = 0; j < manifold->getNumContacts(); ++j) {
      const btManifoldPoint& point = manifold->getContactPoint(j);
      if (point.getDistance() > max_distance_m) {
        continue;
      }
      // Bullet's normal is on B, pointing toward A.
      const Eigen::Vector3d normal_on_b = from_bt(point.m_normalWorldOnB);
      BodyContact contact;
      contact.gripper = ours->getUserIndex() == kGripperIndex;
      contact.environment_index = environment->getUserIndex();
      contact.normal_W = (a_is_environment ? -normal_on_b : normal_on_b).normalized();
      contact.p_W =
          from_bt(a_is_environment ? point.getPositionWorldOnA() : point.getPositionWorldOnB());
      contact.distance_m = point.getDistance();
      contact.impulse_N_s = point.getAppliedImpulse();
      out.push_back(contact);
    }
  }
}

}  // namespace apo::executor

#include "apo/dds/conversions.hpp"

#include <Eigen/Geometry>

namespace apo::dds {

msg::Vector3 to_msg(const Eigen::Vector3d& v) {
  msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

Eigen::Vector3d from_msg(const msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

msg::Pose to_msg(const Pose& X) {
  msg::Pose m;
  m.position(to_msg(Eigen::Vector3d(X.translation())));
  const Eigen::Quaterniond q(X.rotation());
  m.orientation().w(q.w());
  m.orientation().x(q.x());
  m.orientation().y(q.y());
  m.orientation().z(q.z());
  return m;
}

Pose from_msg(const msg::Pose& X) {
  const auto& q = X.orientation();
  return make_pose(from_msg(X.position()),
                   Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized());
}

msg::WorldPhase to_msg(WorldPhase phase) {
  return phase == WorldPhase::kPre ? msg::WORLD_PRE : msg::WORLD_POST;
}

WorldPhase from_msg(msg::WorldPhase phase) {
  return phase == msg::WORLD_PRE ? WorldPhase::kPre : WorldPhase::kPost;
}

msg::WorldModel to_msg(const WorldModel& world) {
  msg::WorldModel m;
  m.segment_id(world.segment_id);
  m.header().segment_id(world.segment_id);
  m.header().frame_id("world");
  m.phase(to_msg(world.phase));
  for (const ObjectInstance& o : world.objects) {
    msg::ObjectInstance mo;
    mo.instance_id(o.instance_id);
    mo.model_id(o.model_id);
    mo.X_WO(to_msg(o.X_WO));
    mo.fit_rms_m(o.fit_rms_m);
    mo.fit_inlier_ratio(o.fit_inlier_ratio);
    mo.observed(o.observed);
    m.objects().push_back(std::move(mo));
  }
  m.manipulated_instance_id(world.manipulated_instance_id.value_or(""));
  return m;
}

WorldModel from_msg(const msg::WorldModel& m) {
  WorldModel world;
  world.segment_id = m.segment_id();
  world.phase = from_msg(m.phase());
  for (const msg::ObjectInstance& mo : m.objects()) {
    world.objects.push_back({.instance_id = mo.instance_id(),
                             .model_id = mo.model_id(),
                             .X_WO = from_msg(mo.X_WO()),
                             .fit_rms_m = mo.fit_rms_m(),
                             .fit_inlier_ratio = mo.fit_inlier_ratio(),
                             .observed = mo.observed()});
  }
  if (!m.manipulated_instance_id().empty()) {
    world.manipulated_instance_id = m.manipulated_instance_id();
  }
  return world;
}

namespace {

std::optional<std::string> unknown(const std::string& id, const std::string& field,
                                   const ModelLibrary& models) {
  if (id.empty() || models.contains(id)) {
    return std::nullopt;
  }
  return "unknown model '" + id + "' (" + field + ")";
}

}  // namespace

std::optional<std::string> unknown_model(const msg::RelationTransition& t,
                                         const ModelLibrary& models) {
  if (auto u = unknown(t.model_id(), "model_id", models)) {
    return u;
  }
  for (std::size_t i = 0; i < t.world().size(); ++i) {
    const msg::CorrectedObject& o = t.world()[i];
    if (auto u = unknown(o.model_id(), "world[" + std::to_string(i) + "].model_id", models)) {
      return u;
    }
  }
  return std::nullopt;
}

std::optional<std::string> unknown_model(const msg::TaskPlan& plan, const ModelLibrary& models) {
  return unknown(plan.model_id(), "model_id", models);
}

}  // namespace apo::dds

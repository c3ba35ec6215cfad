#pragma once

/// A valid, fully populated sample of each message type, for tests and benchmarks.

#include <cmath>
#include <cstdint>

#include "apo/msg/types.hpp"

namespace apo::msg::testing {

inline Header header(std::uint64_t segment_id, const char* frame = "world") {
  Header h;
  h.stamp_ns(1'700'000'000'000'000'000ULL);
  h.sequence_number(7);
  h.frame_id(frame);
  h.segment_id(segment_id);
  return h;
}

inline Vector3 vec(double x, double y, double z) {
  Vector3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

inline Pose pose(double x, double y, double z, double yaw_rad = 0.0) {
  Pose p;
  p.position(vec(x, y, z));
  Quaternion q;
  q.w(std::cos(yaw_rad / 2));
  q.z(std::sin(yaw_rad / 2));
  p.orientation(q);
  return p;
}

inline DofTriple dof(int m, int d, int c) {
  DofTriple t;
  t.maintaining(static_cast<std::uint8_t>(m));
  t.detaching(static_cast<std::uint8_t>(d));
  t.constraining(static_cast<std::uint8_t>(c));
  return t;
}

template <class T>
T sample();

template <>
inline Image sample<Image>() {
  Image m;
  m.header(header(0, "camera"));
  m.frame_index(42);
  m.width(64);
  m.height(48);
  m.step(64);
  m.encoding(PIXEL_MONO8);
  m.data().resize(64 * 48);
  for (std::size_t i = 0; i < m.data().size(); ++i) {
    m.data()[i] = static_cast<std::uint8_t>(i * 7);
  }
  return m;
}

template <>
inline RangeImage sample<RangeImage>() {
  RangeImage m;
  m.header(header(2, "sensor"));
  m.capture_id(3);
  m.purpose(CAPTURE_POST_SEGMENT);
  CameraIntrinsics k;
  k.width(32);
  k.height(24);
  k.fx(40.0);
  k.fy(40.0);
  k.cx(15.5);
  k.cy(11.5);
  m.intrinsics(k);
  m.X_WS(pose(0.0, 0.0, 0.8));
  m.min_depth_m(0.2f);
  m.max_depth_m(2.0f);
  m.depth_m().assign(32 * 24, 0.8f);
  m.depth_m()[5] = std::nanf("");
  return m;
}

template <>
inline CaptureRequest sample<CaptureRequest>() {
  CaptureRequest m;
  m.header(header(2));
  m.capture_id(3);
  m.purpose(CAPTURE_POST_SEGMENT);
  return m;
}

template <>
inline SegmentEvent sample<SegmentEvent>() {
  SegmentEvent m;
  m.segment_id(2);
  m.header(header(2, "camera"));
  m.kind(SEGMENT_TASK_ENDED);
  m.first_frame(100);
  m.last_frame(190);
  m.start_stamp_ns(1'000);
  m.end_stamp_ns(3'000'000'000ULL);
  m.motion_measure(0.001f);
  m.peak_motion_measure(0.2f);
  return m;
}

inline ObjectInstance object(const char* id, const char* model, const Pose& X_WO) {
  ObjectInstance o;
  o.instance_id(id);
  o.model_id(model);
  o.X_WO(X_WO);
  o.fit_rms_m(0.0004);
  o.fit_inlier_ratio(0.93);
  o.observed(true);
  return o;
}

template <>
inline WorldModel sample<WorldModel>() {
  WorldModel m;
  m.segment_id(2);
  m.phase(WORLD_POST);
  m.header(header(2));
  m.capture_id(3);
  m.objects().push_back(object("work_table-1", "work_table", pose(0, 0, 0)));
  m.objects().push_back(object("castle-1", "castle", pose(0.1, 0.0, 0.0, 0.3)));
  m.objects().push_back(object("block-1", "block", pose(0.1, 0.0, 0.05)));
  m.manipulated_instance_id("block-1");
  return m;
}

inline RelationState relation_state_a() {
  RelationState s;
  s.relation(RELATION_A);
  s.dof(dof(2, 1, 0));
  ContactPair c;
  c.manipulated_face(1);
  c.environment_instance_id("castle-1");
  c.environment_face(0);
  c.normal_W(vec(0, 0, 1));
  c.overlap_area_m2(0.0036);
  s.contacts().push_back(c);
  s.region().maintaining_W().push_back(vec(1, 0, 0));
  s.region().maintaining_W().push_back(vec(0, 1, 0));
  s.region().detaching_W().push_back(vec(0, 0, 1));
  return s;
}

template <>
inline RelationTransition sample<RelationTransition>() {
  RelationTransition m;
  m.segment_id(2);
  m.header(header(2));
  m.manipulated_instance_id("block-1");
  m.model_id("block");
  m.X_WO_pre(pose(0.5, 0.3, 0.0));
  m.X_WO_post(pose(0.1, 0.0, 0.05));
  m.pre_in_scene(false);
  m.pre().relation(RELATION_S);
  m.pre().dof(dof(3, 0, 0));
  m.post(relation_state_a());
  PathStep s0;
  s0.relation(RELATION_S);
  s0.X_WO(pose(0.1, 0.0, 0.08));
  s0.motion_W(vec(0, 0, -1));
  PathStep s1;
  s1.relation(RELATION_A);
  s1.X_WO(pose(0.1, 0.0, 0.05));
  m.path().push_back(s0);
  m.path().push_back(s1);
  m.status(TRANSITION_OK);
  CorrectedObject castle;
  castle.instance_id("castle-1");
  castle.model_id("castle");
  // Unrotated, so that the poses survive conversions that normalize the quaternion bit for bit.
  castle.X_WO_observed(pose(0.1, 0.0, 0.001));
  castle.X_WO(pose(0.1, 0.0, 0.0));
  castle.placed_in_segment(1);
  FaceContact on_table;
  on_table.face(0);
  on_table.other_instance_id("work_table-1");
  on_table.other_face(5);
  castle.contacts().push_back(on_table);
  CorrectedObject block;
  block.instance_id("block-1");
  block.model_id("block");
  block.X_WO_observed(pose(0.1, 0.0, 0.052));
  block.X_WO(pose(0.1, 0.0, 0.05));
  block.depends_on("castle-1");
  block.placed_in_segment(2);
  FaceContact on_castle;
  on_castle.face(1);
  on_castle.other_instance_id("castle-1");
  on_castle.other_face(0);
  block.contacts().push_back(on_castle);
  m.world().push_back(castle);
  m.world().push_back(block);
  ContactRepair dropped;
  dropped.contact(relation_state_a().contacts()[0]);
  dropped.contact().environment_face(3);
  dropped.added(false);
  dropped.reason("a merlon's side face 2 mm away, not touching");
  m.repairs().push_back(dropped);
  return m;
}

template <>
inline TaskPlan sample<TaskPlan>() {
  TaskPlan m;
  m.segment_id(2);
  m.header(header(2));
  m.status(PLAN_OK);
  m.manipulated_instance_id("block-1");
  m.model_id("block");
  m.goal_relation(RELATION_A);
  m.grasp().grasp_id("top");
  m.grasp().X_OG(pose(0, 0, 0.04));
  m.grasp().opening_m(0.07);
  const TaskModel models[] = {TASK_A_TO_S, TASK_S_TO_S, TASK_S_TO_A};
  const MotionMacro macros[] = {MACRO_MOVE, MACRO_MOVE, MACRO_MOVE_TO_CONTACT};
  for (std::uint32_t i = 0; i < 3; ++i) {
    PlanStep s;
    s.index(i);
    s.task_model(models[i]);
    s.macro(macros[i]);
    s.from_relation(i == 0 ? RELATION_A : RELATION_S);
    s.to_relation(i == 2 ? RELATION_A : RELATION_S);
    s.entry_X_WO(pose(0.1 * i, 0, 0.1));
    s.approach_X_WO(pose(0.1 * i, 0, 0.08));
    s.goal_X_WO(pose(0.1 * i, 0, 0.05));
    s.approach_direction_W(vec(0, 0, -1));
    if (i == 1) {
      s.via_X_WO().push_back(pose(0.0, 0, 0.35));
      s.via_X_WO().push_back(pose(0.1, 0, 0.35));
    }
    s.max_travel_m(0.04);
    m.steps().push_back(s);
  }
  return m;
}

template <>
inline ExecutionResult sample<ExecutionResult>() {
  ExecutionResult m;
  m.segment_id(2);
  m.header(header(2));
  m.manipulated_instance_id("block-1");
  for (std::uint32_t i = 0; i < 3; ++i) {
    StepResult s;
    s.index(i);
    s.status(STEP_SUCCEEDED);
    s.duration_s(0.5);
    if (i == 2) {
      ContactEvent e;
      e.time_s(0.4);
      e.other_instance_id("castle-1");
      e.normal_W(vec(0, 0, 1));
      e.began(true);
      s.contacts().push_back(e);
    }
    m.steps().push_back(s);
  }
  m.expected_relation(RELATION_A);
  m.achieved_relation(RELATION_A);
  m.achieved_dof(dof(2, 1, 0));
  m.final_X_WO(pose(0.1, 0.0, 0.05));
  m.position_error_m(0.0002);
  m.orientation_error_rad(0.001);
  m.verdict(VERDICT_VERIFIED);
  return m;
}

template <>
inline ServiceStatus sample<ServiceStatus>() {
  ServiceStatus m;
  m.service("planner");
  m.host("localhost");
  m.pid(1234);
  m.header(header(0, ""));
  m.implementation("");
  m.state(SERVICE_RUNNING);
  m.uptime_ns(5'000'000'000ULL);
  m.received(10);
  m.published(9);
  m.dropped_invalid(1);
  m.last_error("world model: objects[0].X_WO.orientation: not a unit quaternion (norm 0.5)");
  m.last_error_stamp_ns(4'000'000'000ULL);
  return m;
}

}  // namespace apo::msg::testing

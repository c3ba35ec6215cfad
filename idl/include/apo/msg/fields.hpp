#pragma once

/// One list of fields per message struct, visited as (name, member reference). The JSON codecs
/// are written once over these lists instead of once per type. M may be const or non-const.

#include <concepts>
#include <type_traits>

#include "apo/msg/types.hpp"

namespace apo::msg {

template <class M, class T>
concept Is = std::same_as<std::remove_const_t<M>, T>;

template <class M, class F>
requires Is<M, Header>
void for_each_field(M& m, F&& f) {
  f("stamp_ns", m.stamp_ns());
  f("sequence_number", m.sequence_number());
  f("frame_id", m.frame_id());
  f("segment_id", m.segment_id());
}

template <class M, class F>
requires Is<M, Vector3>
void for_each_field(M& m, F&& f) {
  f("x", m.x());
  f("y", m.y());
  f("z", m.z());
}

template <class M, class F>
requires Is<M, Quaternion>
void for_each_field(M& m, F&& f) {
  f("w", m.w());
  f("x", m.x());
  f("y", m.y());
  f("z", m.z());
}

template <class M, class F>
requires Is<M, Pose>
void for_each_field(M& m, F&& f) {
  f("position", m.position());
  f("orientation", m.orientation());
}

template <class M, class F>
requires Is<M, DofTriple>
void for_each_field(M& m, F&& f) {
  f("maintaining", m.maintaining());
  f("detaching", m.detaching());
  f("constraining", m.constraining());
}

template <class M, class F>
requires Is<M, Image>
void for_each_field(M& m, F&& f) {
  f("header", m.header());
  f("frame_index", m.frame_index());
  f("width", m.width());
  f("height", m.height());
  f("step", m.step());
  f("encoding", m.encoding());
  f("data", m.data());
}

template <class M, class F>
requires Is<M, CameraIntrinsics>
void for_each_field(M& m, F&& f) {
  f("width", m.width());
  f("height", m.height());
  f("fx", m.fx());
  f("fy", m.fy());
  f("cx", m.cx());
  f("cy", m.cy());
}

template <class M, class F>
requires Is<M, CaptureRequest>
void for_each_field(M& m, F&& f) {
  f("header", m.header());
  f("capture_id", m.capture_id());
  f("purpose", m.purpose());
}

template <class M, class F>
requires Is<M, RangeImage>
void for_each_field(M& m, F&& f) {
  f("header", m.header());
  f("capture_id", m.capture_id());
  f("purpose", m.purpose());
  f("intrinsics", m.intrinsics());
  f("X_WS", m.X_WS());
  f("min_depth_m", m.min_depth_m());
  f("max_depth_m", m.max_depth_m());
  f("depth_m", m.depth_m());
}

template <class M, class F>
requires Is<M, SegmentEvent>
void for_each_field(M& m, F&& f) {
  f("segment_id", m.segment_id());
  f("header", m.header());
  f("kind", m.kind());
  f("first_frame", m.first_frame());
  f("last_frame", m.last_frame());
  f("start_stamp_ns", m.start_stamp_ns());
  f("end_stamp_ns", m.end_stamp_ns());
  f("motion_measure", m.motion_measure());
  f("peak_motion_measure", m.peak_motion_measure());
}

template <class M, class F>
requires Is<M, ObjectInstance>
void for_each_field(M& m, F&& f) {
  f("instance_id", m.instance_id());
  f("model_id", m.model_id());
  f("X_WO", m.X_WO());
  f("fit_rms_m", m.fit_rms_m());
  f("fit_inlier_ratio", m.fit_inlier_ratio());
  f("observed", m.observed());
}

template <class M, class F>
requires Is<M, WorldModel>
void for_each_field(M& m, F&& f) {
  f("segment_id", m.segment_id());
  f("phase", m.phase());
  f("header", m.header());
  f("capture_id", m.capture_id());
  f("objects", m.objects());
  f("manipulated_instance_id", m.manipulated_instance_id());
}

template <class M, class F>
requires Is<M, ContactPair>
void for_each_field(M& m, F&& f) {
  f("manipulated_face", m.manipulated_face());
  f("environment_instance_id", m.environment_instance_id());
  f("environment_face", m.environment_face());
  f("normal_W", m.normal_W());
  f("overlap_area_m2", m.overlap_area_m2());
}

template <class M, class F>
requires Is<M, AdmissibleRegion>
void for_each_field(M& m, F&& f) {
  f("maintaining_W", m.maintaining_W());
  f("detaching_W", m.detaching_W());
  f("constraining_W", m.constraining_W());
}

template <class M, class F>
requires Is<M, RelationState>
void for_each_field(M& m, F&& f) {
  f("relation", m.relation());
  f("dof", m.dof());
  f("contacts", m.contacts());
  f("region", m.region());
}

template <class M, class F>
requires Is<M, PathStep>
void for_each_field(M& m, F&& f) {
  f("relation", m.relation());
  f("X_WO", m.X_WO());
  f("motion_W", m.motion_W());
}

template <class M, class F>
requires Is<M, FaceContact>
void for_each_field(M& m, F&& f) {
  f("face", m.face());
  f("other_instance_id", m.other_instance_id());
  f("other_face", m.other_face());
}

template <class M, class F>
requires Is<M, CorrectedObject>
void for_each_field(M& m, F&& f) {
  f("instance_id", m.instance_id());
  f("model_id", m.model_id());
  f("X_WO_observed", m.X_WO_observed());
  f("X_WO", m.X_WO());
  f("depends_on", m.depends_on());
  f("placed_in_segment", m.placed_in_segment());
  f("contacts", m.contacts());
}

template <class M, class F>
requires Is<M, ContactRepair>
void for_each_field(M& m, F&& f) {
  f("contact", m.contact());
  f("added", m.added());
  f("reason", m.reason());
}

template <class M, class F>
requires Is<M, RelationTransition>
void for_each_field(M& m, F&& f) {
  f("segment_id", m.segment_id());
  f("header", m.header());
  f("manipulated_instance_id", m.manipulated_instance_id());
  f("model_id", m.model_id());
  f("X_WO_pre", m.X_WO_pre());
  f("X_WO_post", m.X_WO_post());
  f("pre_in_scene", m.pre_in_scene());
  f("pre", m.pre());
  f("post", m.post());
  f("path", m.path());
  f("status", m.status());
  f("reason", m.reason());
  f("world", m.world());
  f("repairs", m.repairs());
}

template <class M, class F>
requires Is<M, Grasp>
void for_each_field(M& m, F&& f) {
  f("grasp_id", m.grasp_id());
  f("X_OG", m.X_OG());
  f("opening_m", m.opening_m());
}

template <class M, class F>
requires Is<M, PlanStep>
void for_each_field(M& m, F&& f) {
  f("index", m.index());
  f("task_model", m.task_model());
  f("macro", m.macro());
  f("from_relation", m.from_relation());
  f("to_relation", m.to_relation());
  f("entry_X_WO", m.entry_X_WO());
  f("approach_X_WO", m.approach_X_WO());
  f("goal_X_WO", m.goal_X_WO());
  f("approach_direction_W", m.approach_direction_W());
  f("via_X_WO", m.via_X_WO());
  f("max_travel_m", m.max_travel_m());
}

template <class M, class F>
requires Is<M, TaskPlan>
void for_each_field(M& m, F&& f) {
  f("segment_id", m.segment_id());
  f("header", m.header());
  f("status", m.status());
  f("reason", m.reason());
  f("manipulated_instance_id", m.manipulated_instance_id());
  f("model_id", m.model_id());
  f("goal_relation", m.goal_relation());
  f("grasp", m.grasp());
  f("steps", m.steps());
}

template <class M, class F>
requires Is<M, ContactEvent>
void for_each_field(M& m, F&& f) {
  f("time_s", m.time_s());
  f("other_instance_id", m.other_instance_id());
  f("normal_W", m.normal_W());
  f("began", m.began());
}

template <class M, class F>
requires Is<M, StepResult>
void for_each_field(M& m, F&& f) {
  f("index", m.index());
  f("status", m.status());
  f("reason", m.reason());
  f("duration_s", m.duration_s());
  f("contacts", m.contacts());
}

template <class M, class F>
requires Is<M, ExecutionResult>
void for_each_field(M& m, F&& f) {
  f("segment_id", m.segment_id());
  f("header", m.header());
  f("manipulated_instance_id", m.manipulated_instance_id());
  f("steps", m.steps());
  f("expected_relation", m.expected_relation());
  f("achieved_relation", m.achieved_relation());
  f("achieved_dof", m.achieved_dof());
  f("final_X_WO", m.final_X_WO());
  f("position_error_m", m.position_error_m());
  f("orientation_error_rad", m.orientation_error_rad());
  f("verdict", m.verdict());
  f("reason", m.reason());
}

template <class M, class F>
requires Is<M, ServiceStatus>
void for_each_field(M& m, F&& f) {
  f("service", m.service());
  f("host", m.host());
  f("pid", m.pid());
  f("header", m.header());
  f("implementation", m.implementation());
  f("state", m.state());
  f("uptime_ns", m.uptime_ns());
  f("received", m.received());
  f("published", m.published());
  f("dropped_invalid", m.dropped_invalid());
  f("last_error", m.last_error());
  f("last_error_stamp_ns", m.last_error_stamp_ns());
}

/// True for every struct that has a field list.
template <class T>
concept Struct = requires(T& t) {
  for_each_field(t, [](const char*, auto&) {});
};

}  // namespace apo::msg

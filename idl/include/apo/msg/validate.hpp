#pragma once

/// Validators for every message type: sizes within the limits below, finite numbers, unit
/// quaternions, enums in range, keys consistent with headers. Fast DDS does not enforce IDL bounds,
/// so every reader validates what it takes and drops (and counts) what fails.

#include <cstddef>
#include <cstdint>
#include <string>

#include "apo/msg/types.hpp"

namespace apo::msg {

/// Limits shared by writers and readers.
struct Limits {
  static constexpr std::size_t kMaxIdLength = 64;  // instance, model, grasp, service ids
  static constexpr std::size_t kMaxFrameIdLength = 64;
  static constexpr std::size_t kMaxHostLength = 255;
  static constexpr std::size_t kMaxTextLength = 1024;   // reasons, errors
  static constexpr std::uint32_t kMaxImageSide = 8192;  // pixels
  static constexpr std::size_t kMaxObjects = 256;
  static constexpr std::size_t kMaxContacts = 256;
  static constexpr std::size_t kMaxRegionDirections = 64;
  static constexpr std::size_t kMaxPathSteps = 32;
  static constexpr std::size_t kMaxRepairs = 256;  // contact repairs of one transition
  static constexpr std::size_t kMaxPlanSteps = 64;
  static constexpr std::size_t kMaxViaPoints = 16;
  static constexpr std::size_t kMaxContactEvents = 1024;
  static constexpr double kUnitTolerance = 1e-3;  // |q| and |n| within 1 +- this
};

/// What is wrong with a message, naming the field ("objects[2].X_WO.orientation: not a unit
/// quaternion (norm 0.5)"); ok() when nothing is.
struct Validation {
  std::string error;
  bool ok() const { return error.empty(); }
};

Validation validate(const Image& m);
Validation validate(const RangeImage& m);
Validation validate(const CaptureRequest& m);
Validation validate(const SegmentEvent& m);
Validation validate(const WorldModel& m);
Validation validate(const RelationTransition& m);
Validation validate(const TaskPlan& m);
Validation validate(const ExecutionResult& m);
Validation validate(const ServiceStatus& m);
Validation validate(const Pose& m);

/// True if a range pixel holds a return: a depth within [min_depth_m, max_depth_m]. NaN, +-inf
/// and negative values are "no return" by contract; validate() does not scan pixels.
inline bool is_return(float depth_m, const RangeImage& m) {
  return depth_m >= m.min_depth_m() && depth_m <= m.max_depth_m();
}

}  // namespace apo::msg

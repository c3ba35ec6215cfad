#pragma once

/// Names of the IDL enumerators as they appear in JSON and logs ("E", "S-to-A", "move-to-contact"),
/// and range checks: a deserialized enum can hold any 32-bit value, so every reader checks it.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "apo/msg/types.hpp"

namespace apo::msg {

template <class E>
struct EnumNames;

template <>
struct EnumNames<Relation> {
  static constexpr std::array<std::string_view, 10> kNames{"S", "A", "B", "C", "D",
                                                           "E", "F", "G", "H", "I"};
};
template <>
struct EnumNames<PixelEncoding> {
  static constexpr std::array<std::string_view, 1> kNames{"mono8"};
};
template <>
struct EnumNames<CapturePurpose> {
  static constexpr std::array<std::string_view, 2> kNames{"initial", "post_segment"};
};
template <>
struct EnumNames<SegmentEventKind> {
  static constexpr std::array<std::string_view, 3> kNames{"task_started", "task_ended",
                                                          "scene_stable"};
};
template <>
struct EnumNames<WorldPhase> {
  static constexpr std::array<std::string_view, 2> kNames{"pre", "post"};
};
template <>
struct EnumNames<TransitionStatus> {
  static constexpr std::array<std::string_view, 2> kNames{"ok", "failed"};
};
template <>
struct EnumNames<TaskModel> {
  static constexpr std::array<std::string_view, 15> kNames{
      "S-to-A", "S-to-B", "A-to-B", "A-to-C", "B-to-D", "S-to-E", "A-to-E", "B-to-E",
      "C-to-E", "D-to-E", "C-to-F", "D-to-G", "E-to-H", "A-to-S", "S-to-S"};
};
template <>
struct EnumNames<MotionMacro> {
  static constexpr std::array<std::string_view, 4> kNames{"move", "move-to-contact",
                                                          "insert-between", "insert-into"};
};
template <>
struct EnumNames<PlanStatus> {
  static constexpr std::array<std::string_view, 2> kNames{"ok", "failed"};
};
template <>
struct EnumNames<StepStatus> {
  static constexpr std::array<std::string_view, 3> kNames{"succeeded", "failed", "not_run"};
};
template <>
struct EnumNames<Verdict> {
  static constexpr std::array<std::string_view, 3> kNames{"verified", "failed", "rejected"};
};
template <>
struct EnumNames<ServiceState> {
  static constexpr std::array<std::string_view, 4> kNames{"starting", "running", "degraded",
                                                          "stopping"};
};

template <class E>
concept NamedEnum = requires {
  EnumNames<E>::kNames;
};

/// True if e is one of the enumerators declared in the IDL.
template <NamedEnum E>
constexpr bool in_range(E e) {
  return static_cast<std::uint32_t>(e) < EnumNames<E>::kNames.size();
}

/// The enumerator's JSON name; "<invalid N>"-free: out-of-range values give an empty view.
template <NamedEnum E>
constexpr std::string_view to_string(E e) {
  return in_range(e) ? EnumNames<E>::kNames[static_cast<std::uint32_t>(e)] : std::string_view{};
}

/// The enumerator named `name`, if any.
template <NamedEnum E>
constexpr std::optional<E> enum_from_string(std::string_view name) {
  const auto& names = EnumNames<E>::kNames;
  for (std::uint32_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) {
      return static_cast<E>(i);
    }
  }
  return std::nullopt;
}

}  // namespace apo::msg

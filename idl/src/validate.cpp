#include "apo/msg/validate.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>

#include "apo/msg/enums.hpp"

namespace apo::msg {
namespace {

// Thrown inside this file only; validate() turns it into a Validation.
struct Invalid {
  std::string error;
};

// The field path under check ("steps[3].goal_X_WO"), a chain of nodes on the stack that is
// turned into text only when a check fails, so validating a valid message allocates nothing.
// A Path must not outlive the Path it was derived from.
class Path {
 public:
  Path() = default;
  Path operator/(const char* field) const { return Path(this, field, kNoIndex); }
  Path operator[](std::size_t i) const { return Path(this, nullptr, i); }
  /// `field[i]` in one node, for paths kept in a variable.
  Path at(const char* field, std::size_t i) const { return Path(this, field, i); }

  [[noreturn]] void fail(const std::string& what) const {
    const std::string path = str();
    throw Invalid{path.empty() ? what : path + ": " + what};
  }
  void require(bool condition, const char* what) const {
    if (!condition) {
      fail(what);
    }
  }
  template <class F>
  void require(bool condition, F&& describe) const {
    if (!condition) {
      fail(describe());
    }
  }

 private:
  static constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);
  Path(const Path* parent, const char* field, std::size_t index)
      : parent_(parent), field_(field), index_(index) {}

  std::string str() const {
    std::string head = parent_ != nullptr ? parent_->str() : std::string();
    if (field_ != nullptr) {
      head += head.empty() ? "" : ".";
      head += field_;
    }
    if (index_ != kNoIndex) {
      head += "[" + std::to_string(index_) + "]";
    }
    return head;
  }

  const Path* parent_ = nullptr;
  const char* field_ = nullptr;
  std::size_t index_ = kNoIndex;
};

std::string num(double v) { return std::to_string(v); }

void check_finite(double v, const Path& p) { p.require(std::isfinite(v), "not finite"); }

void check_non_negative(double v, const Path& p) {
  check_finite(v, p);
  p.require(v >= 0.0, [&] { return "negative (" + num(v) + ")"; });
}

void check_text(const std::string& s, std::size_t max, const Path& p) {
  p.require(s.size() <= max, [&] {
    return "longer than " + std::to_string(max) + " chars (" + std::to_string(s.size()) + ")";
  });
}

void check_id(const std::string& s, const Path& p) {
  p.require(!s.empty(), "empty");
  check_text(s, Limits::kMaxIdLength, p);
}

template <NamedEnum E>
void check_enum(E e, const Path& p) {
  p.require(in_range(e), [&] {
    return "enum value " + std::to_string(static_cast<std::uint32_t>(e)) + " out of range";
  });
}

template <class V>
void check_size(const V& v, std::size_t max, const Path& p) {
  p.require(v.size() <= max, [&] {
    return "more than " + std::to_string(max) + " elements (" + std::to_string(v.size()) + ")";
  });
}

void check(const Header& h, const Path& p) {
  check_text(h.frame_id(), Limits::kMaxFrameIdLength, p / "frame_id");
}

void check(const Vector3& v, const Path& p) {
  check_finite(v.x(), p / "x");
  check_finite(v.y(), p / "y");
  check_finite(v.z(), p / "z");
}

void check_unit(const Vector3& v, const Path& p) {
  check(v, p);
  const double n = std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  p.require(std::abs(n - 1.0) <= Limits::kUnitTolerance,
            [&] { return "not a unit vector (norm " + num(n) + ")"; });
}

void check_unit_or_zero(const Vector3& v, const Path& p) {
  check(v, p);
  const double n = std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  p.require(n == 0.0 || std::abs(n - 1.0) <= Limits::kUnitTolerance,
            [&] { return "neither zero nor a unit vector (norm " + num(n) + ")"; });
}

void check(const Pose& pose, const Path& p) {
  check(pose.position(), p / "position");
  const Quaternion& q = pose.orientation();
  const Path pq = p / "orientation";
  check_finite(q.w(), pq / "w");
  check_finite(q.x(), pq / "x");
  check_finite(q.y(), pq / "y");
  check_finite(q.z(), pq / "z");
  const double n = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  pq.require(std::abs(n - 1.0) <= Limits::kUnitTolerance,
             [&] { return "not a unit quaternion (norm " + num(n) + ")"; });
}

void check(const DofTriple& d, const Path& p) {
  const int sum = d.maintaining() + d.detaching() + d.constraining();
  p.require(d.maintaining() <= 3 && d.detaching() <= 3 && d.constraining() <= 3 && sum == 3, [&] {
    return "DOF triple " + std::to_string(d.maintaining()) + std::to_string(d.detaching()) +
           std::to_string(d.constraining()) + " does not sum to 3";
  });
}

void check_key(std::uint64_t key, const Header& h, const Path& p) {
  p.require(key == h.segment_id(), [&] {
    return "segment_id " + std::to_string(key) + " differs from header.segment_id " +
           std::to_string(h.segment_id());
  });
  p.require(key >= 1, "segment_id must be >= 1");
}

void check(const CameraIntrinsics& k, const Path& p) {
  p.require(k.width() >= 1 && k.width() <= Limits::kMaxImageSide,
            [&] { return "width " + std::to_string(k.width()) + " out of range"; });
  p.require(k.height() >= 1 && k.height() <= Limits::kMaxImageSide,
            [&] { return "height " + std::to_string(k.height()) + " out of range"; });
  check_finite(k.fx(), p / "fx");
  check_finite(k.fy(), p / "fy");
  check_finite(k.cx(), p / "cx");
  check_finite(k.cy(), p / "cy");
  (p / "fx").require(k.fx() > 0.0, "not positive");
  (p / "fy").require(k.fy() > 0.0, "not positive");
}

void check(const ContactPair& c, const Path& p) {
  check_id(c.environment_instance_id(), p / "environment_instance_id");
  check_unit(c.normal_W(), p / "normal_W");
  check_non_negative(c.overlap_area_m2(), p / "overlap_area_m2");
}

void check_directions(const std::vector<Vector3>& v, const Path& p) {
  check_size(v, Limits::kMaxRegionDirections, p);
  for (std::size_t i = 0; i < v.size(); ++i) {
    check_unit(v[i], p[i]);
  }
}

void check(const RelationState& s, const Path& p) {
  check_enum(s.relation(), p / "relation");
  check(s.dof(), p / "dof");
  check_size(s.contacts(), Limits::kMaxContacts, p / "contacts");
  for (std::size_t i = 0; i < s.contacts().size(); ++i) {
    check(s.contacts()[i], p.at("contacts", i));
  }
  check_directions(s.region().maintaining_W(), p / "region" / "maintaining_W");
  check_directions(s.region().detaching_W(), p / "region" / "detaching_W");
  check_directions(s.region().constraining_W(), p / "region" / "constraining_W");
}

void check(const CorrectedObject& o, const Path& p) {
  check_id(o.instance_id(), p / "instance_id");
  check_id(o.model_id(), p / "model_id");
  check(o.X_WO_observed(), p / "X_WO_observed");
  check(o.X_WO(), p / "X_WO");
  check_text(o.depends_on(), Limits::kMaxIdLength, p / "depends_on");
  (p / "depends_on").require(o.depends_on() != o.instance_id(), "depends on itself");
  check_size(o.contacts(), Limits::kMaxContacts, p / "contacts");
  for (std::size_t i = 0; i < o.contacts().size(); ++i) {
    check_id(o.contacts()[i].other_instance_id(), p.at("contacts", i) / "other_instance_id");
  }
}

void check(const ContactRepair& r, const Path& p) {
  check(r.contact(), p / "contact");
  check_text(r.reason(), Limits::kMaxTextLength, p / "reason");
}

void check(const Grasp& g, const Path& p) {
  check_text(g.grasp_id(), Limits::kMaxIdLength, p / "grasp_id");
  check(g.X_OG(), p / "X_OG");
  check_non_negative(g.opening_m(), p / "opening_m");
}

void check(const PlanStep& s, std::size_t position, const Path& p) {
  (p / "index").require(s.index() == position, [&] {
    return "index " + std::to_string(s.index()) + " at position " + std::to_string(position);
  });
  check_enum(s.task_model(), p / "task_model");
  check_enum(s.macro(), p / "macro");
  check_enum(s.from_relation(), p / "from_relation");
  check_enum(s.to_relation(), p / "to_relation");
  check(s.entry_X_WO(), p / "entry_X_WO");
  check(s.approach_X_WO(), p / "approach_X_WO");
  check(s.goal_X_WO(), p / "goal_X_WO");
  check_unit_or_zero(s.approach_direction_W(), p / "approach_direction_W");
  check_size(s.via_X_WO(), Limits::kMaxViaPoints, p / "via_X_WO");
  for (std::size_t i = 0; i < s.via_X_WO().size(); ++i) {
    check(s.via_X_WO()[i], p.at("via_X_WO", i));
  }
  check_non_negative(s.max_travel_m(), p / "max_travel_m");
}

void check(const StepResult& s, const Path& p) {
  check_enum(s.status(), p / "status");
  check_text(s.reason(), Limits::kMaxTextLength, p / "reason");
  check_non_negative(s.duration_s(), p / "duration_s");
  check_size(s.contacts(), Limits::kMaxContactEvents, p / "contacts");
  for (std::size_t i = 0; i < s.contacts().size(); ++i) {
    const ContactEvent& e = s.contacts()[i];
    const Path pe = p.at("contacts", i);
    check_non_negative(e.time_s(), pe / "time_s");
    check_id(e.other_instance_id(), pe / "other_instance_id");
    check_unit_or_zero(e.normal_W(), pe / "normal_W");
  }
}

template <class F>
Validation run(F&& f) {
  try {
    f();
    return {};
  } catch (const Invalid& e) {
    return {e.error};
  }
}

}  // namespace

Validation validate(const Pose& m) {
  return run([&] { check(m, Path()); });
}

Validation validate(const Image& m) {
  return run([&] {
    const Path p;
    check(m.header(), p / "header");
    check_enum(m.encoding(), p / "encoding");
    (p / "width").require(m.width() >= 1 && m.width() <= Limits::kMaxImageSide, [&] {
      return "out of range (" + std::to_string(m.width()) + ")";
    });
    (p / "height").require(m.height() >= 1 && m.height() <= Limits::kMaxImageSide, [&] {
      return "out of range (" + std::to_string(m.height()) + ")";
    });
    const std::uint32_t bytes_per_pixel = 1;  // mono8 is the only encoding
    (p / "step").require(m.step() >= m.width() * bytes_per_pixel, [&] {
      return "step " + std::to_string(m.step()) + " shorter than a row of " +
             std::to_string(m.width() * bytes_per_pixel) + " bytes";
    });
    const std::uint64_t expected = std::uint64_t{m.step()} * m.height();
    (p / "data").require(m.data().size() == expected, [&] {
      return "size " + std::to_string(m.data().size()) +
             " != step * height = " + std::to_string(expected);
    });
  });
}

Validation validate(const RangeImage& m) {
  return run([&] {
    const Path p;
    check(m.header(), p / "header");
    check_enum(m.purpose(), p / "purpose");
    check(m.intrinsics(), p / "intrinsics");
    check(m.X_WS(), p / "X_WS");
    check_non_negative(m.min_depth_m(), p / "min_depth_m");
    check_finite(m.max_depth_m(), p / "max_depth_m");
    (p / "max_depth_m").require(m.max_depth_m() > m.min_depth_m(), "not above min_depth_m");
    const std::uint64_t expected = std::uint64_t{m.intrinsics().width()} * m.intrinsics().height();
    (p / "depth_m").require(m.depth_m().size() == expected, [&] {
      return "size " + std::to_string(m.depth_m().size()) +
             " != width * height = " + std::to_string(expected);
    });
    // Pixel values are not scanned: any value outside [min_depth_m, max_depth_m] (NaN, +-inf,
    // negative) means "no return" by contract (sensor.idl), which consumers handle per pixel
    // anyway; a scan here would cost ~100 us per 1.2 MB image on every reader.
  });
}

Validation validate(const CaptureRequest& m) {
  return run([&] {
    const Path p;
    check(m.header(), p / "header");
    check_enum(m.purpose(), p / "purpose");
    if (m.purpose() == CAPTURE_POST_SEGMENT) {
      (p / "header" / "segment_id")
          .require(m.header().segment_id() >= 1, "a post-segment capture needs a segment id");
    }
  });
}

Validation validate(const SegmentEvent& m) {
  return run([&] {
    const Path p;
    check_key(m.segment_id(), m.header(), p / "segment_id");
    check(m.header(), p / "header");
    check_enum(m.kind(), p / "kind");
    for (const auto& [value, name] : {std::pair{m.motion_measure(), "motion_measure"},
                                      std::pair{m.peak_motion_measure(), "peak_motion_measure"}}) {
      check_finite(value, p / name);
      (p / name).require(value >= 0.0f && value <= 1.0f,
                         [&, v = value] { return "outside [0, 1] (" + num(v) + ")"; });
    }
    if (m.kind() != SEGMENT_TASK_STARTED) {
      (p / "last_frame").require(m.last_frame() >= m.first_frame(), "before first_frame");
      (p / "end_stamp_ns").require(m.end_stamp_ns() >= m.start_stamp_ns(), "before start");
    }
  });
}

Validation validate(const WorldModel& m) {
  return run([&] {
    const Path p;
    check_key(m.segment_id(), m.header(), p / "segment_id");
    check(m.header(), p / "header");
    check_enum(m.phase(), p / "phase");
    check_size(m.objects(), Limits::kMaxObjects, p / "objects");
    std::set<std::string> ids;
    for (std::size_t i = 0; i < m.objects().size(); ++i) {
      const ObjectInstance& o = m.objects()[i];
      const Path po = p.at("objects", i);
      check_id(o.instance_id(), po / "instance_id");
      check_id(o.model_id(), po / "model_id");
      check(o.X_WO(), po / "X_WO");
      check_non_negative(o.fit_rms_m(), po / "fit_rms_m");
      check_finite(o.fit_inlier_ratio(), po / "fit_inlier_ratio");
      (po / "fit_inlier_ratio")
          .require(o.fit_inlier_ratio() >= 0.0 && o.fit_inlier_ratio() <= 1.0, "outside [0, 1]");
      (po / "instance_id").require(ids.insert(o.instance_id()).second, "duplicate instance id");
    }
    const std::string& manipulated = m.manipulated_instance_id();
    check_text(manipulated, Limits::kMaxIdLength, p / "manipulated_instance_id");
    (p / "manipulated_instance_id")
        .require(manipulated.empty() || ids.count(manipulated) == 1,
                 [&] { return "'" + manipulated + "' is not among the objects"; });
  });
}

Validation validate(const RelationTransition& m) {
  return run([&] {
    const Path p;
    check_key(m.segment_id(), m.header(), p / "segment_id");
    check(m.header(), p / "header");
    check_enum(m.status(), p / "status");
    check_text(m.reason(), Limits::kMaxTextLength, p / "reason");
    const bool ok = m.status() == TRANSITION_OK;
    if (ok) {
      check_id(m.manipulated_instance_id(), p / "manipulated_instance_id");
      check_id(m.model_id(), p / "model_id");
    } else {
      // A failed transition may not know the object (e.g. none was marked as moved).
      (p / "reason").require(!m.reason().empty(), "a failed transition must say why");
      check_text(m.manipulated_instance_id(), Limits::kMaxIdLength, p / "manipulated_instance_id");
      check_text(m.model_id(), Limits::kMaxIdLength, p / "model_id");
    }
    check(m.X_WO_pre(), p / "X_WO_pre");
    check(m.X_WO_post(), p / "X_WO_post");
    check(m.pre(), p / "pre");
    check(m.post(), p / "post");
    check_size(m.path(), Limits::kMaxPathSteps, p / "path");
    for (std::size_t i = 0; i < m.path().size(); ++i) {
      const PathStep& s = m.path()[i];
      check_enum(s.relation(), p.at("path", i) / "relation");
      check(s.X_WO(), p.at("path", i) / "X_WO");
      check_unit_or_zero(s.motion_W(), p.at("path", i) / "motion_W");
    }
    // A failed transition's path (if any) is what was found before it failed.
    if (ok && !m.path().empty()) {
      (p / "path")
          .require(m.path().front().relation() == m.pre().relation(),
                   "does not start at the pre relation");
      (p / "path")
          .require(m.path().back().relation() == m.post().relation(),
                   "does not end at the post relation");
    }
    check_size(m.world(), Limits::kMaxObjects, p / "world");
    std::set<std::string> ids;
    for (std::size_t i = 0; i < m.world().size(); ++i) {
      const Path pw = p.at("world", i);
      check(m.world()[i], pw);
      (pw / "instance_id")
          .require(ids.insert(m.world()[i].instance_id()).second, "duplicate instance id");
    }
    check_size(m.repairs(), Limits::kMaxRepairs, p / "repairs");
    for (std::size_t i = 0; i < m.repairs().size(); ++i) {
      check(m.repairs()[i], p.at("repairs", i));
    }
  });
}

Validation validate(const TaskPlan& m) {
  return run([&] {
    const Path p;
    check_key(m.segment_id(), m.header(), p / "segment_id");
    check(m.header(), p / "header");
    check_enum(m.status(), p / "status");
    check_text(m.reason(), Limits::kMaxTextLength, p / "reason");
    check_enum(m.goal_relation(), p / "goal_relation");
    check_size(m.steps(), Limits::kMaxPlanSteps, p / "steps");
    if (m.status() == PLAN_OK) {
      check_id(m.manipulated_instance_id(), p / "manipulated_instance_id");
      check_id(m.model_id(), p / "model_id");
      check(m.grasp(), p / "grasp");
      (p / "steps").require(!m.steps().empty(), "a successful plan has no steps");
    } else {
      (p / "reason").require(!m.reason().empty(), "a failed plan must say why");
    }
    for (std::size_t i = 0; i < m.steps().size(); ++i) {
      check(m.steps()[i], i, p.at("steps", i));
    }
  });
}

Validation validate(const ExecutionResult& m) {
  return run([&] {
    const Path p;
    check_key(m.segment_id(), m.header(), p / "segment_id");
    check(m.header(), p / "header");
    check_text(m.manipulated_instance_id(), Limits::kMaxIdLength, p / "manipulated_instance_id");
    check_size(m.steps(), Limits::kMaxPlanSteps, p / "steps");
    for (std::size_t i = 0; i < m.steps().size(); ++i) {
      check(m.steps()[i], p.at("steps", i));
    }
    check_enum(m.expected_relation(), p / "expected_relation");
    check_enum(m.achieved_relation(), p / "achieved_relation");
    check(m.achieved_dof(), p / "achieved_dof");
    check(m.final_X_WO(), p / "final_X_WO");
    check_non_negative(m.position_error_m(), p / "position_error_m");
    check_non_negative(m.orientation_error_rad(), p / "orientation_error_rad");
    check_enum(m.verdict(), p / "verdict");
    check_text(m.reason(), Limits::kMaxTextLength, p / "reason");
    if (m.verdict() != VERDICT_VERIFIED) {
      (p / "reason").require(!m.reason().empty(), "a failed or rejected result must say why");
    }
  });
}

Validation validate(const ServiceStatus& m) {
  return run([&] {
    const Path p;
    check_id(m.service(), p / "service");
    check_text(m.host(), Limits::kMaxHostLength, p / "host");
    (p / "pid").require(m.pid() > 0, "not positive");
    check(m.header(), p / "header");
    check_text(m.implementation(), Limits::kMaxIdLength, p / "implementation");
    check_enum(m.state(), p / "state");
    check_text(m.last_error(), Limits::kMaxTextLength, p / "last_error");
  });
}

}  // namespace apo::msg

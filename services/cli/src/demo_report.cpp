#include "demo_report.hpp"

#include <algorithm>
#include <cstdio>
#include <set>
#include <sstream>

#include "apo/common/params.hpp"
#include "apo/dds/conversions.hpp"
#include "apo/msg/enums.hpp"

namespace apo::cli {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// The segmenter's boundaries should be within this many frames of the truth (issue 4).
constexpr double kFrameTolerance = 2.0;

std::string fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", digits, value);
  return text;
}

std::string mm_deg(const PoseError& e) {
  return fixed(e.translation_m * 1e3, 2) + " mm, " + fixed(e.rotation_rad * kRadToDeg, 2) + "°";
}

nlohmann::json error_json(const PoseError& e) {
  return {{"position_error_m", e.translation_m}, {"orientation_error_rad", e.rotation_rad}};
}

std::string path_letters(const msg::RelationTransition& t) {
  std::string s;
  for (const msg::PathStep& step : t.path()) {
    s += std::string(msg::to_string(step.relation()));
  }
  return s;
}

std::string spaced(const std::string& letters) {
  std::string s;
  for (const char c : letters) {
    if (!s.empty()) {
      s += ' ';
    }
    s += c;
  }
  return s;
}

bool failed(const msg::RelationTransition& t) { return t.status() == msg::TRANSITION_FAILED; }

// "dropped contact 3 on castle-1.7: <reason>"
std::string repair_text(const msg::ContactRepair& r) {
  return std::string(r.added() ? "added" : "dropped") + " contact " +
         std::to_string(r.contact().manipulated_face()) + " on " +
         r.contact().environment_instance_id() + "." +
         std::to_string(r.contact().environment_face()) +
         (r.reason().empty() ? std::string() : ": " + r.reason());
}

const msg::ObjectInstance* find_object(const msg::WorldModel& world, const std::string& id) {
  for (const msg::ObjectInstance& o : world.objects()) {
    if (o.instance_id() == id) {
      return &o;
    }
  }
  return nullptr;
}

}  // namespace

Truth load_truth(const std::filesystem::path& file) {
  const nlohmann::json j = load_json_file(file);
  ParamReader reader(j, file.string());
  Truth truth;
  reader.require("scenario", truth.scenario);
  reader.require("frame_rate_hz", truth.frame_rate_hz);
  reader.require("duration_s", truth.duration_s);
  for (ParamReader task : reader.require_array("tasks")) {
    TruthTask t;
    task.require("segment_id", t.segment_id);
    task.require("instance_id", t.instance_id);
    task.require("model_id", t.model_id);
    task.require("first_frame", t.first_frame);
    task.require("last_frame", t.last_frame);
    task.read("expected_path", t.expected_path);
    ParamReader pre = task.require_object("X_WO_pre");
    ParamReader post = task.require_object("X_WO_post");
    t.X_WO_pre = read_pose(pre);
    t.X_WO_post = read_pose(post);
    truth.tasks.push_back(std::move(t));
  }
  if (truth.frame_rate_hz <= 0.0) {
    reader.fail("frame_rate_hz", "must be positive");
  }
  return truth;
}

DemoTracker::DemoTracker(const ModelLibrary& models, double time_scale,
                         RecognitionTolerance tolerance)
    : models_(models), time_scale_(time_scale), tolerance_(tolerance) {}

void DemoTracker::set_truth(Truth truth) {
  truth_ = std::move(truth);
  for (const TruthTask& t : truth_->tasks) {
    records_.try_emplace(t.segment_id);
  }
}

void DemoTracker::on_event(const msg::SegmentEvent& m) {
  Record& r = records_[m.segment_id()];
  switch (m.kind()) {
    case msg::SEGMENT_TASK_STARTED:
      r.started = m;
      break;
    case msg::SEGMENT_TASK_ENDED:
      r.ended = m;
      break;
    case msg::SEGMENT_SCENE_STABLE:
      r.stable = m;
      break;
  }
}

void DemoTracker::on_world(const msg::WorldModel& m) {
  if (m.phase() == msg::WORLD_POST && m.segment_id() > 0) {
    records_[m.segment_id()].post = m;
  }
}

void DemoTracker::on_transition(const msg::RelationTransition& m) {
  records_[m.segment_id()].transition = m;
}

void DemoTracker::on_plan(const msg::TaskPlan& m) { records_[m.segment_id()].plan = m; }

void DemoTracker::on_result(const msg::ExecutionResult& m, std::uint64_t received_ns) {
  Record& r = records_[m.segment_id()];
  if (!r.result) {
    r.result_received_ns = received_ns;
  }
  r.result = m;
  ++r.results;
}

std::vector<std::uint64_t> DemoTracker::take_finished() {
  std::vector<std::uint64_t> out;
  if (!truth_) {
    return out;
  }
  for (auto& [id, r] : records_) {
    if (is_done(r) && !r.reported) {
      r.reported = true;
      out.push_back(id);
    }
  }
  return out;
}

bool DemoTracker::all_done() const {
  if (!truth_) {
    return false;
  }
  return std::all_of(truth_->tasks.begin(), truth_->tasks.end(), [&](const TruthTask& t) {
    const auto found = records_.find(t.segment_id);
    return found != records_.end() && is_done(found->second);
  });
}

bool DemoTracker::is_done(const Record& r) {
  return r.result.has_value() || (r.transition && failed(*r.transition));
}

bool DemoTracker::all_ok() const {
  return truth_ && extra_segments().empty() && ok_count() == truth_->tasks.size();
}

std::size_t DemoTracker::done_count() const {
  std::size_t n = 0;
  if (truth_) {
    for (const TruthTask& t : truth_->tasks) {
      n += judge(t.segment_id).done ? 1 : 0;
    }
  }
  return n;
}

std::size_t DemoTracker::ok_count() const {
  std::size_t n = 0;
  if (truth_) {
    for (const TruthTask& t : truth_->tasks) {
      const Judgement j = judge(t.segment_id);
      n += j.ok() ? 1 : 0;
    }
  }
  return n;
}

std::vector<std::uint64_t> DemoTracker::extra_segments() const {
  std::vector<std::uint64_t> out;
  for (const auto& [id, r] : records_) {
    if (truth_task(id) == nullptr && (r.started || r.post || r.result)) {
      out.push_back(id);
    }
  }
  return out;
}

const TruthTask* DemoTracker::truth_task(std::uint64_t segment_id) const {
  if (!truth_) {
    return nullptr;
  }
  for (const TruthTask& t : truth_->tasks) {
    if (t.segment_id == segment_id) {
      return &t;
    }
  }
  return nullptr;
}

double DemoTracker::frame_s(std::uint64_t frame) const {
  return static_cast<double>(frame) / (truth_ ? truth_->frame_rate_hz : 30.0);
}

std::optional<double> DemoTracker::stamp_s(const Record& r, std::uint64_t stamp_ns) const {
  // Frame k is stamped t0 + k / frame rate (simulated time), so one event with its last frame
  // and end stamp gives t0.
  const msg::SegmentEvent* e = r.stable ? &*r.stable : r.ended ? &*r.ended : nullptr;
  if (e == nullptr || e->end_stamp_ns() == 0) {
    return std::nullopt;
  }
  const double t0_ns = static_cast<double>(e->end_stamp_ns()) - frame_s(e->last_frame()) * 1e9;
  return (static_cast<double>(stamp_ns) - t0_ns) * 1e-9;
}

DemoTracker::Judgement DemoTracker::judge(std::uint64_t segment_id) const {
  Judgement j;
  const auto found = records_.find(segment_id);
  const TruthTask* truth = truth_task(segment_id);
  if (found == records_.end() || truth == nullptr) {
    return j;
  }
  const Record& r = found->second;
  j.done = is_done(r);
  j.transition_failed = r.transition && failed(*r.transition);

  // Segment boundaries against the truth.
  const msg::SegmentEvent* e = r.stable ? &*r.stable : r.ended ? &*r.ended : nullptr;
  if (e != nullptr) {
    const double first_off =
        static_cast<double>(e->first_frame()) - static_cast<double>(truth->first_frame);
    const double last_off =
        static_cast<double>(e->last_frame()) - static_cast<double>(truth->last_frame);
    if (std::abs(first_off) > kFrameTolerance || std::abs(last_off) > kFrameTolerance) {
      j.warnings.push_back("segment frames " + std::to_string(e->first_frame()) + "-" +
                           std::to_string(e->last_frame()) + " are more than 2 frames from the " +
                           "true " + std::to_string(truth->first_frame) + "-" +
                           std::to_string(truth->last_frame));
    }
    // Wall time of the last frame: t0 + last_frame / (frame rate x time scale).
    const double t0_ns = static_cast<double>(e->end_stamp_ns()) - frame_s(e->last_frame()) * 1e9;
    const double last_wall_ns = t0_ns + frame_s(e->last_frame()) / time_scale_ * 1e9;
    if (r.result && e->end_stamp_ns() != 0) {
      j.latency_s = (static_cast<double>(r.result_received_ns) - last_wall_ns) * 1e-9;
    }
  }

  // Recognition: the right object, near its true pose.
  if (!r.post) {
    j.problems.push_back("no post world model from the recognizer");
  } else if (r.post->manipulated_instance_id().empty()) {
    j.problems.push_back("the recognizer marked no object as moved (expected " +
                         truth->instance_id + ")");
  } else if (r.post->manipulated_instance_id() != truth->instance_id) {
    j.problems.push_back("the recognizer says " + r.post->manipulated_instance_id() +
                         " moved, but it was " + truth->instance_id);
  } else if (const msg::ObjectInstance* o = find_object(*r.post, truth->instance_id);
             o == nullptr) {
    j.problems.push_back("the post world model lacks the moved object " + truth->instance_id);
  } else if (o->model_id() != truth->model_id) {
    j.problems.push_back(truth->instance_id + " recognized as model " + o->model_id() +
                         ", but it is a " + truth->model_id);
  } else {
    const ObjectModel* model = models_.find(truth->model_id);
    const std::vector<Eigen::Matrix3d> identity{Eigen::Matrix3d::Identity()};
    j.recognition_error = pose_error(truth->X_WO_post, dds::from_msg(o->X_WO()),
                                     model != nullptr ? model->symmetries : identity);
    if (j.recognition_error->translation_m > tolerance_.position_m ||
        j.recognition_error->rotation_rad > tolerance_.orientation_rad) {
      j.problems.push_back("pose error " + mm_deg(*j.recognition_error) +
                           " exceeds the recognition tolerance " +
                           mm_deg({tolerance_.position_m, tolerance_.orientation_rad}));
    } else {
      j.recognized = true;
    }
  }

  // The pose the classifier's fine localization corrected the moved object to.
  if (r.transition && !j.transition_failed && !r.transition->world().empty() &&
      r.transition->manipulated_instance_id() == truth->instance_id) {
    const ObjectModel* model = models_.find(truth->model_id);
    const std::vector<Eigen::Matrix3d> identity{Eigen::Matrix3d::Identity()};
    j.corrected_error = pose_error(truth->X_WO_post, dds::from_msg(r.transition->X_WO_post()),
                                   model != nullptr ? model->symmetries : identity);
  }

  // Task recognition is the relation transition (§III): the path must be the scenario's.
  if (!r.transition) {
    j.problems.push_back("no relation transition from the relation classifier");
  } else if (j.transition_failed) {
    j.problems.push_back("transition failed: " + r.transition->reason());
  } else if (!truth->expected_path.empty() && path_letters(*r.transition) != truth->expected_path) {
    j.problems.push_back("relation path " + path_letters(*r.transition) +
                         " is not the scenario's " + truth->expected_path);
  } else {
    j.relation_as_expected = true;
  }
  if (r.plan && r.plan->status() != msg::PLAN_OK && !j.transition_failed) {
    // (A failed transition's plan fails for the reason already named.)
    j.problems.push_back("no plan: " + r.plan->reason());
  }
  if (r.result) {
    if (r.result->verdict() == msg::VERDICT_VERIFIED) {
      j.verified = true;
      const ObjectModel* model = models_.find(truth->model_id);
      if (model != nullptr) {
        j.final_error_vs_truth =
            pose_error(truth->X_WO_post, dds::from_msg(r.result->final_X_WO()), model->symmetries);
      }
    } else if (!j.transition_failed && (r.result->verdict() != msg::VERDICT_REJECTED || !r.plan ||
                                        r.plan->status() == msg::PLAN_OK)) {
      // A rejected failed plan is already named above.
      std::string verdict(msg::to_string(r.result->verdict()));
      std::transform(verdict.begin(), verdict.end(), verdict.begin(), ::toupper);
      j.problems.push_back("execution " + verdict + ": " + r.result->reason());
    }
  }
  return j;
}

std::string DemoTracker::task_text(std::uint64_t segment_id) const {
  std::ostringstream out;
  const TruthTask* truth = truth_task(segment_id);
  const auto found = records_.find(segment_id);
  if (truth == nullptr || found == records_.end()) {
    out << "segment " << segment_id << ": not a task of the scenario\n";
    return out.str();
  }
  const Record& r = found->second;
  const Judgement j = judge(segment_id);
  const bool ok = j.ok();

  out << "task " << segment_id << "/" << truth_->tasks.size() << "  " << truth->instance_id << " ("
      << truth->model_id << "): "
      << (ok                   ? "recognized and verified"
          : j.problems.empty() ? "not done"
                               : "FAILED");
  if (j.latency_s) {
    out << ", " << fixed(*j.latency_s, 2) << " s after its last frame";
  }
  out << '\n';

  const msg::SegmentEvent* e = r.stable ? &*r.stable : r.ended ? &*r.ended : nullptr;
  out << "  segment     ";
  if (e != nullptr) {
    out << "frames " << e->first_frame() << "–" << e->last_frame() << " ("
        << fixed(frame_s(e->first_frame()), 2) << "–" << fixed(frame_s(e->last_frame()), 2)
        << " s; truth " << truth->first_frame << "–" << truth->last_frame << ")";
    if (r.stable) {
      if (const auto t = stamp_s(r, r.stable->header().stamp_ns())) {
        out << ", scene stable at " << fixed(*t, 2) << " s";
      }
    }
  } else {
    out << "(no segment events)";
  }
  out << '\n';

  out << "  recognized  ";
  if (r.post && !r.post->manipulated_instance_id().empty()) {
    const msg::ObjectInstance* o = find_object(*r.post, r.post->manipulated_instance_id());
    out << r.post->manipulated_instance_id();
    if (o != nullptr) {
      out << " as " << o->model_id();
      if (j.recognition_error) {
        out << ": " << mm_deg(*j.recognition_error) << " from the true pose";
        if (j.corrected_error) {
          out << ", corrected " << mm_deg(*j.corrected_error);
        }
      }
      out << " (fit rms " << fixed(o->fit_rms_m() * 1e3, 2) << " mm, "
          << fixed(o->fit_inlier_ratio() * 100.0, 0) << " % inliers)";
    }
  } else {
    out << (r.post ? "(no moved object)" : "(no post world model)");
  }
  out << '\n';

  out << "  relation    ";
  if (r.transition && j.transition_failed) {
    out << "transition FAILED: " << r.transition->reason();
  } else if (r.transition) {
    const std::string path = path_letters(*r.transition);
    out << msg::to_string(r.transition->pre().relation()) << " → "
        << msg::to_string(r.transition->post().relation()) << "  (path " << spaced(path);
    if (!truth->expected_path.empty()) {
      out << (path == truth->expected_path ? ", as expected"
                                           : ", expected " + spaced(truth->expected_path));
    }
    out << ")";
  } else {
    out << "(no transition)";
  }
  out << '\n';
  if (r.transition) {
    for (const msg::ContactRepair& repair : r.transition->repairs()) {
      out << "  repair      " << repair_text(repair) << '\n';
    }
  }

  out << "  plan        ";
  if (r.plan && r.plan->status() == msg::PLAN_OK) {
    for (std::size_t i = 0; i < r.plan->steps().size(); ++i) {
      const msg::PlanStep& s = r.plan->steps()[i];
      out << (i > 0 ? " → " : "") << msg::to_string(s.task_model()) << " "
          << msg::to_string(s.macro());
    }
    out << "  (grasp " << r.plan->grasp().grasp_id() << ")";
  } else if (r.plan) {
    out << "FAILED (the reason is below)";
  } else {
    out << (j.transition_failed ? "(none: the transition failed)" : "(no plan)");
  }
  out << '\n';

  out << "  execution   ";
  if (r.result) {
    std::string verdict(msg::to_string(r.result->verdict()));
    std::transform(verdict.begin(), verdict.end(), verdict.begin(), ::toupper);
    double simulated_s = 0.0;
    for (const msg::StepResult& s : r.result->steps()) {
      simulated_s += s.duration_s();
    }
    if (r.result->verdict() == msg::VERDICT_REJECTED) {
      out << verdict << ": nothing executed (the reason is below)";
    } else {
      // A failure's reason is a problem line below.
      out << verdict << ": achieved " << msg::to_string(r.result->achieved_relation()) << ", "
          << mm_deg({r.result->position_error_m(), r.result->orientation_error_rad()})
          << " from the observed goal (" << fixed(simulated_s, 1) << " s simulated)";
    }
  } else {
    out << (j.transition_failed ? "(none: the transition failed)" : "(no result)");
  }
  out << '\n';
  for (const std::string& p : j.problems) {
    out << "  problem     " << p << '\n';
  }
  for (const std::string& w : j.warnings) {
    out << "  warning     " << w << '\n';
  }
  return out.str();
}

nlohmann::json DemoTracker::task_json(std::uint64_t segment_id) const {
  nlohmann::json out;
  out["segment_id"] = segment_id;
  const TruthTask* truth = truth_task(segment_id);
  const auto found = records_.find(segment_id);
  const Judgement j = judge(segment_id);
  out["instance_id"] = truth != nullptr ? truth->instance_id : "";
  out["model_id"] = truth != nullptr ? truth->model_id : "";
  out["expected"] = truth != nullptr;
  out["done"] = j.done;
  out["recognized"] = j.recognized;
  out["relation_as_expected"] = j.relation_as_expected;
  out["verified"] = j.verified;
  out["ok"] = j.ok();
  out["problems"] = j.problems;
  out["warnings"] = j.warnings;
  out["latency_s"] = j.latency_s ? nlohmann::json(*j.latency_s) : nlohmann::json();
  if (found == records_.end()) {
    return out;
  }
  const Record& r = found->second;

  nlohmann::json segment = nullptr;
  if (const msg::SegmentEvent* e = r.stable ? &*r.stable : r.ended ? &*r.ended : nullptr) {
    segment = {{"first_frame", e->first_frame()},
               {"last_frame", e->last_frame()},
               {"start_s", frame_s(e->first_frame())},
               {"end_s", frame_s(e->last_frame())},
               {"stable_s", nullptr}};
    if (r.stable) {
      if (const auto t = stamp_s(r, r.stable->header().stamp_ns())) {
        segment["stable_s"] = *t;
      }
    }
  }
  if (segment.is_object() && truth != nullptr) {
    segment["true_first_frame"] = truth->first_frame;
    segment["true_last_frame"] = truth->last_frame;
  }
  out["segment"] = segment;

  nlohmann::json recognition = nullptr;
  if (r.post) {
    recognition = {{"instance_id", r.post->manipulated_instance_id()},
                   {"model_id", nullptr},
                   {"X_WO", nullptr}};
    if (const msg::ObjectInstance* o = find_object(*r.post, r.post->manipulated_instance_id())) {
      recognition["model_id"] = o->model_id();
      recognition["X_WO"] = pose_to_json(dds::from_msg(o->X_WO()));
      recognition["fit_rms_m"] = o->fit_rms_m();
      recognition["fit_inlier_ratio"] = o->fit_inlier_ratio();
    }
    if (truth != nullptr) {
      recognition["X_WO_true"] = pose_to_json(truth->X_WO_post);
    }
    if (j.recognition_error) {
      recognition.update(error_json(*j.recognition_error));
    }
    recognition["corrected"] = nullptr;
    if (j.corrected_error) {
      recognition["corrected"] = error_json(*j.corrected_error);
      recognition["corrected"]["X_WO"] = pose_to_json(dds::from_msg(r.transition->X_WO_post()));
    }
  }
  out["recognition"] = recognition;

  nlohmann::json relation = nullptr;
  if (r.transition) {
    const std::string path = path_letters(*r.transition);
    std::vector<std::string> steps;
    for (const char c : path) {
      steps.emplace_back(1, c);
    }
    nlohmann::json repairs = nlohmann::json::array();
    for (const msg::ContactRepair& repair : r.transition->repairs()) {
      repairs.push_back({{"added", repair.added()},
                         {"manipulated_face", repair.contact().manipulated_face()},
                         {"environment_instance_id", repair.contact().environment_instance_id()},
                         {"environment_face", repair.contact().environment_face()},
                         {"reason", repair.reason()}});
    }
    relation = {{"status", msg::to_string(r.transition->status())},
                {"reason", r.transition->reason()},
                {"repairs", std::move(repairs)},
                {"pre", msg::to_string(r.transition->pre().relation())},
                {"post", msg::to_string(r.transition->post().relation())},
                {"path", steps},
                {"pre_in_scene", r.transition->pre_in_scene()},
                {"expected_path", truth != nullptr ? truth->expected_path : ""},
                {"matches_expected", truth != nullptr && !truth->expected_path.empty()
                                         ? nlohmann::json(path == truth->expected_path)
                                         : nlohmann::json()}};
  }
  out["relation"] = relation;

  nlohmann::json plan = nullptr;
  if (r.plan) {
    nlohmann::json steps = nlohmann::json::array();
    for (const msg::PlanStep& s : r.plan->steps()) {
      steps.push_back({{"index", s.index()},
                       {"task_model", msg::to_string(s.task_model())},
                       {"macro", msg::to_string(s.macro())},
                       {"from", msg::to_string(s.from_relation())},
                       {"to", msg::to_string(s.to_relation())}});
    }
    plan = {{"status", msg::to_string(r.plan->status())},
            {"reason", r.plan->reason()},
            {"goal_relation", msg::to_string(r.plan->goal_relation())},
            {"grasp", r.plan->grasp().grasp_id()},
            {"steps", steps}};
  }
  out["plan"] = plan;

  nlohmann::json execution = nullptr;
  if (r.result) {
    nlohmann::json steps = nlohmann::json::array();
    double simulated_s = 0.0;
    for (const msg::StepResult& s : r.result->steps()) {
      simulated_s += s.duration_s();
      steps.push_back({{"index", s.index()},
                       {"status", msg::to_string(s.status())},
                       {"reason", s.reason()},
                       {"duration_s", s.duration_s()},
                       {"contact_events", s.contacts().size()}});
    }
    execution = {{"verdict", msg::to_string(r.result->verdict())},
                 {"reason", r.result->reason()},
                 {"expected_relation", msg::to_string(r.result->expected_relation())},
                 {"achieved_relation", msg::to_string(r.result->achieved_relation())},
                 {"position_error_m", r.result->position_error_m()},
                 {"orientation_error_rad", r.result->orientation_error_rad()},
                 {"final_X_WO", pose_to_json(dds::from_msg(r.result->final_X_WO()))},
                 {"final_error_vs_truth",
                  j.final_error_vs_truth ? error_json(*j.final_error_vs_truth) : nlohmann::json()},
                 {"simulated_s", simulated_s},
                 {"results_received", r.results},
                 {"steps", steps}};
  }
  out["execution"] = execution;
  return out;
}

nlohmann::json DemoTracker::tasks_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [id, r] : records_) {
    if (truth_task(id) != nullptr || r.started || r.post || r.result) {
      out.push_back(task_json(id));
    }
  }
  return out;
}

std::vector<std::string> DemoTracker::task_models() const {
  std::set<int> seen;
  for (const auto& [id, r] : records_) {
    if (r.plan && r.plan->status() == msg::PLAN_OK) {
      for (const msg::PlanStep& s : r.plan->steps()) {
        seen.insert(static_cast<int>(s.task_model()));
      }
    }
  }
  std::vector<std::string> out;
  out.reserve(seen.size());
  for (const int m : seen) {
    out.emplace_back(msg::to_string(static_cast<msg::TaskModel>(m)));
  }
  return out;
}

std::vector<std::string> DemoTracker::stuck_report() const {
  std::vector<std::string> out;
  if (!truth_) {
    out.push_back("the simulator's ground truth was never read");
    return out;
  }
  for (const TruthTask& t : truth_->tasks) {
    const auto found = records_.find(t.segment_id);
    const Record empty;
    const Record& r = found == records_.end() ? empty : found->second;
    if (is_done(r)) {
      continue;
    }
    std::string where;
    if (!r.started) {
      where = "no task-started event from the segmenter (the task's frames are " +
              std::to_string(t.first_frame) + "–" + std::to_string(t.last_frame) + ")";
    } else if (!r.ended) {
      where = "the segmenter saw the task start (frame " +
              std::to_string(r.started->first_frame()) + ") but not end";
    } else if (!r.stable) {
      where = "the segmenter saw the task end but never reported the scene stable";
    } else if (!r.post) {
      where = "no post world model from the recognizer (scene stable, capture requested)";
    } else if (!r.transition) {
      where = "no relation transition from the relation classifier (post world model came)";
    } else if (!r.plan) {
      where = "no plan from the planner (transition came)";
    } else {
      where = "no execution result from the executor (plan came)";
    }
    out.push_back("task " + std::to_string(t.segment_id) + " (" + t.instance_id + "): " + where);
  }
  return out;
}

}  // namespace apo::cli

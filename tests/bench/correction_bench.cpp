// Observation correction benchmark (relation_classifier core: correct_task, fine localization
// from face contacts with the operation dependency list and the wrong-relation repair) on every
// shipped scenario (deploy/scenarios, loaded by the sensor simulator's core).
//
// Truth: each task's post world with the objects placed so far at their goals and the others at
// their workcell start places; its relation is identify_relation of the manipulated object in it.
// Each seeded trial walks a scenario's tasks in order. The observed post world of task k is the
// observed world of task k - 1 with the manipulated object at its true goal perturbed: with
// probability 95 % N(0, 0.3 mm) per axis and a turn of N(0, 0.3 deg) about a uniformly random
// axis; otherwise (an outlier) 3 mm in a uniformly random direction and 3 deg about a random axis.
// Earlier objects keep the poses they were observed with. Compared in the same run:
//   observed   no correction: identify_transition on the raw observed worlds
//   settled    the recognizer's settling heuristic (recognizer core: settle_pose, default
//              RecognitionParams) applied to each observation against the settled world before
//              it, without its score check (that needs the range captures); turned about the
//              model's centroid at the observed pose (the recognizer turns about the centroid of
//              the observed points, which the bench has none of)
//   corrected  correct_task, chained: each task against the CorrectionState the previous one left
// Errors of the manipulated object's published pose (observed, settled, transition.X_WO_post),
// at its frame origin, in the directions of the TRUE relation:
//   constrained translation  the part of (p - p_true) in the span of the true contact normals
//   constrained rotation     rotation vector of R R_true^T without its component about the free
//                            axis: a face contact keeps its plane under a turn about its normal
//                            only, so when all true contact normals are parallel (A, B) the turn
//                            about that normal is free (constrained = tilt); otherwise (C ... I,
//                            also E: a square stick cannot turn in its square hole) all of it
//   maintaining change       observed -> published, translation orthogonal to the normals' span
//                            and rotation about the free axis
//   relative to the partners the constrained error of the pose relative to each object it truly
//                            touches (published pose of the object against that object's
//                            published pose, vs the same in the truth), in the directions of the
//                            contacts with that object; the largest over the partners. A block's
//                            x on the table is known only as well as it was observed, and a stick
//                            put between its walls inherits that in the absolute error; relative
//                            to the block it is how well the contacts themselves were restored.
// Relation right: status ok and post relation == true relation (failed transitions are wrong).
// Time: wall time (steady_clock) of the correction and repair in correct_task
// (CorrectedTask::correction_time_s, without its identify_transition), of
// identify_transition alone and of settle_pose. Goals: relation right after >= 99.9 %,
// constrained p95 relative to the partners <= 0.05 mm and <= 0.05 deg after, p95 <= 200 us per correction for tasks with
// at most 8 contacts. Exits 1 if a goal is missed (as dds_bench and e2e_latency).
//
//   correction_bench [--trials N] [--seed S] [--verbose]

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/recognizer/recognizer.hpp"
#include "apo/relation_classifier/contacts.hpp"
#include "apo/relation_classifier/fine_localization.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/relation_classifier/observation_correction.hpp"
#include "apo/sensor_sim/scenario.hpp"

namespace apo::relation_classifier {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Noise of the observations.
constexpr double kSigmaM = 3e-4;
constexpr double kSigmaRad = 0.3 * kDeg;
constexpr double kOutlierP = 0.05;
constexpr double kOutlierM = 3e-3;
constexpr double kOutlierRad = 3.0 * kDeg;

// Goals.
constexpr double kGoalRight = 0.999;
constexpr double kGoalMm = 0.05;
constexpr double kGoalDeg = 0.05;
constexpr double kGoalUs = 200.0;
constexpr std::size_t kGoalContacts = 8;

std::filesystem::path source_dir() {
  const char* s = std::getenv("APO_SOURCE_DIR");
  return s != nullptr && *s != '\0' ? std::filesystem::path(s)
                                    : std::filesystem::path(APO_BENCH_SOURCE_DIR);
}

// Projectors on the constrained translations and rotations of a relation (see the file comment).
struct Directions {
  Matrix3d translation = Matrix3d::Zero();
  Matrix3d rotation = Matrix3d::Zero();
};

Directions directions_of(const std::vector<Vector3d>& normals) {
  Directions d;
  if (normals.empty()) {
    return d;  // S: nothing constrained
  }
  Eigen::Matrix3Xd N(3, static_cast<Eigen::Index>(normals.size()));
  for (std::size_t i = 0; i < normals.size(); ++i) {
    N.col(static_cast<Eigen::Index>(i)) = normals[i].normalized();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(N, Eigen::ComputeFullU);
  // min(3, number of normals) values: one or two normals give fewer than three.
  const Eigen::VectorXd s = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < std::min<int>(3, static_cast<int>(s.size())); ++i) {
    if (s(i) > 0.05 * s(0)) {
      ++rank;
    }
  }
  for (int i = 0; i < rank; ++i) {
    const Vector3d u = svd.matrixU().col(i);
    d.translation += u * u.transpose();
  }
  if (rank == 1) {
    const Vector3d u = svd.matrixU().col(0);
    d.rotation = Matrix3d::Identity() - u * u.transpose();
  } else {
    d.rotation = Matrix3d::Identity();
  }
  return d;
}

Directions directions_of(const RelationState& state) {
  std::vector<Vector3d> normals;
  for (const ContactPair& c : state.contacts) {
    normals.push_back(c.normal_W);
  }
  return directions_of(normals);
}

Vector3d rotation_vector(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Constrained error of X against the truth [mm], [deg].
std::pair<double, double> constrained_error(const Pose& X, const Pose& X_true,
                                            const Directions& d) {
  const Vector3d dt = X.translation() - X_true.translation();
  const Vector3d dr = rotation_vector(X.linear() * X_true.linear().transpose());
  return {(d.translation * dt).norm() * 1e3, (d.rotation * dr).norm() / kDeg};
}

// The partners of a true relation: per object the manipulated object touches, the true contact
// normals with it in that object's frame.
struct Partner {
  std::string instance_id;
  Pose X_WP_true = Pose::Identity();
  Directions directions;  // in the partner's frame
};

// Constrained error of the manipulated object's pose relative to each object it touches [mm],
// [deg], the largest over them: X_PO published against X_PO true, in the directions of the
// contacts with that partner. The part of an error that a partner's own uncertain pose carries
// along (a block's x on the table is only known as well as it was observed) cancels; what is left
// is how well the contacts themselves were restored. Partners without a published pose count
// with the truth's.
std::pair<double, double> relative_error(const Pose& X, const Pose& X_true,
                                         const std::vector<Partner>& partners,
                                         const std::map<std::string, Pose>& published) {
  double t = 0.0;
  double r = 0.0;
  for (const Partner& p : partners) {
    const auto it = published.find(p.instance_id);
    const Pose X_WP = it != published.end() ? it->second : p.X_WP_true;
    const Pose X_PO = X_WP.inverse() * X;
    const Pose X_PO_true = p.X_WP_true.inverse() * X_true;
    const auto [dt, dr] = constrained_error(X_PO, X_PO_true, p.directions);
    t = std::max(t, dt);
    r = std::max(r, dr);
  }
  return {t, r};
}

// Change from X_from to X in the maintaining directions [mm], [deg].
std::pair<double, double> maintaining_change(const Pose& X, const Pose& X_from,
                                             const Directions& d) {
  const Vector3d dt = X.translation() - X_from.translation();
  const Vector3d dr = rotation_vector(X.linear() * X_from.linear().transpose());
  return {((Matrix3d::Identity() - d.translation) * dt).norm() * 1e3,
          ((Matrix3d::Identity() - d.rotation) * dr).norm() / kDeg};
}

// One task of a scenario with its truth.
struct TrueTask {
  std::string instance_id;
  std::string model_id;
  Pose X_WO = Pose::Identity();
  RelationState relation;
  Directions directions;
  std::vector<Partner> partners;
  bool on_fixed = false;  // every true contact is with a fixed object of the workcell (the table)
  WorldModel world;       // the true post world
};

struct PlayedScenario {
  std::string name;
  std::unique_ptr<ShapeLibrary> shapes;
  Workcell workcell;
  WorldModel initial;
  std::vector<TrueTask> tasks;
};

std::vector<PlayedScenario> load_scenarios(const IdentificationParams& identification) {
  const std::filesystem::path dir = source_dir() / "deploy" / "scenarios";
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::vector<PlayedScenario> out;
  for (const std::filesystem::path& file : files) {
    const sensor_sim::Scenario s = sensor_sim::load_scenario(file);
    PlayedScenario& p = out.emplace_back();
    p.name = s.name;
    p.shapes = std::make_unique<ShapeLibrary>(s.models);
    p.workcell = s.workcell;
    p.initial = initial_world_model(s.workcell);
    WorldModel world = p.initial;
    for (const sensor_sim::ScenarioTask& task : s.tasks) {
      ObjectInstance* o = world.find(task.instance_id);
      o->X_WO = task.X_WO_goal;
      world.manipulated_instance_id = task.instance_id;
      world.phase = WorldPhase::kPost;
      TrueTask& t = p.tasks.emplace_back();
      t.instance_id = task.instance_id;
      t.model_id = o->model_id;
      t.X_WO = task.X_WO_goal;
      t.relation = identify_relation(make_scene(world, task.instance_id, *p.shapes, "true post"),
                                     identification);
      t.directions = directions_of(t.relation);
      std::map<std::string, std::vector<Vector3d>> normals;
      for (const ContactPair& c : t.relation.contacts) {
        const Pose& X_WP = world.find(c.environment_instance_id)->X_WO;
        normals[c.environment_instance_id].push_back(X_WP.linear().transpose() * c.normal_W);
      }
      for (const auto& [other, list] : normals) {
        t.partners.push_back({other, world.find(other)->X_WO, directions_of(list)});
      }
      t.world = world;
      t.on_fixed = std::all_of(
          t.relation.contacts.begin(), t.relation.contacts.end(), [&](const ContactPair& c) {
            return std::any_of(
                s.workcell.fixed_objects.begin(), s.workcell.fixed_objects.end(),
                [&](const PlacedObject& f) { return f.instance_id == c.environment_instance_id; });
          });
    }
  }
  return out;
}

// --- Statistics ---------------------------------------------------------------------------------

double percentile(std::vector<double> v, double q) {
  if (v.empty()) {
    return std::nan("");
  }
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// One method's outcome on one task of one trial.
struct Outcome {
  bool right = false;
  bool failed = false;  // no usable result (failed transition, InputError)
  char relation = '?';
  double t_mm = 0.0, r_deg = 0.0;    // constrained error vs truth
  double pt_mm = 0.0, pr_deg = 0.0;  // constrained error relative to the partners
  double mt_mm = 0.0, mr_deg = 0.0;  // maintaining change from the observation
  double us = 0.0;
};

struct Sample {
  std::size_t scenario = 0;
  std::size_t task = 0;
  bool outlier = false;
  bool earlier_outlier = false;  // an earlier task of the trial drew an outlier
  bool earlier_wrong = false;    // an earlier task of the trial has a wrong corrected relation
  bool on_fixed = false;
  double noise_normal_mm = 0.0;  // |the translation noise in the span of the true normals|
  double noise_tilt_deg = 0.0;   // |the constrained part of the rotation noise|
  std::size_t contacts = 0;      // contacts of the corrected post relation
  std::size_t repairs = 0;
  double cpu_us = 0.0;  // correct_task thread CPU time
  Outcome observed, settled, corrected;
  std::string reason;  // corrected: why it failed, or what the repair did, when wrong
  // When the corrected relation is wrong: the contacts at the observed and corrected poses.
  std::string observed_contacts, corrected_contacts;
  // And the translation errors [mm] of the manipulated object (observed, corrected) and of the
  // objects it truly touches (as corrected, before -> after the task) against the truth.
  std::string errors;
};

enum class Method { kObserved, kSettled, kCorrected };
const char* method_name(Method m) {
  return m == Method::kObserved ? "observed" : m == Method::kSettled ? "settled" : "corrected";
}
const Outcome& outcome(const Sample& s, Method m) {
  return m == Method::kObserved ? s.observed : m == Method::kSettled ? s.settled : s.corrected;
}

struct Row {
  std::size_t n = 0, right = 0, failed = 0;
  std::vector<double> t_mm, r_deg, pt_mm, pr_deg, mt_mm, mr_deg, us;
};

template <typename Pred>
Row aggregate(const std::vector<Sample>& samples, Method m, Pred pred) {
  Row row;
  for (const Sample& s : samples) {
    if (!pred(s)) {
      continue;
    }
    const Outcome& o = outcome(s, m);
    ++row.n;
    row.right += o.right ? 1 : 0;
    row.failed += o.failed ? 1 : 0;
    row.t_mm.push_back(o.t_mm);
    row.r_deg.push_back(o.r_deg);
    row.pt_mm.push_back(o.pt_mm);
    row.pr_deg.push_back(o.pr_deg);
    row.mt_mm.push_back(o.mt_mm);
    row.mr_deg.push_back(o.mr_deg);
    row.us.push_back(o.us);
  }
  return row;
}

double pct(std::size_t k, std::size_t n) {
  return n > 0 ? 100.0 * static_cast<double>(k) / static_cast<double>(n) : 0.0;
}

void print_row(const std::string& scenario, Method m, const Row& r) {
  if (m == Method::kObserved) {
    std::printf(
        "%-10s %-9s %6zu %7.2f%% %5zu | %6.3f %6.3f %6.3f %6.3f | %6.3f %6.3f |      -      -"
        "      -      - | %7.1f %7.1f\n",
        scenario.c_str(), method_name(m), r.n, pct(r.right, r.n), r.failed, percentile(r.t_mm, 0.5),
        percentile(r.t_mm, 0.95), percentile(r.r_deg, 0.5), percentile(r.r_deg, 0.95),
        percentile(r.pt_mm, 0.95), percentile(r.pr_deg, 0.95), percentile(r.us, 0.5),
        percentile(r.us, 0.95));
    return;
  }
  std::printf(
      "%-10s %-9s %6zu %7.2f%% %5zu | %6.3f %6.3f %6.3f %6.3f | %6.3f %6.3f | %6.3f %6.3f %6.3f"
      " %6.3f | %7.1f %7.1f\n",
      scenario.c_str(), method_name(m), r.n, pct(r.right, r.n), r.failed, percentile(r.t_mm, 0.5),
      percentile(r.t_mm, 0.95), percentile(r.r_deg, 0.5), percentile(r.r_deg, 0.95),
      percentile(r.pt_mm, 0.95), percentile(r.pr_deg, 0.95), percentile(r.mt_mm, 0.5), percentile(r.mt_mm, 0.95), percentile(r.mr_deg, 0.5),
      percentile(r.mr_deg, 0.95), percentile(r.us, 0.5), percentile(r.us, 0.95));
}

// --- Noise
// ----------------------------------------------------------------------------------------

Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    const Vector3d v(n(rng), n(rng), n(rng));
    if (v.norm() > 1e-9) {
      return v.normalized();
    }
  }
}

// X perturbed as the file comment says; `outlier` tells which kind.
Pose perturbed(const Pose& X, std::mt19937_64& rng, bool& outlier) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  outlier = u(rng) < kOutlierP;
  Vector3d dt;
  double angle = 0.0;
  if (outlier) {
    dt = kOutlierM * random_unit(rng);
    angle = kOutlierRad;
  } else {
    dt = kSigmaM * Vector3d(n(rng), n(rng), n(rng));
    angle = kSigmaRad * n(rng);
  }
  const Vector3d axis = random_unit(rng);
  Pose out = X;
  out.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * X.linear();
  out.translation() += dt;
  return out;
}

double micros_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

// CPU time of the calling thread [us]: the machine is shared, so wall time alone overstates.
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

// "work-table:top, castle-1:merlon_right_inner" for the contacts' environment faces, each with
// the manipulated face.
std::string describe(const std::vector<ContactPair>& contacts, const ContactShape& shape,
                     const ShapeLibrary& shapes, const WorldModel& world) {
  std::string out;
  for (const ContactPair& c : contacts) {
    const ObjectInstance* o = world.find(c.environment_instance_id);
    const auto other = o != nullptr ? shapes.find(o->model_id) : nullptr;
    out += (out.empty() ? "" : ", ") + shape.shape().face_label(c.manipulated_face) + "/" +
           c.environment_instance_id + ":" +
           (other ? other->shape().face_label(c.environment_face)
                  : std::to_string(c.environment_face));
  }
  return out.empty() ? "none" : out;
}

// The relation of `id` in `world`, or nullopt if the world cannot be analysed (penetration).
std::optional<Relation> relation_in(const WorldModel& world, const std::string& id,
                                    const ShapeLibrary& shapes,
                                    const IdentificationParams& identification) {
  try {
    return identify_relation(make_scene(world, id, shapes, "world"), identification).relation;
  } catch (const InputError&) {
    return std::nullopt;
  }
}

std::map<std::string, Pose> poses_of(const WorldModel& world) {
  std::map<std::string, Pose> out;
  for (const ObjectInstance& o : world.objects) {
    out[o.instance_id] = o.X_WO;
  }
  return out;
}

// Runs one trial of scenario `index`, appending a sample per task.
void run_trial(const PlayedScenario& p, std::size_t index, std::mt19937_64& rng,
               const IdentificationParams& identification, const FineLocalizationParams& params,
               std::vector<Sample>& samples) {
  const ShapeLibrary& shapes = *p.shapes;
  WorldModel observed_before = p.initial;
  WorldModel settled_before = p.initial;
  CorrectionState state = initial_correction_state(p.workcell);
  bool any_outlier = false;
  bool any_wrong = false;
  for (std::size_t k = 0; k < p.tasks.size(); ++k) {
    const TrueTask& truth = p.tasks[k];
    const std::string& id = truth.instance_id;
    const Directions& d = truth.directions;
    Sample& s = samples.emplace_back();
    s.scenario = index;
    s.task = k;
    s.on_fixed = truth.on_fixed;
    const Pose X_obs = perturbed(truth.X_WO, rng, s.outlier);
    s.earlier_outlier = any_outlier;
    s.earlier_wrong = any_wrong;
    any_outlier = any_outlier || s.outlier;
    {
      const Vector3d dt = X_obs.translation() - truth.X_WO.translation();
      const Vector3d dr = rotation_vector(X_obs.linear() * truth.X_WO.linear().transpose());
      s.noise_normal_mm = (d.translation * dt).norm() * 1e3;
      s.noise_tilt_deg = (d.rotation * dr).norm() / kDeg;
    }

    // The recognizer's worlds: pre = the previous observed post, post = it with the object moved.
    WorldModel pre = observed_before;
    pre.segment_id = k + 1;
    pre.phase = WorldPhase::kPre;
    pre.manipulated_instance_id.reset();
    for (ObjectInstance& o : pre.objects) {
      o.observed = false;
    }
    WorldModel post = pre;
    post.phase = WorldPhase::kPost;
    post.manipulated_instance_id = id;
    ObjectInstance* moved = post.find(id);
    moved->X_WO = X_obs;
    moved->observed = true;

    // No correction.
    {
      Outcome& o = s.observed;
      const auto t0 = std::chrono::steady_clock::now();
      std::optional<Relation> rel;
      try {
        rel = identify_transition(&pre, post, shapes, &p.workcell, identification).post.relation;
      } catch (const PathError&) {
        rel = relation_in(post, id, shapes, identification);
      } catch (const InputError&) {
      }
      o.us = micros_since(t0);
      o.failed = !rel;
      o.relation = rel ? to_letter(*rel) : '!';
      o.right = rel && *rel == truth.relation.relation;
      std::tie(o.t_mm, o.r_deg) = constrained_error(X_obs, truth.X_WO, d);
      std::tie(o.pt_mm, o.pr_deg) =
          relative_error(X_obs, truth.X_WO, truth.partners, poses_of(post));
    }

    // The recognizer's settling heuristic, against the settled world before.
    {
      Outcome& o = s.settled;
      const ObjectModel& model = shapes.models().get(truth.model_id);
      const auto t0 = std::chrono::steady_clock::now();
      const auto [X_settled, n] =
          recognizer::settle_pose(model, X_obs, X_obs * model.shape.centroid(), settled_before, id,
                                  shapes.models(), recognizer::RecognitionParams{});
      o.us = micros_since(t0);
      (void)n;
      WorldModel settled = settled_before;
      settled.segment_id = k + 1;
      settled.phase = WorldPhase::kPost;
      settled.manipulated_instance_id = id;
      settled.find(id)->X_WO = X_settled;
      const std::optional<Relation> rel = relation_in(settled, id, shapes, identification);
      o.failed = !rel;
      o.relation = rel ? to_letter(*rel) : '!';
      o.right = rel && *rel == truth.relation.relation;
      std::tie(o.t_mm, o.r_deg) = constrained_error(X_settled, truth.X_WO, d);
      std::tie(o.pt_mm, o.pr_deg) =
          relative_error(X_settled, truth.X_WO, truth.partners, poses_of(settled));
      std::tie(o.mt_mm, o.mr_deg) = maintaining_change(X_settled, X_obs, d);
      settled_before = std::move(settled);
    }

    // The correction, chained.
    {
      Outcome& o = s.corrected;
      try {
        const double cpu0 = thread_cpu_us();
        CorrectedTask task =
            correct_task(&pre, post, state, shapes, &p.workcell, identification, params);
        s.cpu_us = thread_cpu_us() - cpu0;
        o.us = task.correction_time_s * 1e6;  // the correction and repair, not the path
        const Transition& t = task.transition;
        o.failed = t.status != TransitionStatus::kOk;
        o.relation = o.failed ? '!' : to_letter(t.post.relation);
        o.right = !o.failed && t.post.relation == truth.relation.relation;
        s.contacts = t.post.contacts.size();
        s.repairs = t.repairs.size();
        std::tie(o.t_mm, o.r_deg) = constrained_error(t.X_WO_post, truth.X_WO, d);
        std::map<std::string, Pose> published;
        for (const CorrectedObject& w : t.world) {
          published[w.instance_id] = w.X_WO;
        }
        if (o.failed) {
          published = poses_of(post);
        }
        std::tie(o.pt_mm, o.pr_deg) =
            relative_error(t.X_WO_post, truth.X_WO, truth.partners, published);
        std::tie(o.mt_mm, o.mr_deg) = maintaining_change(t.X_WO_post, X_obs, d);
        if (!o.right || o.pt_mm > kGoalMm || o.pr_deg > kGoalDeg) {
          if (o.failed) {
            s.reason = t.reason;
          } else {
            for (const ContactRepair& r : t.repairs) {
              s.reason += std::string(s.reason.empty() ? "" : "; ") +
                          (r.added ? "added " : "dropped ") + r.contact.environment_instance_id +
                          " face " + std::to_string(r.contact.environment_face) + " (" + r.reason +
                          ")";
            }
            if (s.reason.empty()) {
              s.reason = "no repair; observed contacts kept";
            }
          }
          const Scene scene = make_scene(post, id, shapes, "observed post");
          s.observed_contacts = describe(
              find_contacts(*scene.shape, X_obs, scene.environment, identification.contacts),
              *scene.shape, shapes, post);
          s.corrected_contacts = describe(t.post.contacts, *scene.shape, shapes, post);
          const auto mm3 = [](const Vector3d& v) {
            char b[64];
            std::snprintf(b, sizeof b, "[%+.2f %+.2f %+.2f]", v.x() * 1e3, v.y() * 1e3,
                          v.z() * 1e3);
            return std::string(b);
          };
          // Position error [mm] and rotation vector of the error [deg].
          const auto err = [&](const Pose& X, const Pose& X_true) {
            const Vector3d r = rotation_vector(X.linear() * X_true.linear().transpose()) / kDeg;
            char b[64];
            std::snprintf(b, sizeof b, "/[%+.2f %+.2f %+.2f]", r.x(), r.y(), r.z());
            return mm3(X.translation() - X_true.translation()) + b;
          };
          s.errors = id + " observed " + err(X_obs, truth.X_WO) + " corrected " +
                     err(t.X_WO_post, truth.X_WO);
          std::vector<std::string> partners;
          for (const ContactPair& c : truth.relation.contacts) {
            const std::string& other = c.environment_instance_id;
            if (std::find(partners.begin(), partners.end(), other) != partners.end()) {
              continue;
            }
            partners.push_back(other);
            const Pose& X_true = truth.world.find(other)->X_WO;
            const auto was = state.objects.find(other);
            const auto now =
                std::find_if(t.world.begin(), t.world.end(),
                             [&](const CorrectedObject& w) { return w.instance_id == other; });
            s.errors +=
                "; " + other + " " +
                (was != state.objects.end() ? err(was->second.X_WO, X_true) : std::string("?")) +
                " -> " + (now != t.world.end() ? err(now->X_WO, X_true) : std::string("?"));
          }
        }
        state = std::move(task.after);
      } catch (const InputError& e) {
        o.failed = true;
        o.relation = '!';
        s.reason = std::string("InputError: ") + e.what();
        std::tie(o.t_mm, o.r_deg) = constrained_error(X_obs, truth.X_WO, d);
        std::tie(o.pt_mm, o.pr_deg) =
            relative_error(X_obs, truth.X_WO, truth.partners, poses_of(post));
      }
    }
    any_wrong = any_wrong || !s.corrected.right;
    observed_before = std::move(post);
  }
}

struct Options {
  int trials = 1000;
  std::uint64_t seed = 2024;
  bool verbose = false;
};

int run(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) {
      opt.trials = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      opt.seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--verbose") {
      opt.verbose = true;
    } else {
      std::fprintf(stderr, "usage: %s [--trials N] [--seed S] [--verbose]\n", argv[0]);
      return 2;
    }
  }
  const IdentificationParams identification;  // the defaults of config/relation_classifier.json
  const FineLocalizationParams params;
  const std::vector<PlayedScenario> scenarios = load_scenarios(identification);

  std::vector<Sample> samples;
  const auto wall0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    for (int trial = 0; trial < opt.trials; ++trial) {
      std::seed_seq seq{opt.seed, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(trial)};
      std::mt19937_64 rng(seq);
      run_trial(scenarios[i], i, rng, identification, params, samples);
    }
  }
  const double wall_s = micros_since(wall0) * 1e-6;

  std::printf(
      "%d seeded trials per scenario (seed %llu), %zu scenarios, %zu corrections, %.1f s\n"
      "noise: N(0, 0.3 mm) per axis + N(0, 0.3 deg) about a random axis; 5 %% outliers: 3 mm in a\n"
      "random direction + 3 deg about a random axis. Errors at the object frame origin, in the\n"
      "TRUE relation's directions: constrained t = part in the span of the contact normals,\n"
      "constrained r = rotation without the turn about the common normal (A, B: tilt; others:\n"
      "all); maintaining = change observed -> published, orthogonal to the normals / about the\n"
      "common normal. right = status ok and post relation == true relation.\n"
      "observed: identify_transition on the raw observation (time: identify_transition);\n"
      "settled: recognizer settle_pose (no score check: needs the range captures; time: "
      "settle_pose);\n"
      "corrected: correct_task chained over the tasks (time: correct_task).\n"
      "Rows inliers/outliers: by the noise drawn for the task; clean: the task and every earlier\n"
      "task of its trial drew inlier noise and every earlier corrected relation was right;\n"
      "on fixed/on movable: tasks whose true contacts are all with the workcell's fixed objects\n"
      "(the table) / some with placed objects.\n\n",
      opt.trials, static_cast<unsigned long long>(opt.seed), scenarios.size(), samples.size(),
      wall_s);
  std::printf(
      "                                           | constrained error vs truth  | rel. partner  |"
      " maintaining change obs->pub |  time us\n"
      "scenario   method         n   right  fail  | t50mm  t95mm r50deg r95deg | t95mm r95deg |"
      " t50mm  t95mm r50deg r95deg |   p50     p95\n");
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    for (const Method m : {Method::kObserved, Method::kSettled, Method::kCorrected}) {
      print_row(scenarios[i].name, m,
                aggregate(samples, m, [&](const Sample& s) { return s.scenario == i; }));
    }
  }
  for (const Method m : {Method::kObserved, Method::kSettled, Method::kCorrected}) {
    print_row("pooled", m, aggregate(samples, m, [](const Sample&) { return true; }));
  }
  for (const bool out : {false, true}) {
    for (const Method m : {Method::kObserved, Method::kSettled, Method::kCorrected}) {
      print_row(out ? "outliers" : "inliers", m,
                aggregate(samples, m, [&](const Sample& s) { return s.outlier == out; }));
    }
  }
  for (const Method m : {Method::kObserved, Method::kSettled, Method::kCorrected}) {
    print_row("clean", m, aggregate(samples, m, [&](const Sample& s) {
                return !s.outlier && !s.earlier_outlier && !s.earlier_wrong;
              }));
  }
  for (const bool fixed : {true, false}) {
    for (const Method m : {Method::kObserved, Method::kSettled, Method::kCorrected}) {
      print_row(fixed ? "on fixed" : "on movable", m,
                aggregate(samples, m, [&](const Sample& s) { return s.on_fixed == fixed; }));
    }
  }

  // Time by contact count, and with or without the repair search.
  std::printf(
      "\ncorrect_task time by contacts of the published post relation (failed: the observed ones)"
      "\n                        wall us                    | thread CPU us\n"
      "contacts            n      p50      p95      max  |    p50      p95\n");
  const auto time_row = [&](const std::string& label, const auto& pred) {
    std::vector<double> wall;
    std::vector<double> cpu;
    for (const Sample& s : samples) {
      if (pred(s)) {
        wall.push_back(s.corrected.us);
        cpu.push_back(s.cpu_us);
      }
    }
    if (wall.empty()) {
      return;
    }
    std::printf("%-14s %6zu %8.1f %8.1f %8.1f  | %6.1f %8.1f\n", label.c_str(), wall.size(),
                percentile(wall, 0.5), percentile(wall, 0.95), percentile(wall, 1.0),
                percentile(cpu, 0.5), percentile(cpu, 0.95));
  };
  const std::vector<std::pair<std::size_t, std::size_t>> bins = {
      {0, 0}, {1, 2}, {3, 4}, {5, 8}, {9, 1000}};
  for (const auto& [lo, hi] : bins) {
    time_row(hi >= 1000 ? std::to_string(lo) + "+" : std::to_string(lo) + "-" + std::to_string(hi),
             [&](const Sample& s) { return s.contacts >= lo && s.contacts <= hi; });
  }
  time_row("<= 8", [](const Sample& s) { return s.contacts <= kGoalContacts; });
  time_row("no repair", [](const Sample& s) { return !s.corrected.failed && s.repairs == 0; });
  time_row("repair/failed", [](const Sample& s) { return s.corrected.failed || s.repairs > 0; });
  time_row("inliers", [](const Sample& s) { return !s.outlier; });
  time_row("outliers", [](const Sample& s) { return s.outlier; });
  const Row small = aggregate(samples, Method::kCorrected,
                              [](const Sample& s) { return s.contacts <= kGoalContacts; });

  // Per task.
  std::printf(
      "\nper task: right %% of each method; corrected: failed, repaired, constrained p95 and time;"
      "\nclean = the trials where this task and every earlier one drew inlier noise and every\n"
      "earlier task's corrected relation was right\n"
      "scenario     # object     true cont | observed settled corrected  clean    n | fail repd |"
      " t95mm r95deg | clean t95mm r95deg | clean rel. to partner | p95 us\n");
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    for (std::size_t k = 0; k < scenarios[i].tasks.size(); ++k) {
      const auto pred = [&](const Sample& s) { return s.scenario == i && s.task == k; };
      const auto clean = [&](const Sample& s) {
        return pred(s) && !s.outlier && !s.earlier_outlier && !s.earlier_wrong;
      };
      const Row ro = aggregate(samples, Method::kObserved, pred);
      const Row rs = aggregate(samples, Method::kSettled, pred);
      const Row rc = aggregate(samples, Method::kCorrected, pred);
      const Row rk = aggregate(samples, Method::kCorrected, clean);
      std::size_t repaired = 0;
      for (const Sample& s : samples) {
        repaired += pred(s) && s.repairs > 0 ? 1 : 0;
      }
      const TrueTask& t = scenarios[i].tasks[k];
      std::printf(
          "%-12s %zu %-10s %c %4zu | %7.2f %7.2f %8.2f %7.2f %4zu | %4zu %4zu | %5.3f %6.3f |"
          "       %5.3f %6.3f |         %5.3f %6.3f | %6.0f\n",
          scenarios[i].name.c_str(), k + 1, t.instance_id.c_str(), to_letter(t.relation.relation),
          t.relation.contacts.size(), pct(ro.right, ro.n), pct(rs.right, rs.n), pct(rc.right, rc.n),
          pct(rk.right, rk.n), rk.n, rc.failed, repaired, percentile(rc.t_mm, 0.95),
          percentile(rc.r_deg, 0.95), percentile(rk.t_mm, 0.95), percentile(rk.r_deg, 0.95),
          percentile(rk.pt_mm, 0.95), percentile(rk.pr_deg, 0.95), percentile(rc.us, 0.95));
    }
  }

  // The wrong corrected relations, by case.
  // Kind: 2 an outlier; 1 an inlier after an earlier outlier or wrong task; 0 clean.
  std::map<std::tuple<std::size_t, std::size_t, int, char>, std::vector<const Sample*>> wrong;
  for (const Sample& s : samples) {
    if (!s.corrected.right) {
      wrong[{s.scenario, s.task,
             s.outlier                              ? 2
             : s.earlier_outlier || s.earlier_wrong ? 1
                                                    : 0,
             s.corrected.relation}]
          .push_back(&s);
    }
  }
  std::printf("\nwrong corrected relations by case (! = failed transition or input error)\n");
  if (wrong.empty()) {
    std::printf("  none\n");
  }
  std::size_t left_out = 0;
  for (const auto& [key, list] : wrong) {
    if (!opt.verbose && list.size() < 5) {
      left_out += list.size();
      continue;
    }
    const auto& [i, k, out, rel] = key;
    const TrueTask& t = scenarios[i].tasks[k];
    std::printf("  %s task %zu %s (true %c) %s: %zu x %c", scenarios[i].name.c_str(), k + 1,
                t.instance_id.c_str(), to_letter(t.relation.relation),
                out == 2   ? "outlier"
                : out == 1 ? "inlier after an earlier outlier or wrong task"
                           : "inlier (clean)",
                list.size(), rel);
    std::printf("; e.g. noise %.2f mm along the normals, %.2f deg constrained turn: %s\n",
                list.front()->noise_normal_mm, list.front()->noise_tilt_deg,
                list.front()->reason.substr(0, 300).c_str());
    if (opt.verbose) {
      for (const Sample* s : list) {
        std::printf(
            "      noise %.2f mm %.2f deg -> %.3f mm %.3f deg: %s\n"
            "        observed contacts: %s\n        corrected contacts: %s\n"
            "        errors vs truth [mm]/[deg]: %s\n",
            s->noise_normal_mm, s->noise_tilt_deg, s->corrected.t_mm, s->corrected.r_deg,
            s->reason.c_str(), s->observed_contacts.c_str(), s->corrected_contacts.c_str(),
            s->errors.c_str());
      }
    }
  }

  if (opt.verbose) {
    std::printf(
        "\nright corrected relations whose error relative to the partners misses the goal (the "
        "first 3 per task)\n");
    std::map<std::pair<std::size_t, std::size_t>, int> shown;
    for (const Sample& s : samples) {
      if (s.corrected.right && (s.corrected.pt_mm > kGoalMm || s.corrected.pr_deg > kGoalDeg) &&
          ++shown[{s.scenario, s.task}] <= 3) {
        const TrueTask& t = scenarios[s.scenario].tasks[s.task];
        std::printf(
            "  %s task %zu %s%s: %.3f mm %.3f deg relative (absolute %.3f mm %.3f deg); %s\n"
            "        corrected contacts: %s\n        errors vs truth [mm]/[deg]: %s\n",
            scenarios[s.scenario].name.c_str(), s.task + 1, t.instance_id.c_str(),
            s.outlier ? " (outlier)" : "", s.corrected.pt_mm, s.corrected.pr_deg, s.corrected.t_mm,
            s.corrected.r_deg, s.reason.c_str(), s.corrected_contacts.c_str(), s.errors.c_str());
      }
    }
  }
  if (left_out > 0) {
    std::printf("  (%zu more in cases of fewer than 5; --verbose lists every case and sample)\n",
                left_out);
  }

  // Goals.
  const Row all = aggregate(samples, Method::kCorrected, [](const Sample&) { return true; });
  const double right = static_cast<double>(all.right) / static_cast<double>(all.n);
  const double t95 = percentile(all.pt_mm, 0.95);
  const double r95 = percentile(all.pr_deg, 0.95);
  const double us95 = percentile(small.us, 0.95);
  const bool ok_right = right >= kGoalRight;
  const bool ok_t = t95 <= kGoalMm;
  const bool ok_r = r95 <= kGoalDeg;
  const bool ok_us = us95 <= kGoalUs;
  std::printf("\ngoals (corrected, pooled)\n");
  std::printf("  relation right             %8.3f %%  (goal >= %.1f %%)   %s\n", 100.0 * right,
              100.0 * kGoalRight, ok_right ? "met" : "MISSED");
  std::printf(
      "  constrained error p95 vs truth, absolute: %.4f mm, %.4f deg (with the partners' own\n"
      "    observation error in their free directions, which no contact can correct)\n",
      percentile(all.t_mm, 0.95), percentile(all.r_deg, 0.95));
  std::printf("  constrained translation p95 relative to the partners %7.4f mm (goal <= %.2f mm)  %s\n",
              t95, kGoalMm, ok_t ? "met" : "MISSED");
  std::printf("  constrained rotation p95 relative to the partners    %7.4f deg (goal <= %.2f deg) %s\n",
              r95, kGoalDeg, ok_r ? "met" : "MISSED");
  std::printf("  time p95, <= %zu contacts    %7.1f us (goal <= %.0f us)   %s\n", kGoalContacts,
              us95, kGoalUs, ok_us ? "met" : "MISSED");
  return ok_right && ok_t && ok_r && ok_us ? 0 : 1;
}

}  // namespace
}  // namespace apo::relation_classifier

int main(int argc, char** argv) try {
  return apo::relation_classifier::run(argc, argv);
} catch (const std::exception& e) {
  std::fprintf(stderr, "correction_bench: %s\n", e.what());
  return 1;
}

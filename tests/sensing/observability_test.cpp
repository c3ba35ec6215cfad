// §IV-B recognizes the manipulated object from the range image taken after each task, so every
// task of every shipped scenario must leave that object well visible to the range sensor. In the
// post capture the object must
//  - cover at least kMinObjectPx pixels of the clean ray cast (exact, with per-pixel ground-truth
//    labels) and keep kMinNoisyPx returns under the sensor's noise model (which drops surfaces
//    seen beyond 75 degrees and the pixels along depth edges);
//  - show enough of its surface to determine a 6-DoF fit of its model: either two non-parallel
//    face planes with kMinFacePx returns each (their normals and offsets fix the rotation and
//    all but one translation, their outlines the rest), or one face plane with kMinFacePx returns
//    seen nearly whole (at least kMinSeenFraction of the pixels it shows with the object alone in
//    the scene), whose outline is then the model's own edges and fixes the in-plane pose. A face
//    cut by an occluder has part of its outline drawn by the occluder, so the position across
//    the cut rests on the opposite edge alone: for a block top partly under the bridge's castle
//    the PCL recognizer misses or slides the block in 22 of 24 noise seeds at 80 % seen, 4 of 24
//    at 82 %, none at 84 % and above.
// The range sensor looks straight down on the work table, so side faces are seen nearly edge-on
// (beyond 75 degrees up to about 0.2 m off its axis): the single whole face is the common case.
//
// Each pixel of the object is given to the model face its ray hits: the hit point, taken back
// into the object frame, lies on that face's plane and inside its polygon. Coplanar faces (the
// block's annulus trapezoids, the castle's merlon tops) count as one plane.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "apo/common/model_library.hpp"
#include "apo/common/polyhedron.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/world_model.hpp"
#include "apo/sensor_sim/range_renderer.hpp"
#include "apo/sensor_sim/scene.hpp"
#include "apo/sensor_sim/simulator.hpp"
#include "test_paths.hpp"

namespace apo {
namespace {

// At 640 x 480 (fx = 800) and 0.75 m, 1 cm^2 facing the sensor is about 115 pixels.
constexpr int kMinObjectPx = 400;
constexpr int kMinNoisyPx = 250;
constexpr int kMinFacePx = 100;
constexpr double kMinSeenFraction = 0.85;
// Two planes whose normals differ by less than this are parallel for a fit.
const double kMaxParallelCos = std::cos(30.0 * M_PI / 180.0);
// A hit point lies on a face if it is this close to its plane and its polygon [m] (the clean
// depth is a float: about 1e-7 m at 0.8 m).
constexpr double kOnFaceM = 2e-4;
// The seed of the noisy capture.
constexpr std::uint64_t kNoiseSeed = 7;

// One plane of the model (one or more coplanar faces) as seen in the post capture.
struct PlaneCount {
  Eigen::Vector3d normal_O = Eigen::Vector3d::Zero();
  double offset_m = 0.0;
  std::string faces;  // names of its faces that were hit, joined by '+'
  int pixels = 0;     // clean ray cast
  int noisy = 0;      // of those, returns under the sensor's noise
  int alone = 0;      // clean pixels with the object alone in the scene

  double seen_fraction() const { return alone > 0 ? static_cast<double>(pixels) / alone : 0.0; }
};

struct Visibility {
  std::string scenario;
  std::size_t task = 0;  // 1-based
  std::string instance_id;
  int pixels = 0;
  int noisy = 0;
  // Object pixels on no face (stays 0: the face attribution is exact).
  int unassigned = 0;
  std::vector<PlaneCount> planes;  // most pixels first
  // The largest min(noisy a, noisy b) over two non-parallel planes.
  int pair_px = 0;
  // The most noisy returns of a plane seen nearly whole (kMinSeenFraction).
  int whole_px = 0;

  bool determined() const { return pair_px >= kMinFacePx || whole_px >= kMinFacePx; }
};

// p_O lies inside (or within kOnFaceM of) the polygon of `face`, projected along the normal's
// largest axis.
bool inside_polygon(const Polyhedron& shape, const Face& face, const Eigen::Vector3d& p_O) {
  int drop = 0;
  face.normal_O.cwiseAbs().maxCoeff(&drop);
  const int a = (drop + 1) % 3;
  const int b = (drop + 2) % 3;
  bool inside = false;
  const std::size_t n = face.loop.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector3d& pi = shape.vertices_O[static_cast<std::size_t>(face.loop[i])];
    const Eigen::Vector3d& pj = shape.vertices_O[static_cast<std::size_t>(face.loop[j])];
    const Eigen::Vector3d edge = pi - pj;
    const double t = std::clamp((p_O - pj).dot(edge) / edge.squaredNorm(), 0.0, 1.0);
    if ((pj + t * edge - p_O).norm() < kOnFaceM) {
      return true;  // on the boundary, where the crossing test is undecided
    }
    if ((pi[b] > p_O[b]) != (pj[b] > p_O[b]) &&
        p_O[a] < (pj[a] - pi[a]) * (p_O[b] - pi[b]) / (pj[b] - pi[b]) + pi[a]) {
      inside = !inside;
    }
  }
  return inside;
}

// The face the hit point p_O lies on (the nearest plane among the faces containing it), or -1.
int face_of(const Polyhedron& shape, const Eigen::Vector3d& p_O) {
  int best = -1;
  double best_distance = kOnFaceM;
  for (std::size_t f = 0; f < shape.faces.size(); ++f) {
    const Face& face = shape.faces[f];
    const double distance = std::abs(face.normal_O.dot(p_O) - face.offset_m);
    if (distance < best_distance && inside_polygon(shape, face, p_O)) {
      best = static_cast<int>(f);
      best_distance = distance;
    }
  }
  return best;
}

// The plane of `face` among `planes`, added if new.
PlaneCount& plane_of(std::vector<PlaneCount>& planes, const Face& face) {
  for (PlaneCount& p : planes) {
    if (p.normal_O.dot(face.normal_O) > 1.0 - 1e-9 &&
        std::abs(p.offset_m - face.offset_m) < kOnFaceM) {
      return p;
    }
  }
  planes.push_back({.normal_O = face.normal_O, .offset_m = face.offset_m});
  return planes.back();
}

// Counts the pixels of the object at `object_index` of `clean` per plane of its model: into
// `pixels` (and `noisy` where `noisy_image` has a return), or into `alone`. Returns the object
// pixels on no face.
int count_planes(const sensor_sim::RangeImageData& clean,
                 const sensor_sim::RangeImageData* noisy_image, int object_index,
                 const ObjectModel& model, const Pose& X_WO, bool alone,
                 std::vector<PlaneCount>& planes) {
  const Pose X_OW = X_WO.inverse();
  int unassigned = 0;
  for (int y = 0; y < clean.height(); ++y) {
    for (int x = 0; x < clean.width(); ++x) {
      if (clean.label(x, y) != object_index) {
        continue;
      }
      const std::optional<Eigen::Vector3d> p_W = clean.point_in_world(x, y);
      const int f = p_W ? face_of(model.shape, X_OW * *p_W) : -1;
      if (f < 0) {
        ++unassigned;
        continue;
      }
      const Face& face = model.shape.faces[static_cast<std::size_t>(f)];
      PlaneCount& plane = plane_of(planes, face);
      if (alone) {
        ++plane.alone;
        continue;
      }
      if (plane.faces.find(face.name) == std::string::npos) {
        plane.faces += (plane.faces.empty() ? "" : "+") + face.name;
      }
      ++plane.pixels;
      if (noisy_image != nullptr && noisy_image->is_return(x, y)) {
        ++plane.noisy;
      }
    }
  }
  return unassigned;
}

Visibility measure(const sensor_sim::Scene& scene, const Sensor& sensor,
                   const std::string& instance_id, const ObjectModel& model) {
  const int index = scene.find(instance_id);
  const Pose& X_WO = scene.objects()[static_cast<std::size_t>(index)].X_WO;
  const sensor_sim::RangeImageData clean =
      sensor_sim::render_range(scene, sensor, sensor_sim::NoiseParams::none(), 0);
  const sensor_sim::RangeImageData noisy =
      sensor_sim::render_range(scene, sensor, sensor_sim::NoiseParams{}, kNoiseSeed);
  sensor_sim::Scene alone_scene;
  alone_scene.add(instance_id, model, X_WO);
  const sensor_sim::RangeImageData alone =
      sensor_sim::render_range(alone_scene, sensor, sensor_sim::NoiseParams::none(), 0);

  Visibility v;
  v.instance_id = instance_id;
  v.unassigned = count_planes(clean, &noisy, index, model, X_WO, false, v.planes);
  count_planes(alone, nullptr, 0, model, X_WO, true, v.planes);
  std::erase_if(v.planes, [](const PlaneCount& p) { return p.pixels == 0; });
  std::sort(v.planes.begin(), v.planes.end(),
            [](const PlaneCount& a, const PlaneCount& b) { return a.pixels > b.pixels; });
  for (std::size_t i = 0; i < v.planes.size(); ++i) {
    const PlaneCount& a = v.planes[i];
    v.pixels += a.pixels;
    v.noisy += a.noisy;
    if (a.seen_fraction() >= kMinSeenFraction) {
      v.whole_px = std::max(v.whole_px, a.noisy);
    }
    for (std::size_t j = i + 1; j < v.planes.size(); ++j) {
      const PlaneCount& b = v.planes[j];
      if (std::abs(a.normal_O.dot(b.normal_O)) < kMaxParallelCos) {
        v.pair_px = std::max(v.pair_px, std::min(a.noisy, b.noisy));
      }
    }
  }
  v.pixels += v.unassigned;
  return v;
}

// The manipulated object of every task of `name` in its post capture.
std::vector<Visibility> post_visibility(const std::string& name) {
  sensor_sim::Simulator sim(sensor_sim::load_scenario(sensing_test::scenario_file(name)), {});
  const sensor_sim::Scenario& scenario = sim.scenario();
  std::vector<Visibility> out;
  for (std::size_t i = 0; i < scenario.tasks.size(); ++i) {
    // The scene once the task is over and the hand is back at rest: what the post capture sees.
    const WorldModel world = sim.world_at(sim.task_times()[i].end_s);
    const std::string& id = scenario.tasks[i].instance_id;
    Visibility v =
        measure(sensor_sim::Scene::from_world_model(world, scenario.models),
                scenario.workcell.range_sensor, id, scenario.models.get(world.find(id)->model_id));
    v.scenario = name;
    v.task = i + 1;
    out.push_back(std::move(v));
  }
  return out;
}

std::string table(const std::vector<Visibility>& rows) {
  std::ostringstream os;
  os << "scenario   task object     pixels noisy pair_px whole_px  planes (pixels/noisy "
        "returns/seen %: faces)\n";
  for (const Visibility& v : rows) {
    os << std::left << std::setw(11) << v.scenario << std::setw(5) << v.task << std::setw(11)
       << v.instance_id << std::right << std::setw(6) << v.pixels << std::setw(6) << v.noisy
       << std::setw(8) << v.pair_px << std::setw(9) << v.whole_px << " ";
    for (const PlaneCount& p : v.planes) {
      os << " " << p.pixels << "/" << p.noisy << "/"
         << static_cast<int>(std::lround(100.0 * p.seen_fraction())) << "%:" << p.faces;
    }
    if (v.unassigned > 0) {
      os << "  (" << v.unassigned << " on no face)";
    }
    os << "\n";
  }
  return os.str();
}

class ObservabilityTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ObservabilityTest, ManipulatedObjectWellVisibleAfterEveryTask) {
  const std::vector<Visibility> rows = post_visibility(GetParam());
  const std::string counts = table(rows);
  std::cout << counts;
  for (const Visibility& v : rows) {
    SCOPED_TRACE(v.scenario + " task " + std::to_string(v.task) + " (" + v.instance_id + ")");
    EXPECT_GE(v.pixels, kMinObjectPx) << counts;
    EXPECT_GE(v.noisy, kMinNoisyPx) << "too few returns under the sensor's noise\n" << counts;
    EXPECT_TRUE(v.determined()) << "neither two non-parallel faces with " << kMinFacePx
                                << " returns each nor one seen nearly whole with " << kMinFacePx
                                << "\n"
                                << counts;
    EXPECT_EQ(v.unassigned, 0) << "pixels on no face of the model\n" << counts;
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedScenarios, ObservabilityTest,
                         ::testing::ValuesIn(sensing_test::shipped_scenarios()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace apo

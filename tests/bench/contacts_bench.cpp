// Contact extraction plus classification (services/relation_classifier) on the paper's scenes,
// and the broadphase against testing every face pair in an environment of 1,000 objects, in the
// same run. Targets: at most 100 us per paper scene; the broadphase at least 20x faster.
//
// Recorded on the 2-core build machine (shared), RelWithDebInfo, CPU time: contacts + relation
// 1.8-7.7 us per paper scene; the whole transition (scene, penetration check, contacts, simulated
// disassembly) 11-130 us; 1,000 objects: broadphase 4.5 us vs 950 us for all face pairs (~200x).

#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "apo/relation_classifier/contacts.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "scenes.hpp"

namespace {

using apo::Pose;
using apo::WorldModel;
using apo::relation_classifier::ContactShape;
using apo::relation_classifier::Environment;
using apo::relation_classifier::EnvironmentObject;
using apo::relation_classifier::find_contacts;
using apo::relation_classifier::find_contacts_brute_force;
using apo::relation_classifier::identify_transition;
using apo::relation_classifier::make_scene;
using apo::relation_classifier::relation_state;
using apo::relation_classifier::Scene;
using apo::relation_classifier::testing::at;
using apo::relation_classifier::testing::kPi;
using apo::relation_classifier::testing::shapes;
using apo::relation_classifier::testing::workcell;
namespace scenes = apo::relation_classifier::testing;

struct Named {
  const char* name;
  WorldModel (*make)();
};

constexpr Named kScenes[] = {
    {"castle_on_table_A", scenes::castle_on_table},
    {"block_on_castle_A", scenes::block_on_castle},
    {"stick_into_block_E", scenes::stick_into_block},
    {"block_in_corner_C", scenes::block_in_corner},
    {"blind_hole_H", scenes::stick_into_blind_hole},
    {"three_walls_F", scenes::block_in_three_wall_corner},
    {"slot_with_end_G", scenes::block_in_slot_with_end_wall},
};

// Contacts and relation of the manipulated object (the scene's environment is built outside the
// timed loop: it is made once per world model).
void bm_contacts_and_relation(benchmark::State& state) {
  const WorldModel w = kScenes[state.range(0)].make();
  const Scene scene = make_scene(w, *w.manipulated_instance_id, shapes());
  state.SetLabel(kScenes[state.range(0)].name);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        relation_state(find_contacts(*scene.shape, scene.X_WO, scene.environment)));
  }
}
BENCHMARK(bm_contacts_and_relation)
    ->DenseRange(0, std::size(kScenes) - 1)
    ->Unit(benchmark::kMicrosecond);

// The whole transition (scene construction, penetration check, contacts, disassembly simulation).
void bm_transition(benchmark::State& state) {
  const WorldModel w = kScenes[state.range(0)].make();
  state.SetLabel(kScenes[state.range(0)].name);
  for (auto _ : state) {
    benchmark::DoNotOptimize(identify_transition(nullptr, w, shapes(), &workcell()));
  }
}
BENCHMARK(bm_transition)->DenseRange(0, std::size(kScenes) - 1)->Unit(benchmark::kMicrosecond);

// 1,000 castles, blocks and sticks scattered over a 4 x 4 m floor, the manipulated block in a
// corner made of the table and a castle in the middle.
struct LargeScene {
  Environment environment;
  std::shared_ptr<const ContactShape> block = shapes().find("block");
  Pose X_WO = at(0, 0, 0.02);

  LargeScene() {
    std::mt19937 rng(1994);
    std::uniform_real_distribution<double> xy(-2.0, 2.0);
    std::uniform_real_distribution<double> yaw(-kPi, kPi);
    std::vector<EnvironmentObject> objects = {
        {"work-table", shapes().find("work_table"), Pose::Identity()},
        {"castle-w", shapes().find("castle"), at(-0.08, 0, 0.04)}};
    const char* models[] = {"castle", "block", "stick"};
    const double heights[] = {0.04, 0.02, 0.05};
    while (objects.size() < 1000) {
      const double x = xy(rng);
      const double y = xy(rng);
      if (std::abs(x) < 0.5 && std::abs(y) < 0.4) {
        continue;  // keep the table free
      }
      const std::size_t m = objects.size() % 3;
      objects.push_back({"o-" + std::to_string(objects.size()), shapes().find(models[m]),
                         at(x, y, heights[m], yaw(rng))});
    }
    environment = Environment(std::move(objects));
  }
};

const LargeScene& large_scene() {
  static const LargeScene scene;
  return scene;
}

void bm_environment_1000_broadphase(benchmark::State& state) {
  const LargeScene& s = large_scene();
  for (auto _ : state) {
    benchmark::DoNotOptimize(find_contacts(*s.block, s.X_WO, s.environment));
  }
}
BENCHMARK(bm_environment_1000_broadphase)->Unit(benchmark::kMicrosecond);

void bm_environment_1000_all_face_pairs(benchmark::State& state) {
  const LargeScene& s = large_scene();
  for (auto _ : state) {
    benchmark::DoNotOptimize(find_contacts_brute_force(*s.block, s.X_WO, s.environment));
  }
}
BENCHMARK(bm_environment_1000_all_face_pairs)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

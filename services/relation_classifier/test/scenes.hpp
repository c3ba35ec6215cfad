#pragma once

// World models of the paper's objects (deploy/models) and a few test-only boxes, for the
// relation classifier's tests. World frame: the work table's top is z = 0.

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/contacts.hpp"

namespace apo::relation_classifier::testing {

inline std::filesystem::path source_dir() {
  const char* env = std::getenv("APO_SOURCE_DIR");
  return env != nullptr && *env != '\0' ? std::filesystem::path(env)
                                        : std::filesystem::path(APO_TEST_SOURCE_DIR);
}

inline std::filesystem::path models_dir() { return source_dir() / "deploy" / "models"; }
inline std::filesystem::path workcell_file() {
  return source_dir() / "deploy" / "workcells" / "paper.json";
}

// A box model of the given size [m] with its frame at the box's centre.
inline ObjectModel box_model(const std::string& id, const Eigen::Vector3d& size) {
  ObjectModel m;
  m.id = id;
  m.description = "test box";
  m.shape = make_box(-size / 2, size / 2);
  m.mass_kg = 0.1;
  return m;
}

// The shipped models plus test boxes:
//   plate  20 x 2 x 20 cm (a wall plate, thin along y)
//   post   2 x 6 x 5 cm (a short wall, thin along x)
//   cube   4 cm
//   tile   4 x 2 x 4 cm (thin along y)
//   lid    12 x 12 x 2 cm
inline ModelLibrary test_models() {
  ModelLibrary library = ModelLibrary::load_directory(models_dir());
  library.add(box_model("plate", {0.2, 0.02, 0.2}), "test");
  library.add(box_model("post", {0.02, 0.06, 0.05}), "test");
  library.add(box_model("cube", {0.04, 0.04, 0.04}), "test");
  library.add(box_model("tile", {0.04, 0.02, 0.04}), "test");
  library.add(box_model("lid", {0.12, 0.12, 0.02}), "test");
  return library;
}

inline const ShapeLibrary& shapes() {
  static const ShapeLibrary library(test_models());
  return library;
}

inline const Workcell& workcell() {
  static const Workcell cell = Workcell::load(workcell_file(), shapes().models());
  return cell;
}

inline Pose at(double x, double y, double z, double yaw_rad = 0.0, double roll_rad = 0.0) {
  return make_pose_rpy({x, y, z}, roll_rad, 0.0, yaw_rad);
}

inline ObjectInstance object(const std::string& id, const std::string& model, const Pose& X_WO) {
  return {.instance_id = id, .model_id = model, .X_WO = X_WO, .observed = true};
}

inline WorldModel world(std::vector<ObjectInstance> objects, const std::string& manipulated,
                        WorldPhase phase = WorldPhase::kPost, std::uint64_t segment_id = 1) {
  WorldModel w;
  w.segment_id = segment_id;
  w.phase = phase;
  w.objects = std::move(objects);
  if (!manipulated.empty()) {
    w.manipulated_instance_id = manipulated;
  }
  return w;
}

inline ObjectInstance table() { return object("work-table", "work_table", Pose::Identity()); }

constexpr double kPi = 3.14159265358979323846;

// Castles as walls: the end face of a castle at x = -0.08 (end_right) lies at x = -0.03, of one at
// +0.08 (end_left) at +0.03; a castle turned by 90 deg at y = -0.08 has an end face at y = -0.03.
inline ObjectInstance wall_minus_x(const std::string& id = "castle-w") {
  return object(id, "castle", at(-0.08, 0, 0.04));
}
inline ObjectInstance wall_plus_x(const std::string& id = "castle-e") {
  return object(id, "castle", at(0.08, 0, 0.04));
}
inline ObjectInstance wall_minus_y(const std::string& id = "castle-s") {
  return object(id, "castle", at(0, -0.08, 0.04, kPi / 2));
}

// The scenes of the ten relations; the manipulated object is the last instance.
inline WorldModel castle_on_table() {  // A (Fig. 17)
  return world({table(), object("castle-1", "castle", at(0, 0, 0.04))}, "castle-1");
}
inline WorldModel block_on_castle() {  // A (Fig. 19): on the centre and right merlons
  return world({table(), object("castle-1", "castle", at(0, 0, 0.04)),
                object("block-1", "block", at(0.02, 0, 0.10))},
               "block-1");
}
inline WorldModel stick_into_block() {  // E (Fig. 20): through hole, stick end 1 cm above table
  return world({table(), object("block-1", "block", at(0, 0, 0.02)),
                object("stick-1", "stick", at(0, 0, 0.06))},
               "stick-1");
}
inline WorldModel block_between_walls() {  // B: held between two castles, above the table
  return world({table(), wall_minus_x(), wall_plus_x(), object("block-1", "block", at(0, 0, 0.05))},
               "block-1");
}
inline WorldModel block_between_uneven_walls() {  // B: the right wall is a short post
  return world({table(), wall_minus_x(), object("post-1", "post", at(0.04, 0, 0.025)),
                object("block-1", "block", at(0, 0, 0.05))},
               "block-1");
}
inline WorldModel block_in_corner() {  // C: table and one wall
  return world({table(), wall_minus_x(), object("block-1", "block", at(0, 0, 0.02))}, "block-1");
}
inline WorldModel block_in_slot() {  // D: table and two walls
  return world({table(), wall_minus_x(), wall_plus_x(), object("block-1", "block", at(0, 0, 0.02))},
               "block-1");
}
inline WorldModel stick_into_blind_hole() {  // H: the table closes the hole
  return world({table(), object("block-1", "block", at(0, 0, 0.02)),
                object("stick-1", "stick", at(0, 0, 0.05))},
               "stick-1");
}
inline WorldModel block_in_three_wall_corner() {  // F: table and two orthogonal walls
  return world(
      {table(), wall_minus_x(), wall_minus_y(), object("block-1", "block", at(0, 0, 0.02))},
      "block-1");
}
inline WorldModel block_in_slot_with_end_wall() {  // G: table, two walls, an end wall
  return world({table(), wall_minus_x(), wall_plus_x(), wall_minus_y(),
                object("block-1", "block", at(0, 0, 0.02))},
               "block-1");
}
inline WorldModel cube_enclosed() {  // I: a cube on the table in a box of four tiles and a lid
  return world({table(), object("tile-s", "tile", at(0, -0.03, 0.02)),
                object("tile-n", "tile", at(0, 0.03, 0.02)),
                object("tile-w", "tile", at(-0.03, 0, 0.02, kPi / 2)),
                object("tile-e", "tile", at(0.03, 0, 0.02, kPi / 2)),
                object("lid-1", "lid", at(0, 0, 0.05)), object("cube-1", "cube", at(0, 0, 0.02))},
               "cube-1");
}
inline WorldModel castle_in_the_air() {  // S
  return world({table(), object("castle-1", "castle", at(0, 0, 0.2))}, "castle-1");
}

// The stick lying along y in a slot between two blocks on the table (the stick is 1.96 cm wide).
inline Pose bar_pose(double y) { return at(0, y, 0.0098, 0.0, kPi / 2); }
inline WorldModel bar_in_slot(double y = 0.0) {  // D
  return world(
      {table(), object("block-w", "block", at(-0.0398, 0, 0.02)),
       object("block-e", "block", at(0.0398, 0, 0.02)), object("stick-1", "stick", bar_pose(y))},
      "stick-1");
}
inline WorldModel bar_in_slot_against_end() {  // G: a third block closes the slot at y = 0.05
  return world(
      {table(), object("block-w", "block", at(-0.0398, 0, 0.02)),
       object("block-e", "block", at(0.0398, 0, 0.02)),
       object("block-n", "block", at(0, 0.08, 0.02)), object("stick-1", "stick", bar_pose(0))},
      "stick-1");
}

// The same world with every pose moved by X_NW.
inline WorldModel moved(WorldModel w, const Pose& X_NW) {
  for (ObjectInstance& o : w.objects) {
    o.X_WO = X_NW * o.X_WO;
  }
  return w;
}

}  // namespace apo::relation_classifier::testing

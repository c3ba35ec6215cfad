// Checks of the shipped data in deploy/models and deploy/workcells: that each file is valid and
// that its dimensions are the ones documented in common/README.md.

#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "test_helpers.hpp"

namespace apo {
namespace {

using test::models_dir;
using ::testing::IsEmpty;

const ModelLibrary& library() {
  static const ModelLibrary models = ModelLibrary::load_directory(models_dir());
  return models;
}

void expect_bounds(const ObjectModel& model, const Eigen::Vector3d& min,
                   const Eigen::Vector3d& max) {
  const Eigen::AlignedBox3d bounds = model.shape.bounds();
  EXPECT_TRUE(bounds.min().isApprox(min, 1e-12)) << model.id << ": " << bounds.min().transpose();
  EXPECT_TRUE(bounds.max().isApprox(max, 1e-12)) << model.id << ": " << bounds.max().transpose();
}

// Every shipped model file loads on its own and validates without problems.
TEST(DeployModelsTest, EveryModelFileValidates) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(models_dir())) {
    if (entry.path().extension() != ".json") {
      continue;
    }
    ++count;
    const ObjectModel model = load_object_model(entry.path());
    EXPECT_THAT(model.validate(), IsEmpty()) << entry.path();
    EXPECT_EQ(model.id + ".json", entry.path().filename().string());
  }
  EXPECT_EQ(count, 5);
}

// Every model has a convex decomposition, a non-trivial description and sane physics values.
TEST(DeployModelsTest, EveryModelHasPartsAndPhysics) {
  for (const std::string& id : library().ids()) {
    const ObjectModel& model = library().get(id);
    EXPECT_FALSE(model.convex_parts.empty()) << id;
    EXPECT_FALSE(model.description.empty()) << id;
    EXPECT_GT(model.mass_kg, 0.0) << id;
  }
}

// The movable objects have 2 to 8 candidate grasps, with approach and closing axes along the
// object's axes and openings the paper workcell's gripper can make.
TEST(DeployModelsTest, MovableObjectsHaveCandidateGrasps) {
  for (const std::string id : {"castle", "block", "stick"}) {
    const ObjectModel& model = library().get(id);
    EXPECT_GE(model.grasps.size(), 2U) << id;
    EXPECT_LE(model.grasps.size(), 8U) << id;
    for (const Grasp& grasp : model.grasps) {
      EXPECT_LE(grasp.opening_m, 0.085) << id << " " << grasp.id;
      const Eigen::Vector3d approach = grasp.X_OG.linear().col(2);
      EXPECT_NEAR(approach.cwiseAbs().maxCoeff(), 1.0, 1e-12) << id << " " << grasp.id;
    }
  }
}

// The castle: 10 x 6 x 8 cm, frame at the bounding-box centre, crenellated front and back.
TEST(DeployModelsTest, CastleDimensions) {
  const ObjectModel& castle = library().get("castle");
  expect_bounds(castle, {-0.05, -0.03, -0.04}, {0.05, 0.03, 0.04});
  EXPECT_NEAR(castle.shape.volume(), 0.1 * 0.06 * 0.06 + 3 * 0.02 * 0.06 * 0.02, 1e-12);
  const Face& front = castle.shape.faces[castle.shape.find_face("front")];
  EXPECT_EQ(front.loop.size(), 12U);
  EXPECT_TRUE(front.normal_O.isApprox(-Eigen::Vector3d::UnitY()));
  const Face& bottom = castle.shape.faces[castle.shape.find_face("bottom")];
  EXPECT_TRUE(bottom.normal_O.isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(bottom.offset_m, 0.04, 1e-12);  // the plane z = -0.04
  EXPECT_EQ(castle.convex_parts.size(), 4U);  // body + 3 merlons
  EXPECT_EQ(castle.symmetries.size(), 2U);
  // The crenels are empty.
  EXPECT_FALSE(castle.shape.contains({0.02, 0.0, 0.03}));
  EXPECT_TRUE(castle.shape.contains({0.0, 0.0, 0.03}));
}

// The block: 6 x 6 x 4 cm with a 2 x 2 cm through-hole along z.
TEST(DeployModelsTest, BlockDimensions) {
  const ObjectModel& block = library().get("block");
  expect_bounds(block, {-0.03, -0.03, -0.02}, {0.03, 0.03, 0.02});
  EXPECT_NEAR(block.shape.volume(), (0.06 * 0.06 - 0.02 * 0.02) * 0.04, 1e-12);
  EXPECT_EQ(block.shape.faces.size(), 16U);
  EXPECT_FALSE(block.shape.contains({0.0, 0.0, 0.0}));  // the hole
  EXPECT_TRUE(block.shape.contains({0.02, 0.0, 0.0}));
  const Face& hole = block.shape.faces[block.shape.find_face("hole_+x")];
  EXPECT_TRUE(hole.normal_O.isApprox(-Eigen::Vector3d::UnitX()));  // facing into the hole
  EXPECT_EQ(block.convex_parts.size(), 4U);
  EXPECT_EQ(block.symmetries.size(), 8U);
}

// The stick fits the block's hole with a small clearance and has the 8 rotations of a square
// bar.
TEST(DeployModelsTest, StickFitsHole) {
  const ObjectModel& stick = library().get("stick");
  expect_bounds(stick, {-0.0098, -0.0098, -0.05}, {0.0098, 0.0098, 0.05});
  const double hole_width = 0.02;
  const double clearance = hole_width - stick.shape.bounds().sizes().x();
  EXPECT_GT(clearance, 0.0);
  EXPECT_LE(clearance, 0.001);
  EXPECT_EQ(stick.symmetries.size(), 8U);
  EXPECT_EQ(stick.convex_parts.size(), 1U);
}

// The tables' frames are on their top faces: the top is the plane z = 0 with normal +z.
TEST(DeployModelsTest, TableTopsAreAtZeroWithNormalUp) {
  for (const std::string id : {"work_table", "warehouse_table"}) {
    const ObjectModel& table = library().get(id);
    const Face& top = table.shape.faces[table.shape.find_face("top")];
    EXPECT_TRUE(top.normal_O.isApprox(Eigen::Vector3d::UnitZ())) << id;
    EXPECT_NEAR(top.offset_m, 0.0, 1e-15) << id;
    EXPECT_NEAR(table.shape.bounds().max().z(), 0.0, 1e-15) << id;
    EXPECT_EQ(table.convex_parts.size(), 1U) << id;
  }
}

// The shipped paper workcell validates against the shipped models.
TEST(DeployWorkcellsTest, PaperWorkcellValidates) {
  const Workcell cell = Workcell::load(test::paper_workcell(), library());
  EXPECT_THAT(cell.validate(library()), IsEmpty());
}

}  // namespace
}  // namespace apo

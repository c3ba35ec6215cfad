#include "apo/common/workcell.hpp"

#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "test_helpers.hpp"

namespace apo {
namespace {

using nlohmann::json;
using test::thrown_message;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

const ModelLibrary& library() {
  static const ModelLibrary models = ModelLibrary::load_directory(test::models_dir());
  return models;
}

json paper_json() {
  std::ifstream in(test::paper_workcell());
  return json::parse(in);
}

std::string load_error(const json& j) {
  return thrown_message<ParamError>([&] { Workcell::from_json(j, "paper.json", library()); });
}

// The paper workcell has the two tables, three movable objects, sensors and the gripper.
TEST(WorkcellTest, LoadsPaperWorkcell) {
  const Workcell cell = Workcell::load(test::paper_workcell(), library());
  EXPECT_EQ(cell.name, "paper");
  EXPECT_EQ(cell.fixed_objects.size(), 2U);
  ASSERT_EQ(cell.start_objects.size(), 3U);
  EXPECT_EQ(cell.start_objects[0].model_id, "castle");
  EXPECT_EQ(cell.start_objects[1].model_id, "block");
  EXPECT_EQ(cell.start_objects[2].model_id, "stick");
  EXPECT_EQ(cell.work_table_instance_id, "work-table");
  EXPECT_EQ(cell.warehouse_instance_id, "warehouse-table");
  EXPECT_DOUBLE_EQ(cell.transport_height_m, 0.35);
  EXPECT_EQ(cell.range_sensor.intrinsics.width, 640);
  EXPECT_EQ(cell.range_sensor.intrinsics.height, 480);
  EXPECT_DOUBLE_EQ(cell.gripper.max_opening_m, 0.085);
}

// Every start object stands on the warehouse table: its bottom at the table's top.
TEST(WorkcellTest, PaperStartObjectsRestOnWarehouseTable) {
  const Workcell cell = Workcell::load(test::paper_workcell(), library());
  const PlacedObject* warehouse = cell.find(cell.warehouse_instance_id);
  ASSERT_NE(warehouse, nullptr);
  const double top =
      library().get(warehouse->model_id).shape.bounds_in_world(warehouse->X_WO).max().z();
  for (const PlacedObject& object : cell.start_objects) {
    EXPECT_EQ(object.rests_on, "warehouse-table");
    const Eigen::AlignedBox3d box =
        library().get(object.model_id).shape.bounds_in_world(object.X_WO);
    EXPECT_NEAR(box.min().z(), top, 1e-12) << object.instance_id;
  }
}

// The sensors look straight down at the work table from 0.8 m; the warehouse is out of view.
TEST(WorkcellTest, PaperSensorLooksDownAtWorkTable) {
  const Workcell cell = Workcell::load(test::paper_workcell(), library());
  const Sensor& sensor = cell.range_sensor;
  EXPECT_TRUE(sensor.X_WS.linear().col(2).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(sensor.X_WS.translation().z(), 0.8, 1e-15);
  const auto center = project_to_image(sensor, cell.find("work-table")->X_WO.translation());
  ASSERT_TRUE(center.has_value());
  EXPECT_NEAR(center->x(), 319.5, 1e-9);
  EXPECT_NEAR(center->y(), 239.5, 1e-9);
  for (const PlacedObject& object : cell.start_objects) {
    const Eigen::AlignedBox3d box =
        library().get(object.model_id).shape.bounds_in_world(object.X_WO);
    for (int corner = 0; corner < 8; ++corner) {
      const auto kind = static_cast<Eigen::AlignedBox3d::CornerType>(corner);
      EXPECT_FALSE(project_to_image(sensor, box.corner(kind)).has_value()) << object.instance_id;
    }
  }
  EXPECT_TRUE(cell.camera.X_WS.isApprox(sensor.X_WS));
}

// A point behind the sensor does not project.
TEST(WorkcellTest, ProjectRejectsPointBehindSensor) {
  Sensor sensor;
  EXPECT_FALSE(project_to_image(sensor, {0, 0, -1}).has_value());
  const auto uv = project_to_image(sensor, {0.1, 0, 1});
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x(), 319.5 + 80.0, 1e-9);
}

// find() looks up fixed and start objects.
TEST(WorkcellTest, FindsInstances) {
  const Workcell cell = Workcell::load(test::paper_workcell(), library());
  ASSERT_NE(cell.find("stick-1"), nullptr);
  EXPECT_EQ(cell.find("stick-1")->model_id, "stick");
  ASSERT_NE(cell.find("work-table"), nullptr);
  EXPECT_EQ(cell.find("nothing"), nullptr);
}

// An unknown model id is rejected, listing the known ones.
TEST(WorkcellTest, RejectsUnknownModel) {
  json j = paper_json();
  j["start_objects"][0]["model_id"] = "tower";
  EXPECT_THAT(load_error(j),
              HasSubstr("start_objects[0] 'castle-1': unknown model 'tower' (known: block, castle, "
                        "stick, warehouse_table, work_table)"));
}

// Two start objects in the same place interpenetrate.
TEST(WorkcellTest, RejectsInterpenetratingStartObjects) {
  json j = paper_json();
  j["start_objects"][1]["pose"]["position"] = {0.69, -0.1, 0.02};  // block into the castle
  EXPECT_THAT(load_error(j), HasSubstr("start_objects[0] 'castle-1' and start_objects[1] "
                                       "'block-1' interpenetrate"));
}

// Objects whose faces touch do not interpenetrate.
TEST(WorkcellTest, AllowsTouchingObjects) {
  json j = paper_json();
  // The castle spans x in [0.63, 0.73]; the block (6 cm) placed against its +x end.
  j["start_objects"][1]["pose"]["position"] = {0.76, -0.1, 0.02};
  const Workcell cell = Workcell::from_json(j, "paper.json", library());
  EXPECT_THAT(cell.validate(library()), IsEmpty());
}

// A start object hovering above its support does not rest on it.
TEST(WorkcellTest, RejectsFloatingStartObject) {
  json j = paper_json();
  j["start_objects"][2]["pose"]["position"][2] = 0.06;
  EXPECT_THAT(load_error(j),
              HasSubstr("start_objects[2] 'stick-1': does not rest on 'warehouse-table'"));
}

// Duplicate instance ids are rejected.
TEST(WorkcellTest, RejectsDuplicateInstanceId) {
  json j = paper_json();
  j["start_objects"][1]["instance_id"] = "castle-1";
  EXPECT_THAT(load_error(j), HasSubstr("another object has the same instance id"));
}

// The table ids must name fixed objects.
TEST(WorkcellTest, RejectsUnknownTableId) {
  json j = paper_json();
  j["work_table"] = "castle-1";
  EXPECT_THAT(load_error(j), HasSubstr("work_table: 'castle-1' is not a fixed object"));
}

// The transport height must clear every object.
TEST(WorkcellTest, RejectsLowTransportHeight) {
  json j = paper_json();
  j["transport_height_m"] = 0.05;
  EXPECT_THAT(load_error(j), HasSubstr("start_objects[0] 'castle-1': its top (z = 0.08 m) is not "
                                       "below transport_height_m"));
}

// Unknown keys name their path.
TEST(WorkcellTest, RejectsUnknownKey) {
  json j = paper_json();
  j["gripper"]["colour"] = "grey";
  EXPECT_THAT(load_error(j), HasSubstr("unknown key \"gripper.colour\""));
}

// Bad intrinsics are rejected.
TEST(WorkcellTest, RejectsBadIntrinsics) {
  json j = paper_json();
  j["camera"]["intrinsics"]["fx"] = 0.0;
  EXPECT_THAT(load_error(j), HasSubstr("camera: fx and fy must be positive"));
}

// A wrong type in a sensor names the key path.
TEST(WorkcellTest, WrongTypeNamesPath) {
  json j = paper_json();
  j["range_sensor"]["intrinsics"]["width"] = 640.5;
  EXPECT_EQ(
      load_error(j),
      "paper.json: key \"range_sensor.intrinsics.width\": expected integer, got number 640.5");
}

// A gripper too small for every grasp of a start object is rejected.
TEST(WorkcellTest, RejectsGripperThatCannotOpenForAnyGrasp) {
  json j = paper_json();
  j["gripper"]["max_opening_m"] = 0.02;
  EXPECT_THAT(load_error(j), HasSubstr("start_objects[0] 'castle-1': no grasp of model 'castle' "
                                       "opens at most the gripper's max_opening_m"));
}

}  // namespace
}  // namespace apo

#include "apo/common/model_library.hpp"

#include <algorithm>
#include <numbers>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "test_helpers.hpp"

namespace apo {
namespace {

using nlohmann::json;
using test::model_json;
using test::models_dir;
using test::thrown_message;
using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

int face_index(const json& model, const std::string& name) {
  const auto& faces = model["faces"];
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (faces[i]["name"] == name) {
      return static_cast<int>(i);
    }
  }
  ADD_FAILURE() << "no face " << name;
  return 0;
}

std::string parse_error(const json& model, const std::string& source) {
  return thrown_message<ParamError>([&] { object_model_from_json(model, source); });
}

// The shipped directory loads all five models.
TEST(ModelLibraryTest, LoadsShippedDirectory) {
  const ModelLibrary library = ModelLibrary::load_directory(models_dir());
  EXPECT_THAT(library.ids(),
              ElementsAre("block", "castle", "stick", "warehouse_table", "work_table"));
  EXPECT_EQ(library.size(), 5U);
  EXPECT_TRUE(library.contains("castle"));
}

// get() of an unknown id lists the known ones.
TEST(ModelLibraryTest, GetUnknownListsKnownModels) {
  const ModelLibrary library = ModelLibrary::load_directory(models_dir());
  EXPECT_EQ(thrown_message<std::out_of_range>([&] { library.get("tower"); }),
            "unknown model 'tower' (known: block, castle, stick, warehouse_table, work_table)");
}

// find() of an unknown id is null; of a known id the model.
TEST(ModelLibraryTest, FindReturnsNullForUnknown) {
  const ModelLibrary library = ModelLibrary::load_directory(models_dir());
  EXPECT_EQ(library.find("tower"), nullptr);
  ASSERT_NE(library.find("stick"), nullptr);
  EXPECT_EQ(library.find("stick")->id, "stick");
}

// Two files with the same id are rejected, naming both.
TEST(ModelLibraryTest, RejectsDuplicateId) {
  const auto stick = models_dir() / "stick.json";
  EXPECT_THAT(thrown_message<ParamError>([&] {
                ModelLibrary::load_files({stick, stick});
              }),
              HasSubstr("model id 'stick' is already defined by " + stick.string()));
}

// A missing directory is an error naming it.
TEST(ModelLibraryTest, RejectsMissingDirectory) {
  EXPECT_THAT(thrown_message<ParamError>([] { ModelLibrary::load_directory("/nonexistent/apo"); }),
              HasSubstr("model directory '/nonexistent/apo' does not exist"));
}

// A malformed file in a directory is reported with its file name and key path.
TEST(ModelLibraryTest, DirectoryErrorNamesFile) {
  const test::TempDir dir;
  json model = model_json("stick");
  model["mass_kg"] = "heavy";
  const auto file = dir.write("stick.json", model.dump());
  EXPECT_EQ(thrown_message<ParamError>([&] { ModelLibrary::load_directory(dir.path()); }),
            file.string() + ": key \"mass_kg\": expected number, got string");
}

// The stick rotated 90 degrees about its own axis (or flipped end over end) has zero symmetric
// pose error; the castle, with only a 2-fold symmetry, does not.
TEST(ModelLibraryTest, StickRotatedAboutItsAxisHasZeroSymmetricError) {
  const ModelLibrary library = ModelLibrary::load_directory(models_dir());
  const ObjectModel& stick = library.get("stick");
  const Pose X_WO = make_pose_rpy({0.1, 0.2, 0.05}, 0.1, -0.2, 0.7);
  const Pose quarter_turn = X_WO * make_pose_rpy({0, 0, 0}, 0, 0, kPi / 2);
  const Pose flipped = X_WO * make_pose_rpy({0, 0, 0}, kPi, 0, 0);
  EXPECT_NEAR(pose_error(X_WO, quarter_turn, stick.symmetries).rotation_rad, 0.0, 1e-7);
  EXPECT_NEAR(pose_error(X_WO, flipped, stick.symmetries).rotation_rad, 0.0, 1e-7);
  EXPECT_NEAR(pose_error(X_WO, quarter_turn, library.get("castle").symmetries).rotation_rad,
              kPi / 2, 1e-9);
}

// A model with a face removed is open; the error names the file and a face next to the hole.
TEST(ObjectModelJsonTest, OpenModelNamesFaceAdjacentToHole) {
  json model = model_json("stick");
  model["faces"].erase(face_index(model, "top"));
  const std::string message = parse_error(model, "stick.json");
  EXPECT_THAT(message, HasSubstr("stick.json: model 'stick': "));
  EXPECT_THAT(message, HasSubstr("face '+x' (faces[1]): edge 7->5 has no opposite edge 5->7"));
  EXPECT_THAT(message, HasSubstr("the surface is open there"));
}

// A face with a reversed loop is named.
TEST(ObjectModelJsonTest, ReversedFaceIsNamed) {
  json model = model_json("block");
  const int hole = face_index(model, "hole_+x");
  std::vector<int> loop = model["faces"][hole]["loop"];
  std::reverse(loop.begin(), loop.end());
  model["faces"][hole]["loop"] = loop;
  EXPECT_THAT(parse_error(model, "block.json"),
              HasSubstr("face 'hole_+x' (faces[" + std::to_string(hole) + "]) is reversed"));
}

// A non-planar face is named, with the distance.
TEST(ObjectModelJsonTest, NonPlanarFaceIsNamed) {
  json model = model_json("castle");
  // Vertex 6 is a corner of the centre merlon's top; raising it tilts only that face.
  model["vertices"][6][2] = 0.041;
  EXPECT_THAT(parse_error(model, "castle.json"),
              AllOf(HasSubstr("face 'merlon_center_top'"), HasSubstr("is not planar"),
                    HasSubstr("m from the face's plane")));
}

// A loop index out of range names the key path.
TEST(ObjectModelJsonTest, LoopIndexOutOfRangeNamesPath) {
  json model = model_json("stick");
  model["faces"][3]["loop"][2] = 99;
  EXPECT_EQ(parse_error(model, "stick.json"),
            "stick.json: key \"faces[3].loop[2]\": vertex index 99 is out of range (8 vertices)");
}

// A wrong type in a nested array names the element.
TEST(ObjectModelJsonTest, WrongTypeNamesPath) {
  json model = model_json("stick");
  model["vertices"][2][1] = "x";
  EXPECT_EQ(parse_error(model, "stick.json"),
            "stick.json: key \"vertices[2][1]\": expected number, got string");
}

// An unknown key in a grasp names its path.
TEST(ObjectModelJsonTest, UnknownKeyNamesPath) {
  json model = model_json("stick");
  model["grasps"][1]["colour"] = "red";
  EXPECT_THAT(parse_error(model, "stick.json"),
              HasSubstr("stick.json: unknown key \"grasps[1].colour\" (accepted in \"grasps[1]\": "
                        "id, opening_m, pose)"));
}

// A missing required key is named.
TEST(ObjectModelJsonTest, MissingKeyIsNamed) {
  json model = model_json("stick");
  model["faces"][0].erase("name");
  EXPECT_EQ(parse_error(model, "stick.json"),
            "stick.json: key \"faces[0].name\": missing required key");
}

// A grasp pose with a non-unit quaternion names the key path.
TEST(ObjectModelJsonTest, BadGraspQuaternionNamesPath) {
  json model = model_json("stick");
  model["grasps"][0]["pose"]["orientation"] = {0.0, 0.0, 0.5, 0.0};
  EXPECT_THAT(parse_error(model, "stick.json"),
              HasSubstr("key \"grasps[0].pose.orientation\": quaternion norm 0.5 is not 1"));
}

// A rotation that does not map the shape onto itself is not a symmetry.
TEST(ObjectModelJsonTest, RejectsFalseSymmetry) {
  json model = model_json("stick");
  model["symmetries"][1] = {{"axis", {0, 0, 1}}, {"angle_rad", kPi / 4}};
  EXPECT_THAT(parse_error(model, "stick.json"),
              HasSubstr("symmetries[1] does not map the shape onto itself"));
}

// The identity must be among the symmetries.
TEST(ObjectModelJsonTest, RejectsMissingIdentity) {
  json model = model_json("castle");
  model["symmetries"] = {{{"axis", {0, 0, 1}}, {"angle_rad", kPi}}};
  EXPECT_THAT(parse_error(model, "castle.json"), HasSubstr("the identity is missing"));
}

// The symmetries must be closed under composition.
TEST(ObjectModelJsonTest, RejectsSymmetriesThatAreNotAGroup) {
  json model = model_json("stick");
  model["symmetries"] = {{{"axis", {0, 0, 1}}, {"angle_rad", 0.0}},
                         {{"axis", {0, 0, 1}}, {"angle_rad", kPi / 2}}};
  EXPECT_THAT(parse_error(model, "stick.json"), HasSubstr("symmetries are not a group"));
}

// A grasp with a non-positive opening is rejected.
TEST(ObjectModelJsonTest, RejectsNonPositiveOpening) {
  json model = model_json("stick");
  model["grasps"][0]["opening_m"] = -0.01;
  EXPECT_THAT(parse_error(model, "stick.json"),
              HasSubstr("grasps[0] 'top_y': opening_m must be positive"));
}

// Duplicate grasp ids are rejected.
TEST(ObjectModelJsonTest, RejectsDuplicateGraspId) {
  json model = model_json("stick");
  model["grasps"][1]["id"] = "top_y";
  EXPECT_THAT(parse_error(model, "stick.json"),
              HasSubstr("grasps[1] 'top_y': another grasp has the same id"));
}

// Convex parts that do not fill the shape are rejected.
TEST(ObjectModelJsonTest, RejectsIncompleteConvexParts) {
  json model = model_json("block");
  model["convex_parts"].erase(3);
  EXPECT_THAT(parse_error(model, "block.json"), HasSubstr("overlap or leave gaps"));
}

// Mass and albedo are range-checked.
TEST(ObjectModelJsonTest, RejectsBadMassAndAlbedo) {
  json model = model_json("stick");
  model["mass_kg"] = 0.0;
  model["albedo"] = 1.5;
  const std::string message = parse_error(model, "stick.json");
  EXPECT_THAT(message, HasSubstr("mass_kg must be positive"));
  EXPECT_THAT(message, HasSubstr("albedo must be in [0, 1]"));
}

// object_model_to_json writes what object_model_from_json reads back.
TEST(ObjectModelJsonTest, RoundTrip) {
  const ObjectModel castle = load_object_model(models_dir() / "castle.json");
  const ObjectModel back = object_model_from_json(object_model_to_json(castle), "round trip");
  EXPECT_EQ(back.id, castle.id);
  EXPECT_EQ(back.description, castle.description);
  EXPECT_EQ(back.shape.vertices_O, castle.shape.vertices_O);
  ASSERT_EQ(back.shape.faces.size(), castle.shape.faces.size());
  for (std::size_t i = 0; i < castle.shape.faces.size(); ++i) {
    EXPECT_EQ(back.shape.faces[i].loop, castle.shape.faces[i].loop);
    EXPECT_EQ(back.shape.faces[i].name, castle.shape.faces[i].name);
  }
  ASSERT_EQ(back.grasps.size(), castle.grasps.size());
  for (std::size_t i = 0; i < castle.grasps.size(); ++i) {
    EXPECT_EQ(back.grasps[i].id, castle.grasps[i].id);
    EXPECT_TRUE(back.grasps[i].X_OG.isApprox(castle.grasps[i].X_OG, 1e-14));
  }
  ASSERT_EQ(back.symmetries.size(), castle.symmetries.size());
  for (std::size_t i = 0; i < castle.symmetries.size(); ++i) {
    EXPECT_TRUE(back.symmetries[i].isApprox(castle.symmetries[i], 1e-14));
  }
  EXPECT_EQ(back.convex_parts.size(), castle.convex_parts.size());
  EXPECT_EQ(back.mass_kg, castle.mass_kg);
  EXPECT_EQ(back.albedo, castle.albedo);
}

// ModelLibrary::add validates the model.
TEST(ModelLibraryTest, AddRejectsInvalidModel) {
  ModelLibrary library;
  ObjectModel model;
  model.id = "cube";
  model.mass_kg = 1.0;
  model.shape = make_box({0, 0, 0}, {1, 1, 1});
  library.add(model, "code");
  EXPECT_TRUE(library.contains("cube"));
  model.id = "open";
  model.shape.faces.pop_back();
  EXPECT_THAT(thrown_message<ParamError>([&] { library.add(model, "code"); }),
              HasSubstr("code: model 'open': "));
}

// find_grasp looks grasps up by id.
TEST(ObjectModelTest, FindGrasp) {
  const ObjectModel stick = load_object_model(models_dir() / "stick.json");
  ASSERT_NE(stick.find_grasp("top_x"), nullptr);
  EXPECT_EQ(stick.find_grasp("top_x")->id, "top_x");
  EXPECT_EQ(stick.find_grasp("nope"), nullptr);
}

}  // namespace
}  // namespace apo

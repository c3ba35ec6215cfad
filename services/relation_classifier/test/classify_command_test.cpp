#include "apo/relation_classifier/classify_command.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
  nlohmann::json json() const { return nlohmann::json::parse(out); }
};

Outcome run(std::vector<std::string> args, const std::string& input = "") {
  std::istringstream in(input);
  std::ostringstream out;
  std::ostringstream err;
  Outcome r;
  args.insert(args.begin(),
              {"--models", models_dir().string(), "--workcell", workcell_file().string()});
  r.code = classify_command(args, in, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    path_ = std::filesystem::temp_directory_path() / ("apo-classify-" + std::to_string(getpid()) +
                                                      "-" + std::to_string(counter++) + ".json");
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  TempFile(TempFile&&) = delete;
  TempFile& operator=(TempFile&&) = delete;
  std::string path() const { return path_.string(); }

 private:
  static inline int counter = 0;  // NOLINT(readability-identifier-naming)
  std::filesystem::path path_;
};

TEST(relation_classify_command, NormalsFromStdin) {
  const Outcome r = run({"-"}, R"({"normals": [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]})");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = r.json();
  EXPECT_EQ(j["relation"], "E");
  EXPECT_EQ(j["dof"], nlohmann::json({1, 0, 2}));
  EXPECT_EQ(j["contacts"].size(), 4u);
  EXPECT_EQ(j["region"]["maintaining"].size(), 2u);
  EXPECT_EQ(j["region"]["constraining"].size(), 2u);
}

TEST(relation_classify_command, WorldModelFileGivesRelationContactsAndPath) {
  const TempFile file(world_model_to_json(stick_into_block()).dump());
  const Outcome r = run({file.path()});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = r.json();
  EXPECT_EQ(j["relation"], "E");
  EXPECT_EQ(j["dof"], nlohmann::json({1, 0, 2}));
  EXPECT_EQ(j["manipulated_instance_id"], "stick-1");
  ASSERT_EQ(j["contacts"].size(), 4u);
  EXPECT_EQ(j["contacts"][0]["environment_instance_id"], "block-1");
  EXPECT_EQ(j["contacts"][0]["environment_face_name"].get<std::string>().substr(0, 5), "hole_");
  EXPECT_EQ(j["pre_in_scene"], false);
  EXPECT_EQ(j["pre"]["relation"], "S");
  ASSERT_EQ(j["path"].size(), 2u);
  EXPECT_EQ(j["path"][0]["relation"], "S");
  EXPECT_EQ(j["path"][1]["relation"], "E");
  EXPECT_EQ(j["path"][0]["motion_W"], nlohmann::json({0.0, 0.0, -1.0}));
}

TEST(relation_classify_command, PreWorldModelGivesTheSlide) {
  const WorldModel pre = world({table(), object("castle-1", "castle", at(-0.08, 0, 0.04)),
                                object("block-1", "block", at(0.1, 0.0, 0.02))},
                               "", WorldPhase::kPre);
  const TempFile pre_file(world_model_to_json(pre).dump());
  const TempFile post_file(world_model_to_json(block_in_corner()).dump());
  const Outcome r = run({"--pre", pre_file.path(), post_file.path()});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = r.json();
  EXPECT_EQ(j["relation"], "C");
  EXPECT_EQ(j["pre_in_scene"], true);
  ASSERT_EQ(j["path"].size(), 2u);
  EXPECT_EQ(j["path"][0]["relation"], "A");
  EXPECT_EQ(j["path"][1]["relation"], "C");
}

TEST(relation_classify_command, FreeObjectHasTheOneStepPath) {
  const TempFile file(world_model_to_json(castle_in_the_air()).dump());
  const Outcome r = run({file.path()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.json()["relation"], "S");
  EXPECT_EQ(r.json()["path"].size(), 1u);
}

TEST(relation_classify_command, NoPathIsReportedButNotAnError) {
  // A model directory with the shipped models and the test boxes: the enclosed cube is in
  // relation I, which no translation leaves.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("apo-classify-models-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const ModelLibrary& library = shapes().models();
  for (const std::string& id : library.ids()) {
    std::ofstream(dir / (id + ".json")) << object_model_to_json(library.get(id)).dump();
  }
  const TempFile file(world_model_to_json(cube_enclosed()).dump());
  std::istringstream in;
  std::ostringstream out;
  std::ostringstream err;
  const int code = classify_command(
      {"--models", dir.string(), "--workcell", workcell_file().string(), file.path()}, in, out,
      err);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(code, 0) << err.str();
  const nlohmann::json j = nlohmann::json::parse(out.str());
  EXPECT_EQ(j["relation"], "I");
  EXPECT_EQ(j["dof"], nlohmann::json({0, 0, 3}));
  EXPECT_FALSE(j.contains("path"));
  EXPECT_NE(j["path_error"].get<std::string>().find("relation I"), std::string::npos);
}

TEST(relation_classify_command, BadInputExitsWithOne) {
  WorldModel unknown = castle_on_table();
  unknown.objects[1].model_id = "teapot";
  const TempFile file(world_model_to_json(unknown).dump());
  Outcome r = run({file.path()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("teapot"), std::string::npos) << r.err;

  r = run({"-"}, R"({"normals": [[0, 0, 0]]})");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("zero length"), std::string::npos) << r.err;

  r = run({"-"}, R"({"normals": [[0, 0, 1]], "extra": 1})");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("extra"), std::string::npos) << r.err;

  r = run({"-"}, "{\"segment_id\": ");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("parse error"), std::string::npos) << r.err;

  const TempFile sunk(
      world_model_to_json(world({table(), object("block-1", "block", at(0, 0, 0.014))}, "block-1"))
          .dump());
  // 6 mm inside the table: beyond what a correction may fix (5 mm), so no consistent
  // configuration.
  r = run({sunk.path()});
  EXPECT_EQ(r.code, 0) << r.err;
  const nlohmann::json sunk_out = nlohmann::json::parse(r.out);
  EXPECT_EQ(sunk_out.at("status"), "failed");
  EXPECT_NE(sunk_out.at("reason").get<std::string>().find("penetrates 'work-table'"),
            std::string::npos)
      << r.out;
  // As observed (Part I), it is bad input.
  r = run({"--no-correction", sunk.path()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("penetrates 'work-table'"), std::string::npos) << r.err;

  WorldModel unmarked = castle_on_table();
  unmarked.manipulated_instance_id.reset();
  const TempFile none(world_model_to_json(unmarked).dump());
  r = run({none.path()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no manipulated object"), std::string::npos) << r.err;

  r = run({"/nonexistent/world.json"});
  EXPECT_EQ(r.code, 1);
}

TEST(relation_classify_command, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run({}).code, 2);
  EXPECT_EQ(run({"--bogus", "-"}).code, 2);
  EXPECT_EQ(run({"a.json", "b.json"}).code, 2);
  EXPECT_EQ(run({"--pre"}).code, 2);
  const Outcome help = run({"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("usage: apo classify"), std::string::npos);
}

}  // namespace
}  // namespace apo::relation_classifier

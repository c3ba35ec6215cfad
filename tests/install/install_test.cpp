// `cmake --install` gives a deployment that runs: the build tree is installed into a temporary
// prefix, and `P/bin/apo demo` runs the paper's three tasks from there, every one verified, with
// neither the source tree nor the build tree in sight: APO_SOURCE_DIR and APO_BIN_DIR unset, the
// working directory in the temporary folder, and (as root, where unshare(1) is there) both trees
// hidden under an empty tmpfs in a private mount namespace. The installed text files (units,
// configs, launch files, apo.env) must not name either tree.

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"
#include "temp_dir.hpp"

namespace apo {
namespace {

using apo::testing::TempDir;

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The first of `candidates` that is an executable file, or "".
std::string find_tool(std::initializer_list<const char*> candidates) {
  for (const char* c : candidates) {
    if (::access(c, X_OK) == 0) {
      return c;
    }
  }
  return "";
}

// Runs argv to its end; its exit status (nullopt on timeout) and its output.
std::pair<std::optional<int>, std::string> run(const std::vector<std::string>& argv,
                                               std::chrono::milliseconds timeout) {
  testing::Process p(argv);
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto line = p.read_line(500ms)) {
      out += *line + "\n";
    } else if (auto status = p.wait(50ms)) {
      while (auto rest = p.read_line(0ms)) {
        out += *rest + "\n";
      }
      return {status, out + p.stderr_text()};
    }
  }
  return {std::nullopt, out + p.stderr_text()};
}

// `path` is `dir` or inside it.
bool is_within(const fs::path& path, const fs::path& dir) {
  const auto rel = fs::weakly_canonical(path).lexically_relative(fs::weakly_canonical(dir));
  return !rel.empty() && *rel.begin() != "..";
}

class InstallTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    prefix_ = dir_->path() / "prefix";
    auto [status, output] =
        run({APO_CMAKE_COMMAND, "--install", APO_BUILD_DIR, "--prefix", prefix_.string()}, 300s);
    install_status_ = status;
    install_output_ = output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { ASSERT_EQ(install_status_, std::optional<int>(0)) << install_output_; }

  static TempDir* dir_;
  static fs::path prefix_;
  static std::optional<int> install_status_;
  static std::string install_output_;
};

TempDir* InstallTest::dir_ = nullptr;
fs::path InstallTest::prefix_;
std::optional<int> InstallTest::install_status_;
std::string InstallTest::install_output_;

TEST_F(InstallTest, InstallsTheBinariesDataAndUnits) {
  for (const char* program :
       {"apo", "apo-sensor-sim", "apo-segmenter", "apo-recognizer-pcl", "apo-recognizer-ppf",
        "apo-relation-classifier", "apo-planner", "apo-executor", "apo-recorder"}) {
    EXPECT_EQ(::access((prefix_ / "bin" / program).c_str(), X_OK), 0) << program;
  }
  const fs::path share = prefix_ / "share" / "apo";
  for (const char* file :
       {"models/castle.json", "models/block.json", "models/stick.json", "workcells/paper.json",
        "workcells/kit.json", "scenarios/paper.json", "fastdds/loopback.xml",
        "fastdds/discovery_client.xml", "launch/pipeline.json", "launch/discovery.json"}) {
    EXPECT_TRUE(fs::is_regular_file(share / file)) << file;
  }
  for (const char* file : {"apo.env", "sensor_sim.json", "segmenter.json", "recognizer_pcl.json",
                           "recognizer_ppf.json", "relation_classifier.json", "planner.json",
                           "executor.json", "recorder.json"}) {
    EXPECT_TRUE(fs::is_regular_file(prefix_ / "etc" / "apo" / file)) << file;
  }
  EXPECT_TRUE(fs::is_regular_file(prefix_ / "lib" / "sysusers.d" / "apo.conf"));
  EXPECT_TRUE(fs::is_regular_file(prefix_ / "lib" / "systemd" / "system" / "apo.target"));
}

// Every installed text file names the prefix, never the source or build tree; every program and
// file a unit names exists.
TEST_F(InstallTest, InstalledFilesNamePathsUnderThePrefix) {
  std::size_t checked = 0;
  for (const char* sub : {"etc", "share", "lib"}) {
    for (const auto& entry : fs::recursive_directory_iterator(prefix_ / sub)) {
      if (!entry.is_regular_file()) {
        continue;
      }
      const std::string text = read_file(entry.path());
      EXPECT_EQ(text.find(APO_SOURCE_TREE), std::string::npos)
          << entry.path() << " names the source tree " << APO_SOURCE_TREE;
      EXPECT_EQ(text.find(APO_BUILD_DIR), std::string::npos)
          << entry.path() << " names the build tree " << APO_BUILD_DIR;
      if (entry.path().extension() == ".json") {  // configs, launch files, data
        EXPECT_EQ(text.find("../deploy"), std::string::npos) << entry.path();
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 30u);

  std::size_t units = 0;
  for (const auto& entry : fs::directory_iterator(prefix_ / "lib" / "systemd" / "system")) {
    if (entry.path().extension() != ".service") {
      continue;
    }
    ++units;
    std::istringstream in(read_file(entry.path()));
    for (std::string line; std::getline(in, line);) {
      if (line.starts_with("ExecStart=") && line.find("fast-discovery-server") == line.npos) {
        // "ExecStart=P/bin/apo-x --config P/etc/apo/x.json"; %i of the recognizer template.
        std::istringstream words(line.substr(10));
        std::string program, flag, config;
        words >> program >> flag >> config;
        for (const std::string impl : {"pcl", "ppf"}) {
          std::string p = program, c = config;
          for (std::string* s : {&p, &c}) {
            if (const auto at = s->find("%i"); at != std::string::npos) {
              s->replace(at, 2, impl);
            }
          }
          EXPECT_TRUE(is_within(p, prefix_ / "bin")) << line;
          EXPECT_EQ(::access(p.c_str(), X_OK), 0) << entry.path() << ": " << p;
          EXPECT_EQ(flag, "--config") << line;
          EXPECT_TRUE(fs::is_regular_file(c)) << entry.path() << ": " << c;
        }
      }
      if (line.starts_with("EnvironmentFile=")) {
        EXPECT_TRUE(fs::is_regular_file(line.substr(16))) << entry.path() << ": " << line;
      }
    }
  }
  EXPECT_GE(units, 8u);
}

TEST_F(InstallTest, InstalledDemoVerifiesThePapersTasks) {
  const fs::path summary_file = dir_->path() / "summary.json";
  const fs::path work = dir_->path() / "work";
  fs::create_directories(work);
  const std::string env = find_tool({"/usr/bin/env", "/bin/env"});
  ASSERT_FALSE(env.empty()) << "env(1) not found";
  std::vector<std::string> argv = {env,
                                   "-u",
                                   "APO_SOURCE_DIR",
                                   "-u",
                                   "APO_BIN_DIR",
                                   "-u",
                                   "APO_FASTDDS_PROFILE",
                                   "-C",
                                   work.string(),
                                   "TMPDIR=" + work.string(),
                                   (prefix_ / "bin" / "apo").string(),
                                   "demo",
                                   "paper",
                                   "--time-scale",
                                   "4",
                                   "--domain",
                                   std::to_string(testing::test_domain()),
                                   "--summary",
                                   summary_file.string()};
  // As root, hide both trees: a read of either fails instead of passing unnoticed.
  const std::string unshare = find_tool({"/usr/bin/unshare", "/bin/unshare"});
  const bool hide = ::geteuid() == 0 && !unshare.empty() &&
                    !is_within(dir_->path(), APO_SOURCE_TREE) &&
                    !is_within(dir_->path(), APO_BUILD_DIR);
  if (hide) {
    std::vector<std::string> wrapper = {
        unshare, "--mount", "--propagation", "private", "/bin/sh", "-c",
        // Each tree (the build tree may lie inside the source tree: mounted over first, so it
        // stays reachable until the source tree is covered too).
        "mount -t tmpfs -o ro,size=4k apo-hidden \"$1\" && mount -t tmpfs -o ro,size=4k "
        "apo-hidden \"$2\" && shift 2 && exec \"$@\"",
        "sh", APO_BUILD_DIR, APO_SOURCE_TREE};
    argv.insert(argv.begin(), wrapper.begin(), wrapper.end());
  } else {
    std::cerr << "[ note ] not root or no unshare(1): the trees stay visible to the demo\n";
  }
  auto [status, output] = run(argv, 300s);
  ASSERT_TRUE(status.has_value()) << "apo demo did not end\n" << output;
  EXPECT_EQ(*status, 0) << output;
  ASSERT_TRUE(fs::exists(summary_file)) << output;
  const nlohmann::json summary = nlohmann::json::parse(read_file(summary_file));
  EXPECT_TRUE(summary.at("ok").get<bool>()) << summary.at("error") << "\n" << output;
  EXPECT_EQ(summary.at("scenario"), "paper");
  EXPECT_EQ(summary.at("scenario_file").get<std::string>(),
            (prefix_ / "share" / "apo" / "scenarios" / "paper.json").string());
  EXPECT_EQ(summary.at("tasks_expected"), 3);
  EXPECT_EQ(summary.at("tasks_ok"), 3) << output;
  ASSERT_EQ(summary.at("tasks").size(), 3u) << output;
  std::set<std::uint64_t> segments;
  for (const auto& task : summary.at("tasks")) {
    SCOPED_TRACE("task " + task.at("segment_id").dump());
    segments.insert(task.at("segment_id").get<std::uint64_t>());
    ASSERT_TRUE(task.at("execution").is_object()) << output;
    EXPECT_EQ(task.at("execution").at("verdict"), "verified") << task.at("problems").dump();
    EXPECT_TRUE(task.at("verified").get<bool>());
  }
  EXPECT_EQ(segments, (std::set<std::uint64_t>{1, 2, 3}));
  // Every stage ran from the prefix.
  for (const auto& stage : summary.at("stages")) {
    const std::string program = stage.at("command").at(0);
    EXPECT_TRUE(is_within(program, prefix_ / "bin")) << program;
  }
}

}  // namespace
}  // namespace apo

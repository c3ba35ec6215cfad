// The installed units under a real systemd: the build tree is installed (DESTDIR, prefix
// /srv/apo) and a throw-away container is booted with systemd as its PID 1 (DESIGN.md, "Platform
// facts": the host's /usr, a tmpfs root, loopback only, the installation bound read-only at
// /srv/apo). Inside, the `apo` user is created from the installed sysusers.d file, the units are
// copied to /etc/systemd/system and apo.target is started with the paper scenario (the installed
// sensor_sim.json plays deploy/scenarios/paper.json in real time). Checked: every unit active
// under its sandbox; three verified execution results; the recognizer killed mid-run (systemd
// restarts it) and still three; the PPF recognizer instead of the PCL one, enabled and swapped
// live; a broken config stopped by the start limit with its error in the journal.
//
// Skipped (and says so) where systemd-nspawn or nsenter is missing or the test is not root.
// Everything it starts lives in the container, which it ends by signalling the nspawn process
// it started.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"

namespace apo::systemd_test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// The container has its own network and /dev/shm; a domain of its own all the same, outside
// the 1..200 that testing::test_domain() hands out.
constexpr int kDomain = 222;
constexpr const char* kPrefix = "/srv/apo";
// Every stage of the paper's pipeline, plus the recorder and the discovery server (each unit
// runs under the sandbox); the recognizer instance is added per run.
const std::vector<std::string> kUnits = {
    "apo-sensor-sim.service", "apo-segmenter.service", "apo-relation-classifier.service",
    "apo-planner.service",    "apo-executor.service",  "apo-recorder.service",
    "apo-discovery.service"};

std::string find_program(const std::string& name) {
  for (const char* dir : {"/usr/bin", "/usr/sbin", "/bin", "/sbin"}) {
    const fs::path p = fs::path(dir) / name;
    if (::access(p.c_str(), X_OK) == 0) {
      return p.string();
    }
  }
  return "";
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Result {
  std::optional<int> status;  // nullopt: timed out (and killed)
  std::string output;         // stdout, then stderr
  bool ok() const { return status == 0; }
};

// Runs argv to its end (or `timeout`), its output collected.
Result run(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
           std::map<std::string, std::string> env = {}) {
  testing::Process p(argv, std::move(env));
  Result r;
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (auto line = p.read_line(200ms)) {
      r.output += *line + "\n";
    } else if ((r.status = p.wait(50ms))) {
      while (auto rest = p.read_line(0ms)) {
        r.output += *rest + "\n";
      }
      break;
    }
  }
  r.output += p.stderr_text();
  return r;
}

// The pid of a child of `parent` whose command name is `comm`, or 0.
pid_t child_named(pid_t parent, const std::string& comm) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    // /proc/PID/stat: "pid (comm) state ppid ..."; comm may hold spaces and parentheses.
    const std::string stat = read_file(entry.path() / "stat");
    const auto open = stat.find('(');
    const auto close = stat.rfind(')');
    if (open == std::string::npos || close == std::string::npos) {
      continue;
    }
    std::istringstream rest(stat.substr(close + 2));
    std::string state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent && stat.substr(open + 1, close - open - 1) == comm) {
      return static_cast<pid_t>(std::stol(name));
    }
  }
  return 0;
}

// A container booted with systemd-nspawn; its console goes to a file.
class Container {
 public:
  Container(const std::string& nspawn, const std::string& name, const fs::path& install,
            const fs::path& console_log)
      : console_log_(console_log),
        process_({"/bin/sh", "-c", "exec \"$@\" >\"$0\" 2>&1 </dev/null", console_log.string(),
                  nspawn, "-q", "-D", "/", "--volatile=yes", "--private-network", "--register=no",
                  "--keep-unit", "-M", name, "--bind-ro=/etc/alternatives",
                  "--bind-ro=" + install.string() + ":" + kPrefix, "-b", "systemd.firstboot=off"}) {
  }

  ~Container() {
    // SIGTERM: nspawn asks the container's systemd to power off; SIGKILL after 30 s.
    process_.signal(SIGTERM);
    if (!process_.wait(30s)) {
      process_.signal(SIGKILL);
      process_.wait(10s);
    }
  }
  Container(const Container&) = delete;
  Container& operator=(const Container&) = delete;

  // Waits for the container's PID 1 and for its boot to finish; an error message, or "".
  std::string boot(const std::string& nsenter, std::chrono::seconds timeout) {
    nsenter_ = nsenter;
    const auto deadline = Clock::now() + timeout;
    while (pid1_ == 0) {
      if (process_.wait(0ms)) {
        return "systemd-nspawn ended:\n" + read_file(console_log_);
      }
      if (Clock::now() >= deadline) {
        return "no systemd child of systemd-nspawn:\n" + read_file(console_log_);
      }
      pid1_ = child_named(process_.pid(), "systemd");
      std::this_thread::sleep_for(100ms);  // polling /proc: nothing to wait on
    }
    std::string state;
    while (Clock::now() < deadline) {
      state = exec({"systemctl", "is-system-running", "--wait"}, 60s).output;
      if (state.starts_with("running") || state.starts_with("degraded")) {
        return "";
      }
      std::this_thread::sleep_for(200ms);  // its manager is not up yet
    }
    return "the container did not finish booting (" + state + "):\n" + read_file(console_log_);
  }

  // Runs argv inside the container (all of its namespaces), with a plain environment.
  Result exec(const std::vector<std::string>& argv, std::chrono::milliseconds timeout) const {
    std::vector<std::string> all = {nsenter_,
                                    "-t",
                                    std::to_string(pid1_),
                                    "-m",
                                    "-u",
                                    "-i",
                                    "-n",
                                    "-p",
                                    "--",
                                    "/usr/bin/env",
                                    "-i",
                                    "PATH=/usr/sbin:/usr/bin:/sbin:/bin",
                                    "LANG=C.UTF-8",
                                    "SYSTEMD_COLORS=0",
                                    "SYSTEMD_PAGER="};
    all.insert(all.end(), argv.begin(), argv.end());
    return run(all, timeout);
  }
  Result sh(const std::string& script, std::chrono::milliseconds timeout = 60s) const {
    return exec({"/bin/sh", "-c", script}, timeout);
  }

  std::string console() const { return read_file(console_log_); }

 private:
  fs::path console_log_;
  testing::Process process_;
  std::string nsenter_;
  pid_t pid1_ = 0;
};

// One execution result as `apo topic echo --full` prints it.
struct ExecutionResult {
  std::uint64_t segment_id = 0;
  std::string verdict;
  std::string reason;
};

class NspawnTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (::geteuid() != 0) {
      skip_ = "not root: systemd-nspawn needs root";
      return;
    }
    const std::string nspawn = find_program("systemd-nspawn");
    const std::string nsenter = find_program("nsenter");
    if (nspawn.empty() || nsenter.empty()) {
      skip_ = "systemd-nspawn or nsenter missing (Debian packages systemd-container, util-linux)";
      return;
    }
    std::string pattern = (fs::temp_directory_path() / "apo-nspawn-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      setup_error_ = "mkdtemp failed";
      return;
    }
    dir_ = pattern;
    const fs::path destdir = dir_ / "root";
    const Result install = run({APO_CMAKE_COMMAND, "--install", APO_BUILD_DIR, "--prefix", kPrefix},
                               600s, {{"DESTDIR", destdir.string()}});
    if (!install.ok()) {
      setup_error_ = "cmake --install failed:\n" + install.output;
      return;
    }
    const fs::path install_dir = destdir / fs::path(kPrefix).relative_path();
    // This test's domain, in the installed environment file.
    const fs::path env_file = install_dir / "etc" / "apo" / "apo.env";
    std::string env = read_file(env_file);
    const auto at = env.find("\nAPO_DOMAIN_ID=");
    if (at == std::string::npos) {
      setup_error_ = env_file.string() + " sets no APO_DOMAIN_ID";
      return;
    }
    env.replace(at, env.find('\n', at + 1) - at, "\nAPO_DOMAIN_ID=" + std::to_string(kDomain));
    std::ofstream(env_file) << env;

    container_ = std::make_unique<Container>(nspawn, "apo-nspawn-" + std::to_string(::getpid()),
                                             install_dir, dir_ / "console.log");
    if (std::string error = container_->boot(nsenter, 180s); !error.empty()) {
      setup_error_ = error;
      return;
    }
    const std::string prefix = kPrefix;
    const Result prepare = container_->sh(
        "set -e; systemd-sysusers " + prefix + "/lib/sysusers.d/apo.conf; cp " + prefix +
        "/lib/systemd/system/apo* /etc/systemd/system/; systemctl daemon-reload");
    if (!prepare.ok()) {
      setup_error_ = "preparing the container failed:\n" + prepare.output;
    }
  }

  static void TearDownTestSuite() {
    container_.reset();
    if (!dir_.empty()) {
      std::error_code ec;
      fs::remove_all(dir_, ec);
    }
  }

  void SetUp() override {
    if (!skip_.empty()) {
      GTEST_SKIP() << skip_;
    }
    ASSERT_TRUE(setup_error_.empty()) << setup_error_;
  }

  const Container& container() const { return *container_; }

  // The last lines of the APO units' journal, for failure messages.
  std::string journal() const {
    return "--- journal ---\n" + container()
                                     .exec({"journalctl", "--no-pager", "-o", "short-monotonic",
                                            "-n", "150", "-u", "apo*"},
                                           30s)
                                     .output;
  }

  // A fresh pipeline with recognizer `impl`: apo.target stopped, the state the stages keep in
  // /var/lib/apo removed, the units enabled, apo.target started, every unit active.
  void start_pipeline(const std::string& impl) {
    const std::string other = impl == "pcl" ? "ppf" : "pcl";
    std::string units;
    for (const std::string& u : kUnits) {
      units += " " + u;
    }
    const Result r = container().sh(
        "set -e; systemctl stop apo.target 'apo-recognizer@*'; systemctl reset-failed; "
        "rm -rf /var/lib/apo; systemctl disable --quiet apo-recognizer@" +
        other + ".service; systemctl enable --quiet" + units + " apo-recognizer@" + impl +
        ".service; systemctl start apo.target");
    ASSERT_TRUE(r.ok()) << r.output << journal();
    ASSERT_TRUE(wait_active(recognizer(impl), 120s)) << journal();
  }

  static std::string recognizer(const std::string& impl) {
    return "apo-recognizer@" + impl + ".service";
  }

  // Waits until every unit (and `also`) is active; false (with each state printed) on timeout.
  bool wait_active(const std::string& also, std::chrono::seconds timeout) const {
    std::vector<std::string> argv = {"systemctl", "is-active"};
    argv.insert(argv.end(), kUnits.begin(), kUnits.end());
    argv.push_back(also);
    const auto deadline = Clock::now() + timeout;
    Result r;
    while (Clock::now() < deadline) {
      r = container().exec(argv, 30s);
      if (r.ok()) {
        return true;
      }
      std::this_thread::sleep_for(250ms);  // polling systemd's unit state
    }
    std::cerr << "units not active:\n" << r.output;
    return false;
  }

  std::string show(const std::string& unit, const std::string& property) const {
    std::string value = container().exec({"systemctl", "show", "-P", property, unit}, 30s).output;
    while (!value.empty() && value.back() == '\n') {
      value.pop_back();
    }
    return value;
  }

  // The first `count` samples on apo/execution/result (transient local: earlier ones too).
  // `apo topic echo` runs as the services' user: Fast DDS creates its shared-memory ports with
  // mode 0644, so a participant of another user (root here) cannot be written to over shared
  // memory, and a writer that tries blocks (deploy/README.md, "Hardening").
  std::vector<ExecutionResult> results(std::size_t count, std::chrono::seconds timeout) const {
    const Result r = container().exec(
        {"setpriv", "--reuid=apo", "--regid=apo", "--init-groups",
         std::string(kPrefix) + "/bin/apo", "topic", "echo", "apo/execution/result", "--full",
         "--count", std::to_string(count), "--timeout", std::to_string(timeout.count()), "--domain",
         std::to_string(kDomain)},
        timeout + 30s);
    std::vector<ExecutionResult> out;
    std::istringstream in(r.output);
    for (std::string line; std::getline(in, line);) {
      if (!line.starts_with("{")) {
        continue;
      }
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object() && j.contains("segment_id")) {
        out.push_back({j.at("segment_id").get<std::uint64_t>(), j.value("verdict", ""),
                       j.value("reason", "")});
      }
    }
    if (out.size() < count) {
      std::cerr << "apo topic echo: " << r.output;
    }
    return out;
  }

  // Three results, one per task of the paper (segments 1, 2, 3), each verified.
  void expect_paper_verified(const std::vector<ExecutionResult>& got) const {
    std::set<std::uint64_t> verified;
    std::string seen;
    for (const ExecutionResult& r : got) {
      seen += "segment " + std::to_string(r.segment_id) + ": " + r.verdict + " " + r.reason + "\n";
      if (r.verdict == "verified") {
        verified.insert(r.segment_id);
      }
    }
    EXPECT_EQ(got.size(), 3u) << seen << journal();
    EXPECT_EQ(verified, (std::set<std::uint64_t>{1, 2, 3})) << seen << journal();
  }

  static inline std::string skip_;
  static inline std::string setup_error_;
  static inline fs::path dir_;
  static inline std::unique_ptr<Container> container_;
};

TEST_F(NspawnTest, PaperVerifiedWithEveryUnitActiveAndSandboxed) {
  start_pipeline("pcl");
  expect_paper_verified(results(3, 240s));
  // The units are still up after the scenario, and run as the apo user under their sandbox.
  EXPECT_TRUE(wait_active(recognizer("pcl"), 10s)) << journal();
  for (const std::string& unit : kUnits) {
    SCOPED_TRACE(unit);
    EXPECT_EQ(show(unit, "User"), "apo");
    EXPECT_EQ(show(unit, "ProtectSystem"), "strict");
    EXPECT_EQ(show(unit, "PrivateDevices"), "yes");
    EXPECT_EQ(show(unit, "NRestarts"), "0") << journal();
    // systemd's own view of the loaded unit, as `systemd-analyze security UNIT` prints it.
    const Result score =
        container().exec({"systemd-analyze", "security", "--threshold=30", unit}, 60s);
    EXPECT_TRUE(score.ok()) << score.output;
  }
  // The recorder wrote its recording into its state directory.
  const Result recordings = container().sh("ls /var/lib/apo/recordings/");
  EXPECT_NE(recordings.output.find(".mcap"), std::string::npos) << recordings.output << journal();
}

TEST_F(NspawnTest, RecognizerKilledMidRunStillVerifiesEveryTask) {
  start_pipeline("pcl");
  ASSERT_GE(results(1, 240s).size(), 1u) << journal();  // task 1 done: the person is at task 2
  const Result kill = container().exec({"systemctl", "kill", "-s", "KILL", recognizer("pcl")}, 30s);
  ASSERT_TRUE(kill.ok()) << kill.output;
  expect_paper_verified(results(3, 240s));
  EXPECT_EQ(show(recognizer("pcl"), "NRestarts"), "1") << journal();
  EXPECT_EQ(show(recognizer("pcl"), "ActiveState"), "active") << journal();
}

TEST_F(NspawnTest, PpfRecognizerEnabledInsteadOfPcl) {
  start_pipeline("ppf");
  expect_paper_verified(results(3, 240s));
  EXPECT_EQ(show(recognizer("pcl"), "ActiveState"), "inactive");
}

TEST_F(NspawnTest, RecognizerSwappedLiveFromPclToPpf) {
  start_pipeline("pcl");
  ASSERT_GE(results(1, 240s).size(), 1u) << journal();
  const Result swap = container().sh("set -e; systemctl stop " + recognizer("pcl") +
                                     "; systemctl start " + recognizer("ppf"));
  ASSERT_TRUE(swap.ok()) << swap.output << journal();
  expect_paper_verified(results(3, 240s));
  EXPECT_EQ(show(recognizer("ppf"), "ActiveState"), "active") << journal();
}

// A unit whose service cannot start (its config is missing) is started at most StartLimitBurst
// times within StartLimitIntervalSec, then left failed with its error logged. (systemd 252 keeps
// the last failure, 'exit-code', as the unit's Result and counts the refused restart too.)
TEST_F(NspawnTest, BrokenConfigStopsAtTheStartLimit) {
  const std::string prefix = kPrefix;
  const Result setup = container().sh(
      "set -e; systemctl stop apo.target 'apo-recognizer@*'; systemctl reset-failed; "
      "mkdir -p /etc/systemd/system/apo-planner.service.d; printf '[Service]\\nExecStart=\\n"
      "ExecStart=" +
      prefix + "/bin/apo-planner --config " + prefix +
      "/etc/apo/missing.json\\n' > /etc/systemd/system/apo-planner.service.d/broken.conf; "
      "systemctl daemon-reload; systemctl start apo-planner.service || true");
  ASSERT_TRUE(setup.ok()) << setup.output;
  const auto journal_of_planner = [&] {
    return container()
        .exec({"journalctl", "--no-pager", "-o", "cat", "-u", "apo-planner.service"}, 30s)
        .output;
  };
  const auto deadline = Clock::now() + 120s;
  std::string log;
  while (Clock::now() < deadline &&
         (log = journal_of_planner()).find("Start request repeated too quickly") ==
             std::string::npos) {
    std::this_thread::sleep_for(250ms);  // polling the journal
  }
  EXPECT_NE(log.find("Start request repeated too quickly"), std::string::npos) << log;
  EXPECT_EQ(show("apo-planner.service", "ActiveState"), "failed");
  EXPECT_EQ(show("apo-planner.service", "NRestarts"), "5") << log;
  // Five runs, each with its error.
  std::size_t runs = 0;
  for (std::size_t at = log.find("missing.json"); at != std::string::npos;
       at = log.find("missing.json", at + 1)) {
    ++runs;
  }
  EXPECT_GE(runs, 5u) << log;
  std::size_t exits = 0;
  for (std::size_t at = log.find("Main process exited"); at != std::string::npos;
       at = log.find("Main process exited", at + 1)) {
    ++exits;
  }
  EXPECT_EQ(exits, 5u) << log;
  container().sh(
      "rm -r /etc/systemd/system/apo-planner.service.d; systemctl daemon-reload; "
      "systemctl reset-failed");
}

}  // namespace
}  // namespace apo::systemd_test

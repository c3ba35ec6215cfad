// apo bag across processes (issue 6):
// - traffic published by `apo topic pub` is recorded by `apo-bag record` as the wire's CDR with
//   the topics' QoS, and `apo-bag play` replays it into `apo topic echo` with identical payloads;
// - a recorder killed mid-recording leaves a file readable up to its last chunk, and `reindex`
//   restores it; truncated, CRC-corrupted and non-MCAP files give clear errors on every verb;
// - world models recorded around apo-relation-classifier (and apo-planner, when built) and replayed
//   into fresh ones give the same transitions and plans, payload for payload (the stages are
//   deterministic);
// - `apo-bag play --reliable` delivers every one of many camera frames played fast into a
//   reliable reader, and reports (exit 1) a reader that stops acknowledging.

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/dds/conversions.hpp"
#include "apo/dds/participant.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "apo/recorder/check.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/writer.hpp"
#include "conversions.hpp"
#include "process.hpp"
#include "raw_type.hpp"
#include "temp_dir.hpp"

namespace apo {
namespace {

using apo::testing::TempDir;

using namespace std::chrono_literals;
using testing::Process;
using Json = nlohmann::json;

std::string bin(const std::string& name) { return testing::bin_dir() + "/" + name; }

std::map<std::string, std::string> domain_env() {
  return {{"APO_DOMAIN_ID", std::to_string(testing::test_domain())}};
}

// Polls a file a process is writing (there is nothing else to wait on) until pred holds.
bool eventually(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return false;
    }
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

// Messages per topic in a file being written (read as a truncated file: up to its last chunk).
std::map<std::string, std::uint64_t> live_counts(const std::string& path) {
  std::map<std::string, std::uint64_t> counts;
  try {
    const recorder::McapReader reader(path);
    for (const auto& [id, c] : reader.summary().channels) {
      const auto it = reader.summary().statistics.channel_message_counts.find(id);
      counts[c.topic] =
          it == reader.summary().statistics.channel_message_counts.end() ? 0 : it->second;
    }
  } catch (const recorder::McapError&) {
    // not even the header yet
  }
  return counts;
}

// The decoded messages of `topic`, as JSON.
std::vector<Json> recorded(const std::string& path, const std::string& topic) {
  std::vector<Json> out;
  const recorder::McapReader reader(path);
  recorder::ReadOptions only;
  only.topics = std::set<std::string>{topic};
  reader.read_messages(only, [&](const recorder::MessageView& m) {
    const auto j = recorder::cdr_to_json(m.schema->name, m.data);
    EXPECT_TRUE(j.has_value()) << topic;
    out.push_back(j.value_or(Json()));
    return true;
  });
  return out;
}

// What `apo topic echo --full` prints, normalized through the message type.
template <class T>
Json normalized(const std::string& line) {
  return msg::to_json(msg::from_json<T>(Json::parse(line)));
}

TEST(BagTest, RecordsPublishedTrafficAndReplaysItIntoEcho) {
  TempDir dir;
  const std::string file = (dir / "traffic.mcap").string();
  const auto world = msg::testing::sample<msg::WorldModel>();
  const auto image = msg::testing::sample<msg::Image>();
  const auto status = msg::testing::sample<msg::ServiceStatus>();
  const Json world_json = msg::to_json(world);
  const Json image_json = msg::to_json(image);
  const Json status_json = msg::to_json(status);

  Process rec({bin("apo-bag"), "record", "apo/world/model", "apo/camera/image", "apo/status", "-o",
               file, "--chunk-duration", "0.1"},
              domain_env());
  ASSERT_TRUE(rec.wait_for_stderr("[info] recording 3 topics", 30s)) << rec.stderr_text();
  {
    const auto pub = [&](const std::string& topic, const Json& j, const char* count) {
      return std::make_unique<Process>(
          std::vector<std::string>{bin("apo"), "topic", "pub", topic,
                                   "@" + dir.write(topic.substr(4, 5) + ".json", j.dump()).string(),
                                   "--count", count, "--rate", "10", "--wait-readers", "1"},
          domain_env());
    };
    auto pub_world = pub("apo/world/model", world_json, "3");
    auto pub_image = pub("apo/camera/image", image_json, "10");
    auto pub_status = pub("apo/status", status_json, "3");
    // Best effort: a frame sent before the recorder's reader knows the writer is lost; the
    // reliable topics arrive whole.
    ASSERT_TRUE(eventually(
        [&] {
          auto c = live_counts(file);
          return c["apo/world/model"] == 3 && c["apo/status"] == 3 && c["apo/camera/image"] >= 8;
        },
        30s))
        << rec.stderr_text();
  }  // the publishers end here
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(30s), 0) << rec.stderr_text();

  // The file: valid, the wire's CDR with the topics' QoS and times.
  const recorder::CheckReport check = recorder::check_file(file);
  ASSERT_TRUE(check.ok()) << check.problems.front();
  const recorder::McapReader reader(file);
  const auto& s = reader.summary();
  for (const auto& [topic, preset, reliability] :
       {std::tuple{"apo/world/model", "state", "reliable"},
        std::tuple{"apo/camera/image", "sensor_data", "best_effort"},
        std::tuple{"apo/status", "status", "reliable"}}) {
    const recorder::Channel* c = s.channel(topic);
    ASSERT_NE(c, nullptr) << topic;
    EXPECT_EQ(c->message_encoding, "cdr");
    EXPECT_EQ(c->metadata.at("qos_preset"), preset);
    EXPECT_EQ(c->metadata.at("reliability"), reliability);
    EXPECT_EQ(s.schema_of(*c)->encoding, "omgidl");
  }
  reader.read_messages({}, [&](const recorder::MessageView& m) {
    EXPECT_LE(m.header.publish_time, m.header.log_time);
    EXPECT_EQ(m.data[1], 0x01);  // CDR little endian, as on the wire
    return true;
  });
  for (const Json& j : recorded(file, "apo/world/model")) {
    EXPECT_EQ(j, world_json);
  }
  for (const Json& j : recorded(file, "apo/status")) {
    EXPECT_EQ(j, status_json);
  }
  const auto images = recorded(file, "apo/camera/image");
  for (const Json& j : images) {
    EXPECT_EQ(j, image_json);
  }

  // Replay into echo (the publishers are gone: only the player publishes now).
  Process echo_world(
      {bin("apo"), "topic", "echo", "apo/world/model", "--full", "--count", "3", "--timeout", "30"},
      domain_env());
  Process echo_status(
      {bin("apo"), "topic", "echo", "apo/status", "--full", "--count", "3", "--timeout", "30"},
      domain_env());
  Process echo_image({bin("apo"), "topic", "echo", "apo/camera/image", "--full", "--count", "1",
                      "--timeout", "30"},
                     domain_env());
  Process play({bin("apo-bag"), "play", file, "--wait-for-readers", "1", "--rate", "2"},
               domain_env());
  EXPECT_EQ(play.wait(60s), 0) << play.stderr_text();
  EXPECT_NE(play.stderr_text().find("played " + std::to_string(3 + 3 + images.size())),
            std::string::npos)
      << play.stderr_text();
  for (int i = 0; i < 3; ++i) {
    const auto line = echo_world.read_line(30s);
    ASSERT_TRUE(line) << echo_world.stderr_text();
    EXPECT_EQ(normalized<msg::WorldModel>(*line), world_json);
  }
  for (int i = 0; i < 3; ++i) {
    const auto line = echo_status.read_line(30s);
    ASSERT_TRUE(line) << echo_status.stderr_text();
    EXPECT_EQ(normalized<msg::ServiceStatus>(*line), status_json);
  }
  const auto line = echo_image.read_line(30s);
  ASSERT_TRUE(line) << echo_image.stderr_text();
  EXPECT_EQ(normalized<msg::Image>(*line), image_json);
}

TEST(BagTest, AKilledRecorderLeavesAReadableFileThatReindexRestores) {
  TempDir dir;
  const std::string file = (dir / "killed.mcap").string();
  Process rec({bin("apo-bag"), "record", "apo/status", "-o", file, "--chunk-duration", "0.1"},
              domain_env());
  ASSERT_TRUE(rec.wait_for_stderr("[info] recording", 30s)) << rec.stderr_text();
  Process pub(
      {bin("apo"), "topic", "pub", "apo/status",
       "@" + dir.write("s.json", msg::to_json(msg::testing::sample<msg::ServiceStatus>()).dump())
                 .string(),
       "--rate", "50", "--wait-readers", "1"},
      domain_env());
  ASSERT_TRUE(eventually([&] { return live_counts(file)["apo/status"] >= 10; }, 30s));
  rec.signal(SIGKILL);  // the crash: no summary, no footer
  rec.wait(10s);

  Process info({bin("apo-bag"), "info", file, "--json"});
  ASSERT_EQ(info.wait(30s), 0) << info.stderr_text();
  const Json j = Json::parse(info.read_line(1s).value_or("{}"));
  EXPECT_TRUE(j["truncated"].get<bool>());
  EXPECT_FALSE(j["from_summary"].get<bool>());
  const std::uint64_t messages = j["messages"];
  EXPECT_GE(messages, 10u);

  Process reindex({bin("apo-bag"), "reindex", file});
  ASSERT_EQ(reindex.wait(30s), 0) << reindex.stderr_text();
  Process check({bin("apo-bag"), "check", file});
  EXPECT_EQ(check.wait(30s), 0) << check.read_line(1s).value_or("");
  Process after({bin("apo-bag"), "info", file, "--json"});
  ASSERT_EQ(after.wait(30s), 0);
  const Json k = Json::parse(after.read_line(1s).value_or("{}"));
  EXPECT_FALSE(k["truncated"].get<bool>());
  EXPECT_TRUE(k["from_summary"].get<bool>());
  EXPECT_EQ(k["messages"], messages);
}

// Runs `apo-bag args...`; returns exit code and output (stdout then stderr).
std::pair<int, std::string> run_bag(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {bin("apo-bag")};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, domain_env());
  std::string out;
  while (const auto line = p.read_line(30s)) {
    out += *line + "\n";
  }
  const int code = p.wait(30s).value_or(-1);
  return {code, out + p.stderr_text()};
}

TEST(BagTest, DamagedFilesGiveClearErrorsOnEveryVerb) {
  TempDir dir;
  // A recording of 200 status messages in several chunks.
  const std::string good = (dir / "good.mcap").string();
  {
    recorder::WriterOptions options;
    options.chunk_size = 4096;
    recorder::McapWriter w(good, options);
    const auto spec = *recorder::pipeline_topic("apo/status");
    const auto channel = w.add_channel(w.add_schema(spec.type_name, "omgidl", "module apo {};"),
                                       spec.name, "cdr", recorder::channel_metadata(spec));
    const auto bytes = recorder::to_cdr(msg::testing::sample<msg::ServiceStatus>());
    for (std::uint32_t i = 0; i < 200; ++i) {
      w.write({channel, i, 1000000u + i * 1000000u, 1000000u + i * 1000000u}, bytes);
    }
    w.close();
  }
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string truncated =
      dir.write("truncated.mcap", bytes.substr(0, bytes.size() * 2 / 3)).string();
  std::string flipped = bytes;
  const std::uint64_t chunk =
      recorder::McapReader(good).summary().chunk_indexes.front().chunk_start_offset;
  flipped[chunk + 200] = static_cast<char>(flipped[chunk + 200] ^ 0x40);  // in the first chunk
  const std::string corrupt = dir.write("corrupt.mcap", flipped).string();
  const std::string text =
      dir.write("notes.txt", "these are not the droids you are looking for\n").string();

  // Truncated: readable (with a warning) up to its last chunk, and reindex restores it.
  auto [code, out] = run_bag({"info", truncated});
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("truncated"), std::string::npos) << out;
  EXPECT_NE(out.find("reindex"), std::string::npos) << out;
  std::tie(code, out) = run_bag({"check", truncated});
  EXPECT_EQ(code, 1) << out;
  std::tie(code, out) = run_bag({"cat", truncated});
  EXPECT_EQ(code, 0) << out;
  std::tie(code, out) = run_bag({"reindex", truncated});
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("cut off"), std::string::npos) << out;
  std::tie(code, out) = run_bag({"check", truncated});
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find(": ok ("), std::string::npos) << out;

  // A CRC mismatch: every verb that reads the chunk says so and fails.
  std::tie(code, out) = run_bag({"check", corrupt});
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("CRC mismatch"), std::string::npos) << out;
  std::tie(code, out) = run_bag({"cat", corrupt});
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("CRC mismatch"), std::string::npos) << out;
  std::tie(code, out) = run_bag({"play", corrupt, "--rate", "100"});
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("CRC mismatch"), std::string::npos) << out;
  // reindex cannot repair a corrupt chunk, only leave it out of the index: it says so and exits
  // 1, and the file is then readable without that chunk but still fails check.
  std::tie(code, out) = run_bag({"reindex", corrupt});
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("CRC mismatch"), std::string::npos) << out;
  EXPECT_NE(out.find("after reindexing"), std::string::npos) << out;
  std::tie(code, out) = run_bag({"check", corrupt});
  EXPECT_EQ(code, 1) << out;
  std::tie(code, out) = run_bag({"cat", corrupt});
  EXPECT_EQ(code, 0) << out;

  // Not MCAP, and no file at all.
  for (const auto& verb : {"info", "check", "cat", "play", "reindex"}) {
    std::tie(code, out) = run_bag({verb, text});
    EXPECT_EQ(code, 1) << verb << ": " << out;
    EXPECT_NE(out.find("not an MCAP file"), std::string::npos) << verb << ": " << out;
    std::tie(code, out) = run_bag({verb, (dir / "missing.mcap").string()});
    EXPECT_EQ(code, 1) << verb << ": " << out;
    EXPECT_NE(out.find("cannot open"), std::string::npos) << verb << ": " << out;
  }
  // Usage errors.
  EXPECT_EQ(run_bag({"frobnicate"}).first, 2);
  EXPECT_EQ(run_bag({"play", good, "--rate", "0"}).first, 2);
  EXPECT_EQ(run_bag({"play", good, "--remap", "nonsense"}).first, 2);
  EXPECT_EQ(run_bag({"record", "apo/no/such/topic"}).first, 2);
  EXPECT_EQ(run_bag({"record", "--compression", "gzip"}).first, 2);
}

// A recording of `frames` 640x480 camera frames at 30 Hz (frame_index i, first byte i % 256)
// and a world model every 30 frames.
std::string write_camera_recording(const TempDir& dir, int frames) {
  std::string path = (dir / "camera.mcap").string();
  recorder::McapWriter w(path);
  const auto image_spec = *recorder::pipeline_topic("apo/camera/image");
  const auto world_spec = *recorder::pipeline_topic("apo/world/model");
  const auto images = w.add_channel(w.add_schema(image_spec.type_name, "omgidl", "module apo {};"),
                                    image_spec.name, "cdr", recorder::channel_metadata(image_spec));
  const auto worlds = w.add_channel(w.add_schema(world_spec.type_name, "omgidl", "module apo {};"),
                                    world_spec.name, "cdr", recorder::channel_metadata(world_spec));
  msg::Image image = msg::testing::sample<msg::Image>();
  image.width(640);
  image.height(480);
  image.step(640);
  image.data().assign(std::size_t{640} * 480, 90);
  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  std::uint32_t world_sequence = 0;
  for (int i = 0; i < frames; ++i) {
    const std::uint64_t t = t0 + static_cast<std::uint64_t>(i) * 33'333'333ULL;
    image.frame_index(static_cast<std::uint64_t>(i));
    image.header().sequence_number(static_cast<std::uint64_t>(i) + 1);
    image.data()[0] = static_cast<std::uint8_t>(i % 256);
    w.write({images, static_cast<std::uint32_t>(i) + 1, t, t}, recorder::to_cdr(image));
    if (i % 30 == 0) {
      auto world = msg::testing::sample<msg::WorldModel>();
      world.segment_id(++world_sequence);
      world.header().segment_id(world_sequence);
      w.write({worlds, world_sequence, t + 1, t + 1}, recorder::to_cdr(world));
    }
  }
  w.close();
  return path;
}

// A reader in this process on `topic` with its own QoS (raw samples: on a participant of its
// own), drained by a thread of its own unless `drain` is false, taking a sample every `pause`.
class RawCollector {
 public:
  RawCollector(const std::string& topic, const eprosima::fastdds::dds::DataReaderQos& qos,
               bool drain = true, std::chrono::milliseconds pause = 0ms)
      : participant_("bag-test-reader-" + topic.substr(topic.rfind('/') + 1),
                     dds::DdsOptions{.domain_id = testing::test_domain()}),
        reader_(participant_, topic,
                recorder::raw_type_support(recorder::pipeline_topic(topic)->type_name), qos) {
    if (drain) {
      thread_ = std::thread([this, pause] {
        recorder::RawSample raw;
        eprosima::fastdds::dds::SampleInfo info;
        while (!stop_) {
          bool any = false;
          while (reader_.take(raw, info)) {
            {
              std::lock_guard lock(mutex_);
              samples_.push_back(raw.bytes);
            }
            any = true;
            std::this_thread::sleep_for(pause);
          }
          if (!any) {
            std::this_thread::sleep_for(1ms);
          }
        }
      });
    }
  }
  ~RawCollector() {
    stop_ = true;
    if (thread_.joinable()) {
      thread_.join();
    }
  }
  RawCollector(const RawCollector&) = delete;
  RawCollector& operator=(const RawCollector&) = delete;
  RawCollector(RawCollector&&) = delete;
  RawCollector& operator=(RawCollector&&) = delete;

  std::size_t count() {
    std::lock_guard lock(mutex_);
    return samples_.size();
  }
  std::vector<std::vector<std::uint8_t>> samples() {
    std::lock_guard lock(mutex_);
    return samples_;
  }

 private:
  dds::Participant participant_;
  recorder::RawReader reader_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::vector<std::uint8_t>> samples_;
  std::thread thread_;
};

// `apo bag play --reliable` (issue 10): 900 camera frames (30 s at 30 Hz) played as fast as the
// reader takes them into a reliable reader that wants everything: every frame arrives, in
// order, byte for byte, and so does every world model. (The recorded QoS, best effort, would
// lose most of them at this rate: see tests/bench/bag_bench replay.)
TEST(BagTest, ReliablePlayDeliversEveryCameraFrameToAReliableReader) {
  TempDir dir;
  constexpr int kFrames = 900;
  const std::string file = write_camera_recording(dir, kFrames);
  RawCollector images("apo/camera/image",
                      recorder::lossless_reader_qos(dds::QosPreset::kSensorData));
  RawCollector worlds("apo/world/model", recorder::lossless_reader_qos(dds::QosPreset::kState));
  Process play(
      {bin("apo-bag"), "play", file, "--reliable", "--rate", "1000", "--wait-for-readers", "1"},
      domain_env());
  ASSERT_EQ(play.wait(120s), 0) << play.stderr_text();
  EXPECT_NE(play.stderr_text().find("apo/camera/image: apo::msg::Image, sensor_data (best_effort, "
                                    "volatile, depth 4) -> reliable, transient_local, keep all"),
            std::string::npos)
      << play.stderr_text();
  EXPECT_NE(play.stderr_text().find("played " + std::to_string(kFrames + kFrames / 30)),
            std::string::npos)
      << play.stderr_text();
  // play exits once every reliable reader acknowledged everything: all is here (or on its way
  // up this process's middleware threads).
  ASSERT_TRUE(eventually([&] { return images.count() >= kFrames; }, 30s)) << images.count();
  ASSERT_TRUE(eventually([&] { return worlds.count() >= kFrames / 30; }, 30s)) << worlds.count();
  const auto got = images.samples();
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) {
    msg::Image m;
    ASSERT_TRUE(recorder::from_cdr(got[i], m)) << i;
    EXPECT_EQ(m.frame_index(), static_cast<std::uint64_t>(i));
    EXPECT_EQ(m.data().size(), 640u * 480u);
    EXPECT_EQ(m.data()[0], static_cast<std::uint8_t>(i % 256));
  }
  EXPECT_EQ(worlds.count(), static_cast<std::size_t>(kFrames / 30));
}

// A slow reliable reader whose keep-all queue holds 4 samples: --reliable waits for it, and it
// gets every frame (a best-effort writer would overrun it).
TEST(BagTest, ReliablePlayPacesOnASlowReaderWithASmallQueue) {
  TempDir dir;
  constexpr int kFrames = 60;
  const std::string file = write_camera_recording(dir, kFrames);
  auto qos = recorder::lossless_reader_qos(dds::QosPreset::kSensorData);
  qos.resource_limits().max_samples = 4;
  qos.resource_limits().max_samples_per_instance = 4;
  RawCollector slow("apo/camera/image", qos, /*drain=*/true, 10ms);
  Process play({bin("apo-bag"), "play", file, "--reliable", "--rate", "1000", "--topics",
                "apo/camera/image", "--wait-for-readers", "1"},
               domain_env());
  ASSERT_EQ(play.wait(60s), 0) << play.stderr_text();
  ASSERT_TRUE(eventually([&] { return slow.count() >= kFrames; }, 30s)) << slow.count();
  const auto got = slow.samples();
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) {
    msg::Image m;
    ASSERT_TRUE(recorder::from_cdr(got[i], m)) << i;
    EXPECT_EQ(m.frame_index(), static_cast<std::uint64_t>(i));
  }
}

// A reliable reader that takes nothing and holds 4 samples: with --reliable the player's write
// waits --ack-timeout for it, then play stops with an error that names the topic and where it
// stopped (exit 1), rather than dropping frames silently. Bad combinations are usage errors.
TEST(BagTest, ReliablePlayReportsAReaderThatStopsAcknowledgingAndRefusesBadOptions) {
  TempDir dir;
  const std::string file = write_camera_recording(dir, 60);
  auto qos = recorder::lossless_reader_qos(dds::QosPreset::kSensorData);
  qos.resource_limits().max_samples = 4;
  qos.resource_limits().max_samples_per_instance = 4;
  RawCollector stuck("apo/camera/image", qos, /*drain=*/false);
  Process play({bin("apo-bag"), "play", file, "--reliable", "--rate", "1000", "--topics",
                "apo/camera/image", "--wait-for-readers", "1", "--ack-timeout", "0.5"},
               domain_env());
  const auto code = play.wait(60s);
  EXPECT_EQ(code, 1) << play.stderr_text();
  EXPECT_NE(play.stderr_text().find("apo bag play: error: apo/camera/image: a write waited 0.5 s "
                                    "(--ack-timeout) for the reliable readers to acknowledge"),
            std::string::npos)
      << play.stderr_text();
  EXPECT_NE(play.stderr_text().find("stopped at message"), std::string::npos) << play.stderr_text();

  auto [usage, out] = run_bag({"play", file, "--reliable", "--ack-timeout", "0"});
  EXPECT_EQ(usage, 2) << out;
  EXPECT_NE(out.find("--reliable needs a positive --ack-timeout"), std::string::npos) << out;
  std::tie(usage, out) = run_bag({"play", file, "--ack-timeout", "-1"});
  EXPECT_EQ(usage, 2) << out;
  std::tie(usage, out) = run_bag({"play", "--help"});
  EXPECT_EQ(usage, 0) << out;
  EXPECT_NE(out.find("[--reliable]"), std::string::npos) << out;
}

#ifdef APO_HAVE_RELATION_CLASSIFIER

std::filesystem::path source_dir() {
  const char* dir = std::getenv("APO_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

// Segment 1: the castle from the warehouse onto the work table; segment 2: the block onto the
// castle (the paper's demonstration; the a priori scene is the pre world of segment 1).
std::vector<msg::WorldModel> demonstration() {
  const ModelLibrary models = ModelLibrary::load_directory(source_dir() / "deploy" / "models");
  const Workcell cell =
      Workcell::load(source_dir() / "deploy" / "workcells" / "paper.json", models);
  WorldModel castle = initial_world_model(cell);
  castle.phase = WorldPhase::kPost;
  castle.manipulated_instance_id = "castle-1";
  castle.find("castle-1")->X_WO = make_pose_rpy({0, 0, 0.04}, 0, 0, 0);
  castle.find("castle-1")->observed = true;
  WorldModel block = castle;
  block.segment_id = 2;
  block.manipulated_instance_id = "block-1";
  block.find("block-1")->X_WO = make_pose_rpy({0.02, 0, 0.10}, 0, 0, 0);
  std::vector<msg::WorldModel> out;
  std::uint64_t stamp = 1'700'000'000'000'000'000ULL;
  for (const WorldModel& w : {castle, block}) {
    msg::WorldModel m = dds::to_msg(w);
    m.header().stamp_ns(stamp += 1'000'000'000ULL);
    m.header().sequence_number(w.segment_id);
    out.push_back(m);
  }
  return out;
}

// The stages downstream of the world models: the classifier, and the planner when it is built.
std::vector<std::unique_ptr<Process>> start_stages() {
  std::vector<std::unique_ptr<Process>> stages;
  stages.push_back(std::make_unique<Process>(
      std::vector<std::string>{bin("apo-relation-classifier")}, domain_env()));
#ifdef APO_HAVE_PLANNER
  stages.push_back(
      std::make_unique<Process>(std::vector<std::string>{bin("apo-planner")}, domain_env()));
#endif
  return stages;
}

void stop_stages(std::vector<std::unique_ptr<Process>>& stages) {
  for (auto& stage : stages) {
    stage->signal(SIGTERM);
    EXPECT_EQ(stage->wait(20s), 0) << stage->stderr_text();
  }
}

std::string stages_stderr(const std::vector<std::unique_ptr<Process>>& stages) {
  std::string text;
  for (const auto& stage : stages) {
    text += stage->stderr_text() + "\n";
  }
  return text;
}

TEST(BagTest, ReplayedWorldModelsGiveFreshStagesTheSameTransitionsAndPlans) {
  TempDir dir;
  const std::string file = (dir / "demo.mcap").string();
  const auto worlds = demonstration();
#ifdef APO_HAVE_PLANNER
  const bool planner = true;
#else
  const bool planner = false;
#endif
  // Every stage reads the world models; publishing before all of them (and, in run 1, the
  // recorder) have matched would let a late joiner miss a sample once the writer is gone.
  const int world_readers = planner ? 2 : 1;
  std::vector<Json> transitions;
  std::vector<Json> plans;
  {
    // Run 1: the demonstration through the stages, recorded.
    auto stages = start_stages();
    Process rec({bin("apo-bag"), "record", "apo/world/model", "apo/relation/transition",
                 "apo/plan/task_plan", "-o", file, "--chunk-duration", "0.1"},
                domain_env());
    ASSERT_TRUE(rec.wait_for_stderr("[info] recording", 30s)) << rec.stderr_text();
    for (std::size_t i = 0; i < worlds.size(); ++i) {
      Process pub(
          {bin("apo"), "topic", "pub", "apo/world/model",
           "@" + dir.write("w" + std::to_string(i) + ".json", msg::to_json(worlds[i]).dump())
                     .string(),
           "--once", "--wait-readers", std::to_string(world_readers + 1)},
          domain_env());
      ASSERT_EQ(pub.wait(30s), 0) << pub.stderr_text();
    }
    ASSERT_TRUE(eventually(
        [&] {
          auto c = live_counts(file);
          return c["apo/relation/transition"] >= 2 && (!planner || c["apo/plan/task_plan"] >= 2);
        },
        60s))
        << stages_stderr(stages);
    rec.signal(SIGINT);
    ASSERT_EQ(rec.wait(30s), 0) << rec.stderr_text();
    transitions = recorded(file, "apo/relation/transition");
    plans = recorded(file, "apo/plan/task_plan");
    ASSERT_EQ(transitions.size(), 2u);
    ASSERT_EQ(plans.size(), planner ? 2u : 0u);
    EXPECT_EQ(recorded(file, "apo/world/model").size(), 2u);
    EXPECT_EQ(transitions[0]["post"]["relation"], "A");
    stop_stages(stages);
  }
  // Run 2: fresh stages fed only the recorded world models.
  auto stages = start_stages();
  Process echo_transitions({bin("apo"), "topic", "echo", "apo/relation/transition", "--full",
                            "--count", "2", "--timeout", "60"},
                           domain_env());
  Process echo_plans({bin("apo"), "topic", "echo", "apo/plan/task_plan", "--full", "--count", "2",
                      "--timeout", "60"},
                     domain_env());
  Process play({bin("apo-bag"), "play", file, "--topics", "apo/world/model", "--rate", "5",
                "--wait-for-readers", std::to_string(world_readers)},
               domain_env());
  EXPECT_EQ(play.wait(60s), 0) << play.stderr_text();
  for (const Json& want : transitions) {
    const auto line = echo_transitions.read_line(60s);
    ASSERT_TRUE(line) << echo_transitions.stderr_text() << stages_stderr(stages);
    EXPECT_EQ(normalized<msg::RelationTransition>(*line), want);
  }
  for (const Json& want : plans) {
    const auto line = echo_plans.read_line(60s);
    ASSERT_TRUE(line) << echo_plans.stderr_text() << stages_stderr(stages);
    EXPECT_EQ(normalized<msg::TaskPlan>(*line), want);
  }
  stop_stages(stages);
}

#endif

#ifdef APO_HAVE_SENSING_PIPELINE

// The user's workflow: record a demonstration's sensor traffic once, then replay only the camera
// frames and range images into a fresh pipeline (segmenter, recognizer, classifier, planner):
// the stages are deterministic, so the same transitions and plans come out, byte for byte.
TEST(BagTest, ReplayedSensorTopicsGiveAFreshPipelineTheSameTransitionsAndPlans) {
  TempDir dir;
  const std::string file = (dir / "sensors.mcap").string();
  const std::string src = source_dir().string();
  std::vector<Json> transitions;
  std::vector<Json> plans;
  {
    Process rec({bin("apo-bag"), "record", "apo/camera/image", "apo/camera/range",
                 "apo/relation/transition", "apo/plan/task_plan", "-o", file},
                domain_env());
    ASSERT_TRUE(rec.wait_for_stderr("[info] recording", 30s)) << rec.stderr_text();
    Process demo({bin("apo"), "demo", "paper", "--time-scale", "2", "--timeout", "150"},
                 domain_env());
    const auto code = demo.wait(180s);
    ASSERT_EQ(code, 0) << demo.stderr_text();
    ASSERT_TRUE(eventually(
        [&] {
          auto c = live_counts(file);
          return c["apo/relation/transition"] >= 3 && c["apo/plan/task_plan"] >= 3;
        },
        30s));
    rec.signal(SIGINT);
    ASSERT_EQ(rec.wait(30s), 0) << rec.stderr_text();
    transitions = recorded(file, "apo/relation/transition");
    plans = recorded(file, "apo/plan/task_plan");
    ASSERT_EQ(transitions.size(), 3u);
    ASSERT_EQ(plans.size(), 3u);
    EXPECT_EQ(recorded(file, "apo/camera/range").size(), 4u);  // the initial capture and 3 posts
  }
  // A fresh pipeline without a sensor: only the recording feeds it.
  std::vector<std::unique_ptr<Process>> stages;
  const auto stage = [&](const std::string& exe, const std::string& config) {
    stages.push_back(std::make_unique<Process>(
        std::vector<std::string>{bin(exe), "--config", src + "/services/" + config}, domain_env()));
  };
  stage("apo-segmenter", "segmenter/config/segmenter.json");
  stage("apo-recognizer-pcl", "recognizer/config/recognizer_pcl.json");
  stage("apo-relation-classifier", "relation_classifier/config/relation_classifier.json");
  stage("apo-planner", "planner/config/planner.json");
  for (const auto& p : stages) {
    ASSERT_TRUE(p->wait_for_stderr("running on domain", 30s)) << p->stderr_text();
  }
  Process echo_transitions({bin("apo"), "topic", "echo", "apo/relation/transition", "--full",
                            "--count", "3", "--timeout", "120"},
                           domain_env());
  Process echo_plans({bin("apo"), "topic", "echo", "apo/plan/task_plan", "--full", "--count", "3",
                      "--timeout", "120"},
                     domain_env());
  Process play({bin("apo-bag"), "play", file, "--topics", "apo/camera/image", "apo/camera/range",
                "--wait-for-readers", "1"},
               domain_env());
  EXPECT_EQ(play.wait(120s), 0) << play.stderr_text();
  for (const Json& want : transitions) {
    const auto line = echo_transitions.read_line(120s);
    ASSERT_TRUE(line) << echo_transitions.stderr_text() << stages_stderr(stages);
    EXPECT_EQ(normalized<msg::RelationTransition>(*line), want);
  }
  for (const Json& want : plans) {
    const auto line = echo_plans.read_line(120s);
    ASSERT_TRUE(line) << echo_plans.stderr_text() << stages_stderr(stages);
    EXPECT_EQ(normalized<msg::TaskPlan>(*line), want);
  }
  stop_stages(stages);
}

#endif

}  // namespace
}  // namespace apo

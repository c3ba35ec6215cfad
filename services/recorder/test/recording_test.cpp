// The DDS side in one process: the recorder takes what typed writers publish and writes it as
// the wire's CDR with receive and source times and the topics' QoS; chunks reach the disk within
// chunk_duration_s; files split; the player injects a file with its timing, QoS and remapping;
// --reliable delivers everything to reliable readers; the service node records under its
// config.

#include "recording.hpp"

#include <algorithm>
#include <atomic>
#include <sstream>

#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "apo/recorder/check.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/schema.hpp"
#include "conversions.hpp"
#include "fixtures.hpp"
#include "node_fixtures.hpp"
#include "player.hpp"
#include "raw_type.hpp"
#include "recorder_node.hpp"

namespace apo::recorder {
namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using testing::eventually;
using testing::TempDir;

dds::DdsOptions domain() { return dds::DdsOptions{.domain_id = testing::test_domain()}; }

msg::WorldModel world(std::uint64_t segment) {
  msg::WorldModel m = msg::testing::sample<msg::WorldModel>();
  m.segment_id(segment);
  m.header().segment_id(segment);
  m.header().sequence_number(segment);
  return m;
}

msg::Image image(std::uint64_t index) {
  msg::Image m = msg::testing::sample<msg::Image>();
  m.frame_index(index);
  m.data()[0] = static_cast<std::uint8_t>(index);
  return m;
}

template <class T>
std::vector<T> decoded(const McapReader& reader, const std::string& topic) {
  std::vector<T> out;
  ReadOptions only;
  only.topics = std::set<std::string>{topic};
  reader.read_messages(only, [&](const MessageView& m) {
    T sample;
    EXPECT_TRUE(from_cdr(m.data, sample));
    out.push_back(sample);
    return true;
  });
  return out;
}

TEST(RecordingTest, RecordsWhatIsPublishedWithTimesAndQos) {
  TempDir dir;
  dds::Participant pub("recording_test_pub", domain());
  dds::Writer<msg::WorldModel> worlds(pub, dds::kWorldModel);
  dds::Writer<msg::Image> images(pub, dds::kCameraImage);
  RecordingOptions options;
  options.topics = {"apo/world/model", "apo/camera/image"};
  options.output = dir / "rec.mcap";
  Recorder recorder(domain(), "recording_test_rec", options);
  // Both ends matched (a best-effort sample reaches only a reader that knows its writer).
  ASSERT_TRUE(worlds.wait_for_readers(1, 10s));
  ASSERT_TRUE(images.wait_for_readers(1, 10s));
  ASSERT_TRUE(eventually([&] {
    return recorder.matched_writers("apo/world/model") == 1 &&
           recorder.matched_writers("apo/camera/image") == 1;
  }));
  const std::uint64_t before = dds::now_ns();
  for (std::uint64_t i = 1; i <= 5; ++i) {
    worlds.write(world(i));
    images.write(image(i));
  }
  ASSERT_TRUE(eventually([&] { return recorder.messages() == 10; }));
  const std::uint64_t after = dds::now_ns();
  recorder.stop();
  ASSERT_EQ(recorder.files().size(), 1u);

  EXPECT_TRUE(check_file(dir / "rec.mcap").ok());
  const McapReader reader(dir / "rec.mcap");
  const FileSummary& s = reader.summary();
  const Channel* c = s.channel("apo/world/model");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->message_encoding, "cdr");
  EXPECT_EQ(c->metadata.at("qos_preset"), "state");
  EXPECT_EQ(c->metadata.at("reliability"), "reliable");
  EXPECT_EQ(c->metadata.at("durability"), "transient_local");
  ASSERT_NE(s.schema_of(*c), nullptr);
  EXPECT_EQ(s.schema_of(*c)->name, "apo::msg::WorldModel");
  EXPECT_EQ(s.schema_of(*c)->encoding, "omgidl");
  EXPECT_EQ(s.schema_of(*c)->data, *omgidl_schema("apo::msg::WorldModel"));
  EXPECT_EQ(s.channel("apo/camera/image")->metadata.at("reliability"), "best_effort");
  EXPECT_EQ(s.statistics.message_count, 10u);
  ASSERT_EQ(s.metadata_indexes.size(), 1u);
  EXPECT_EQ(reader.read_metadata(s.metadata_indexes[0]).metadata.at("domain_id"),
            std::to_string(testing::test_domain()));

  const auto got_worlds = decoded<msg::WorldModel>(reader, "apo/world/model");
  const auto got_images = decoded<msg::Image>(reader, "apo/camera/image");
  ASSERT_EQ(got_worlds.size(), 5u);
  ASSERT_EQ(got_images.size(), 5u);
  for (std::uint64_t i = 1; i <= 5; ++i) {
    EXPECT_TRUE(got_worlds[i - 1] == world(i)) << i;
    EXPECT_TRUE(got_images[i - 1] == image(i)) << i;
  }
  std::uint32_t sequence = 0;
  ReadOptions only_images;
  only_images.topics = std::set<std::string>{"apo/camera/image"};
  reader.read_messages(only_images, [&](const MessageView& m) {
    EXPECT_EQ(m.data[0], 0x00);
    EXPECT_EQ(m.data[1], 0x01);  // the encapsulation header as on the wire
    EXPECT_GE(m.header.publish_time, before);
    EXPECT_LE(m.header.publish_time, m.header.log_time);  // sent before received
    EXPECT_LE(m.header.log_time, after);
    EXPECT_EQ(m.header.sequence, ++sequence);
    return true;
  });
}

TEST(RecordingTest, ChunksReachTheDiskWithinTheChunkDuration) {
  TempDir dir;
  dds::Participant pub("recording_test_pub", domain());
  dds::Writer<msg::WorldModel> worlds(pub, dds::kWorldModel);
  RecordingOptions options;
  options.topics = {"apo/world/model"};
  options.output = dir / "live.mcap";
  options.chunk_duration_s = 0.2;
  Recorder recorder(domain(), "recording_test_rec", options);
  ASSERT_TRUE(worlds.wait_for_readers(1, 10s));
  for (std::uint64_t i = 1; i <= 3; ++i) {
    worlds.write(world(i));
  }
  // While the recorder runs, the file on disk (as a crash would leave it) holds all three.
  ASSERT_TRUE(eventually(
      [&] {
        std::filesystem::copy_file(dir / "live.mcap", dir / "snapshot.mcap",
                                   std::filesystem::copy_options::overwrite_existing);
        const McapReader snapshot(dir / "snapshot.mcap");
        return snapshot.summary().truncated && snapshot.summary().statistics.message_count == 3;
      },
      5s));
}

TEST(RecordingTest, FilesAreSplitBySize) {
  TempDir dir;
  dds::Participant pub("recording_test_pub", domain());
  dds::Writer<msg::Image> images(pub, dds::kCameraImage);
  RecordingOptions options;
  options.topics = {"apo/camera/image"};
  options.output = dir / "split.mcap";
  options.mcap.compression = Compression::kNone;
  options.mcap.chunk_size = 8192;
  options.split_size_bytes = 81920;
  Recorder recorder(domain(), "recording_test_rec", options);
  ASSERT_TRUE(images.wait_for_readers(1, 10s));
  ASSERT_TRUE(eventually([&] { return recorder.matched_writers("apo/camera/image") == 1; }));
  std::uint64_t written = 0;
  // A 3 KiB image at a time, each taken before the next (best effort must not drop any).
  for (std::uint64_t i = 0; i < 100; ++i) {
    images.write(image(i));
    ++written;
    ASSERT_TRUE(eventually([&] { return recorder.messages() == written; }, 5s)) << i;
  }
  recorder.stop();
  const auto files = recorder.files();
  ASSERT_GE(files.size(), 3u);
  EXPECT_EQ(files[1], dir / "split_1.mcap");
  std::uint64_t total = 0;
  for (const auto& f : files) {
    EXPECT_TRUE(check_file(f).ok()) << f;
    total += McapReader(f).summary().statistics.message_count;
  }
  EXPECT_EQ(total, 100u);
}

TEST(RecordingTest, UnknownTopicsAreRefused) {
  TempDir dir;
  RecordingOptions options;
  options.topics = {"apo/no/such"};
  options.output = dir / "x.mcap";
  EXPECT_THROW(Recorder(domain(), "recording_test_rec", options), std::invalid_argument);
}

// A recording of worlds (keyed, reliable) and images (best effort) 100 ms apart.
void write_recording(const std::filesystem::path& path, int count) {
  McapWriter w(path);
  const auto ws = w.add_schema("apo::msg::WorldModel", "omgidl", "");
  const auto is = w.add_schema("apo::msg::Image", "omgidl", "");
  const auto wc = w.add_channel(ws, "apo/world/model", "cdr",
                                channel_metadata(*pipeline_topic("apo/world/model")));
  const auto ic = w.add_channel(is, "apo/camera/image", "cdr",
                                channel_metadata(*pipeline_topic("apo/camera/image")));
  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  for (int i = 1; i <= count; ++i) {
    const std::uint64_t t = t0 + static_cast<std::uint64_t>(i) * 100'000'000ULL;
    w.write({wc, static_cast<std::uint32_t>(i), t, t}, to_cdr(world(i)));
    w.write({ic, static_cast<std::uint32_t>(i), t + 1, t + 1}, to_cdr(image(i)));
  }
  w.close();
}

TEST(PlayerTest, PlaysWithTheRecordedTimingQosAndRemapping) {
  TempDir dir;
  write_recording(dir / "rec.mcap", 6);
  const McapReader reader(dir / "rec.mcap");

  dds::Participant sub("player_test_sub", domain());
  const dds::Topic<msg::WorldModel> replayed{"apo/world/model_replay", dds::QosPreset::kState};
  dds::Reader<msg::WorldModel> worlds(sub, replayed);
  dds::Reader<msg::Image> images(sub, dds::kCameraImage);
  std::vector<msg::WorldModel> got_worlds;
  std::vector<msg::Image> got_images;
  std::vector<std::chrono::steady_clock::time_point> arrivals;
  std::atomic<bool> done{false};
  std::thread take;
  struct Join {
    std::atomic<bool>& done;
    std::thread& thread;
    Join(std::atomic<bool>& d, std::thread& t) : done(d), thread(t) {}
    ~Join() {
      done = true;
      if (thread.joinable()) {
        thread.join();
      }
    }
    Join(const Join&) = delete;
    Join& operator=(const Join&) = delete;
    Join(Join&&) = delete;
    Join& operator=(Join&&) = delete;
  } join(done, take);
  take = std::thread([&] {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (!done && std::chrono::steady_clock::now() < deadline) {
      while (auto w = worlds.take()) {
        got_worlds.push_back(*w);
      }
      while (auto i = images.take()) {
        got_images.push_back(*i);
        arrivals.push_back(std::chrono::steady_clock::now());
      }
      std::this_thread::sleep_for(1ms);
    }
  });

  dds::Participant player("player_test_play", domain());
  dds::Loop loop;
  PlayOptions options;
  options.rate = 2.0;
  options.remap["apo/world/model"] = "apo/world/model_replay";
  options.wait_for_readers = 1;
  std::ostringstream log;
  const auto start = std::chrono::steady_clock::now();
  const PlayReport report = play(reader, player, options, loop, log, log);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(report.published, 12u);
  EXPECT_EQ(report.passes, 1);
  EXPECT_TRUE(report.acknowledged);
  EXPECT_NE(log.str().find("apo/world/model -> apo/world/model_replay"), std::string::npos)
      << log.str();
  ASSERT_TRUE(eventually([&] { return got_images.size() == 6 && got_worlds.size() == 6; }))
      << got_images.size() << " images, " << got_worlds.size() << " worlds";
  done = true;
  take.join();  // the vectors are this thread's again
  for (int i = 1; i <= 6; ++i) {
    EXPECT_TRUE(got_worlds[i - 1] == world(i)) << i;
    EXPECT_TRUE(got_images[i - 1] == image(i)) << i;
  }
  // 0.5 s of recording at twice the speed: at least 0.25 s.
  EXPECT_GE(elapsed, 240ms);
  EXPECT_GE(arrivals.back() - arrivals.front(), 200ms);
}

TEST(PlayerTest, StartOffsetTopicsAndLoop) {
  TempDir dir;
  write_recording(dir / "rec.mcap", 10);
  const McapReader reader(dir / "rec.mcap");
  dds::Participant sub("player_test_sub", domain());
  dds::Reader<msg::WorldModel> worlds(sub, dds::kWorldModel);
  dds::Participant player("player_test_play", domain());
  dds::Loop loop;
  PlayOptions options;
  options.rate = 20.0;
  options.start_offset_s = 0.55;  // messages 0.1 s apart, the first at 0: from the seventh on
  options.topics = std::set<std::string>{"apo/world/model"};
  options.loop = false;
  options.wait_for_readers = 1;
  std::ostringstream log;
  const PlayReport once = play(reader, player, options, loop, log, log);
  EXPECT_EQ(once.published, 4u);
  std::vector<std::uint64_t> segments;
  ASSERT_TRUE(eventually([&] {
    while (auto w = worlds.take()) {
      segments.push_back(w->segment_id());
    }
    return segments.size() >= 4;
  }));
  EXPECT_EQ(segments, (std::vector<std::uint64_t>{7, 8, 9, 10}));

  // --loop plays until stopped: stop it from another thread after two passes' worth.
  options.loop = true;
  options.start_offset_s = 0;
  std::thread stopper([&] {
    eventually([&] { return player.health().snapshot().published >= 4 + 25; });
    loop.stop();
  });
  const PlayReport looped = play(reader, player, options, loop, log, log);
  stopper.join();
  EXPECT_TRUE(looped.interrupted);
  EXPECT_GE(looped.passes, 2);
}

// --reliable into reliable keep-all readers drained slowly: every image and every world
// arrives, in order, and the log names the QoS. (That the player waits for a reader whose
// keep-all queue is full is tests/bag's: inside one process Fast DDS 2.9 delivers
// intraprocess, and a bounded keep-all reader that refused samples did not get them again.)
TEST(PlayerTest, ReliableDeliversEverythingInOrder) {
  TempDir dir;
  constexpr int kCount = 30;
  write_recording(dir / "rec.mcap", kCount);
  const McapReader reader(dir / "rec.mcap");

  // Raw readers on a participant of their own (it must register only raw types).
  dds::Participant sub("player_test_lossless", domain());
  RawReader images(sub, "apo/camera/image", raw_type_support("apo::msg::Image"),
                   lossless_reader_qos(dds::QosPreset::kSensorData));
  RawReader worlds(sub, "apo/world/model", raw_type_support("apo::msg::WorldModel"),
                   lossless_reader_qos(dds::QosPreset::kState));
  std::vector<msg::Image> got_images;
  std::vector<std::uint64_t> got_segments;
  std::atomic<std::size_t> taken{0};  // images and worlds
  std::atomic<bool> done{false};
  std::thread take([&] {
    RawSample raw;
    fdds::SampleInfo info;
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (!done && std::chrono::steady_clock::now() < deadline) {
      if (images.take(raw, info)) {
        msg::Image m;
        EXPECT_TRUE(from_cdr(raw.bytes, m));
        got_images.push_back(m);
        ++taken;
        std::this_thread::sleep_for(5ms);  // a slow reader
      }
      while (worlds.take(raw, info)) {
        msg::WorldModel w;
        EXPECT_TRUE(from_cdr(raw.bytes, w));
        got_segments.push_back(w.segment_id());
        ++taken;
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  // Joined however the test ends (a failed assertion or a throw included).
  const std::unique_ptr<std::thread, void (*)(std::thread*)> joiner(&take, [](std::thread* t) {
    if (t->joinable()) {
      t->join();
    }
  });

  dds::Participant player("player_test_play", domain());
  dds::Loop loop;
  PlayOptions options;
  options.rate = 1000.0;  // 3 s of recording in 3 ms, were nothing to wait for
  options.wait_for_readers = 1;
  options.reliable = true;
  options.ack_timeout_s = 10.0;
  std::ostringstream log;
  const PlayReport report = play(reader, player, options, loop, log, log);
  EXPECT_EQ(report.published, 2u * kCount);
  EXPECT_TRUE(report.acknowledged);
  EXPECT_FALSE(report.stalled.has_value());
  EXPECT_NE(
      log.str().find(
          "sensor_data (best_effort, volatile, depth 4) -> reliable, transient_local, keep all"),
      std::string::npos)
      << log.str();
  const bool all = eventually([&] { return taken >= std::size_t{2} * kCount; }, 30s);
  done = true;
  take.join();  // the vectors are this thread's again
  ASSERT_TRUE(all) << got_images.size() << " images, " << got_segments.size() << " worlds";
  ASSERT_EQ(got_images.size(), static_cast<std::size_t>(kCount));
  ASSERT_EQ(got_segments.size(), static_cast<std::size_t>(kCount));
  for (int i = 1; i <= kCount; ++i) {
    EXPECT_TRUE(got_images[i - 1] == image(i)) << i;
    EXPECT_EQ(got_segments[i - 1], static_cast<std::uint64_t>(i));
  }
}

TEST(RecorderNodeTest, RecordsUnderItsConfigAndRefusesABadOne) {
  TempDir dir;
  dds::Participant participant("recorder", domain());
  dds::Loop loop;
  const dds::ServiceInfo info{"recorder", "", "test"};
  {
    dds::ServiceContext ctx(info, participant, loop,
                            {{"output_directory", dir.path().string()},
                             {"file_prefix", "test"},
                             {"topics", {"apo/world/model"}},
                             {"compression", "lz4"}},
                            "recorder.json");
    RecorderNode node(ctx, domain());
    dds::Participant pub("recorder_node_test_pub", domain());
    dds::Writer<msg::WorldModel> worlds(pub, dds::kWorldModel);
    ASSERT_TRUE(worlds.wait_for_readers(1, 10s));
    worlds.write(world(1));
    ASSERT_TRUE(eventually([&] { return node.recorder().messages() == 1; }));
    EXPECT_EQ(participant.health().snapshot().received, 1u);
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    files.push_back(e.path());
  }
  ASSERT_EQ(files.size(), 1u);
  EXPECT_TRUE(files[0].filename().string().starts_with("test-"));
  EXPECT_TRUE(check_file(files[0]).ok());
  const McapReader reader(files[0]);
  EXPECT_EQ(reader.summary().statistics.message_count, 1u);
  EXPECT_EQ(reader.summary().chunk_indexes.at(0).compression, "lz4");

  dds::ServiceContext bad(info, participant, loop, {{"compresion", "lz4"}}, "recorder.json");
  EXPECT_THROW(RecorderNode(bad, domain()), apo::ParamError);
  dds::ServiceContext unknown(info, participant, loop, {{"topics", {"apo/x"}}}, "recorder.json");
  EXPECT_THROW(RecorderNode(unknown, domain()), std::invalid_argument);
}

}  // namespace
}  // namespace apo::recorder

// Recorder benchmarks (issue 6), with real processes over shared memory:
//
//   bag_bench record [--seconds S] [--compression C]
//       publishes the pipeline's traffic (bag_traffic.hpp: 640x480 frames at 30 Hz plus every
//       other topic) for S seconds (default 20) while `apo-bag record --all` records it; prints
//       the recorder process's CPU time as a percentage of one core (getrusage over its whole
//       life, and /proc over the publishing window) and what it recorded of what was published.
//   bag_bench replay [--seconds S] [--rate R] [--reliable]
//       writes a recording of S seconds (default 60) of that traffic, plays it with `apo-bag
//       play --rate R` (default 10) into readers with the pipeline's QoS, and prints what each
//       topic lost (best-effort camera frames may be: exit 1 only if a reliable reader lost
//       any). With --reliable: `apo-bag play --reliable` into readers that want everything
//       (reliable, keep all, on every topic): nothing may be lost.
//   bag_bench generate FILE [--seconds S] [--compression C]
//       only writes the recording (for tools).
//
// The recorder and the player are children this process starts and ends itself.

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <sys/resource.h>

#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "apo/recorder/info.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/schema.hpp"
#include "apo/recorder/writer.hpp"
#include "bag_traffic.hpp"
#include "conversions.hpp"
#include "process.hpp"
#include "raw_type.hpp"

namespace {

namespace dds = apo::dds;
namespace msg = apo::msg;
namespace rec = apo::recorder;
using apo::bench::Event;
using apo::bench::Kind;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

int domain() { return 1 + static_cast<int>(getpid() % 200); }

std::string bin(const std::string& name) {
  const char* dir = std::getenv("APO_BIN_DIR");
  // Beside this executable unless ctest or the bench runner says otherwise.
  return (dir != nullptr ? std::string(dir)
                         : std::filesystem::read_symlink("/proc/self/exe").parent_path().string()) +
         "/" + name;
}

std::string topic_of(Kind kind) {
  switch (kind) {
    case Kind::kImage:
      return std::string(dds::kCameraImage.name);
    case Kind::kStatus:
      return std::string(dds::kStatus.name);
    case Kind::kSegmentStarted:
    case Kind::kSegmentEnded:
      return std::string(dds::kSegmentEvent.name);
    case Kind::kCaptureRequest:
      return std::string(dds::kCaptureRequest.name);
    case Kind::kRange:
      return std::string(dds::kCameraRange.name);
    case Kind::kWorldPre:
    case Kind::kWorldPost:
      return std::string(dds::kWorldModel.name);
    case Kind::kTransition:
      return std::string(dds::kRelationTransition.name);
    case Kind::kPlan:
      return std::string(dds::kTaskPlan.name);
    case Kind::kResult:
      return std::string(dds::kExecutionResult.name);
  }
  return "";
}

// Calls f(topic, message) for one event, with the message built for it.
template <class F>
void build(const Event& e, std::uint64_t stamp, apo::bench::Frames& frames, F&& f) {
  using apo::bench::capture_request;
  using apo::bench::range_image;
  using apo::bench::segment_event;
  using apo::bench::status;
  using apo::bench::with_segment;
  using apo::bench::world;
  namespace t = msg::testing;
  switch (e.kind) {
    case Kind::kImage:
      return f(dds::kCameraImage, frames.frame(e.index, stamp));
    case Kind::kStatus:
      return f(dds::kStatus, status(e.service, e.index, stamp));
    case Kind::kSegmentStarted:
    case Kind::kSegmentEnded:
      return f(dds::kSegmentEvent, segment_event(e.index, e.kind == Kind::kSegmentStarted, stamp));
    case Kind::kCaptureRequest:
      return f(dds::kCaptureRequest, capture_request(e.index, stamp));
    case Kind::kRange:
      return f(dds::kCameraRange, range_image(e.index, stamp));
    case Kind::kWorldPre:
    case Kind::kWorldPost:
      return f(dds::kWorldModel, world(e.index, e.kind == Kind::kWorldPost, stamp));
    case Kind::kTransition:
      return f(dds::kRelationTransition,
               with_segment(t::sample<msg::RelationTransition>(), e.index, stamp));
    case Kind::kPlan:
      return f(dds::kTaskPlan, with_segment(t::sample<msg::TaskPlan>(), e.index, stamp));
    case Kind::kResult:
      return f(dds::kExecutionResult,
               with_segment(t::sample<msg::ExecutionResult>(), e.index, stamp));
  }
}

std::map<std::string, std::uint64_t> expected_counts(const std::vector<Event>& events) {
  std::map<std::string, std::uint64_t> counts;
  for (const Event& e : events) {
    ++counts[topic_of(e.kind)];
  }
  return counts;
}

void generate(const std::filesystem::path& path, double seconds, rec::Compression compression) {
  rec::WriterOptions options;
  options.compression = compression;
  rec::McapWriter w(path, options);
  std::map<std::string, std::uint16_t> channels;
  for (const rec::TopicSpec& t : rec::pipeline_topics()) {
    const auto schema =
        w.add_schema(t.type_name, "omgidl", rec::omgidl_schema(t.type_name).value());
    channels[t.name] = w.add_channel(schema, t.name, "cdr", rec::channel_metadata(t));
  }
  apo::bench::Frames frames;
  const std::uint64_t t0 = dds::now_ns();
  std::map<std::string, std::uint32_t> sequence;
  for (const Event& e : apo::bench::schedule(seconds)) {
    const auto t = t0 + static_cast<std::uint64_t>(e.t_s * 1e9);
    build(e, t, frames, [&](const auto& topic, const auto& m) {
      const std::string name(topic.name);
      w.write({channels[name], ++sequence[name], t, t}, rec::to_cdr(m));
    });
  }
  w.close();
}

// CPU seconds a live process has used so far (utime + stime from /proc).
double proc_cpu_s(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14 || i == 15) {
      ticks += std::stod(field);
    }
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

double children_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

int record(double seconds, const std::string& compression) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("apo-bag-bench-" + std::to_string(getpid()) + ".mcap");
  const std::map<std::string, std::string> env = {{"APO_DOMAIN_ID", std::to_string(domain())}};
  dds::Participant participant("bag-bench-publisher", {.domain_id = domain()});
  // Writers first, so the recorder finds them when it starts.
  dds::Writer<msg::Image> images(participant, dds::kCameraImage);
  dds::Writer<msg::CaptureRequest> requests(participant, dds::kCaptureRequest);
  dds::Writer<msg::RangeImage> ranges(participant, dds::kCameraRange);
  dds::Writer<msg::SegmentEvent> segments(participant, dds::kSegmentEvent);
  dds::Writer<msg::WorldModel> worlds(participant, dds::kWorldModel);
  dds::Writer<msg::RelationTransition> transitions(participant, dds::kRelationTransition);
  dds::Writer<msg::TaskPlan> plans(participant, dds::kTaskPlan);
  dds::Writer<msg::ExecutionResult> results(participant, dds::kExecutionResult);
  dds::Writer<msg::ServiceStatus> statuses(participant, dds::kStatus);
  const auto write = [&](const auto& topic, const auto& m) {
    using T = std::decay_t<decltype(m)>;
    if constexpr (std::is_same_v<T, msg::Image>) {
      images.write(m);
    } else if constexpr (std::is_same_v<T, msg::CaptureRequest>) {
      requests.write(m);
    } else if constexpr (std::is_same_v<T, msg::RangeImage>) {
      ranges.write(m);
    } else if constexpr (std::is_same_v<T, msg::SegmentEvent>) {
      segments.write(m);
    } else if constexpr (std::is_same_v<T, msg::WorldModel>) {
      worlds.write(m);
    } else if constexpr (std::is_same_v<T, msg::RelationTransition>) {
      transitions.write(m);
    } else if constexpr (std::is_same_v<T, msg::TaskPlan>) {
      plans.write(m);
    } else if constexpr (std::is_same_v<T, msg::ExecutionResult>) {
      results.write(m);
    } else {
      statuses.write(m);
    }
    (void)topic;
  };

  const double cpu_before = children_cpu_s();
  const auto spawned = Clock::now();
  apo::testing::Process recorder(
      {bin("apo-bag"), "record", "--all", "-o", file.string(), "--compression", compression}, env);
  if (!recorder.wait_for_stderr("[info] recording", 30s) || !images.wait_for_readers(1, 30s) ||
      !statuses.wait_for_readers(1, 30s)) {
    std::cerr << "the recorder did not come up:\n" << recorder.stderr_text();
    return 1;
  }
  apo::bench::Frames frames;
  const auto events = apo::bench::schedule(seconds);
  const double cpu_start = proc_cpu_s(recorder.pid());
  const auto start = Clock::now();
  for (const Event& e : events) {
    std::this_thread::sleep_until(
        start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(e.t_s)));
    build(e, dds::now_ns(), frames, write);
  }
  const double window_s = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu_window = proc_cpu_s(recorder.pid()) - cpu_start;
  // Reliable samples still in flight reach the recorder before it is told to stop.
  worlds.wait_for_acknowledgments(5s);
  ranges.wait_for_acknowledgments(5s);
  statuses.wait_for_acknowledgments(5s);
  recorder.signal(SIGINT);
  const auto status = recorder.wait(60s);
  const double life_s = std::chrono::duration<double>(Clock::now() - spawned).count();
  const double cpu_life = children_cpu_s() - cpu_before;
  if (status != 0) {
    std::cerr << "the recorder failed (" << status.value_or(-1) << "):\n" << recorder.stderr_text();
    return 1;
  }

  const rec::McapReader reader(file);
  const auto& s = reader.summary();
  std::printf("recording %.0f s of 640x480 frames at 30 Hz plus all other topics, compression %s\n",
              seconds, compression.c_str());
  std::printf(
      "  recorder CPU, whole process life (getrusage): %.2f s in %.1f s = %.1f%% of a core\n",
      cpu_life, life_s, 100.0 * cpu_life / life_s);
  std::printf(
      "  recorder CPU, while publishing (/proc):      %.2f s in %.1f s = %.1f%% of a core\n",
      cpu_window, window_s, 100.0 * cpu_window / window_s);
  std::printf("  file %s, %llu messages, %zu chunks\n", rec::format_bytes(s.file_size).c_str(),
              static_cast<unsigned long long>(s.statistics.message_count), s.chunk_indexes.size());
  bool lost = false;
  for (const auto& [topic, published] : expected_counts(events)) {
    const rec::Channel* c = s.channel(topic);
    const std::uint64_t got = c != nullptr ? s.statistics.channel_message_counts.at(c->id) : 0;
    std::printf("  %-26s published %6llu  recorded %6llu\n", topic.c_str(),
                static_cast<unsigned long long>(published), static_cast<unsigned long long>(got));
    lost = lost || got < published;
  }
  std::filesystem::remove(file);
  std::printf("  %s\n", lost ? "SOME SAMPLES WERE NOT RECORDED" : "nothing lost");
  return 0;
}

// Counts what arrives on every topic, on a thread of its own.
class Counters {
 public:
  explicit Counters(dds::Participant& p)
      : images_(p, dds::kCameraImage),
        requests_(p, dds::kCaptureRequest),
        ranges_(p, dds::kCameraRange),
        segments_(p, dds::kSegmentEvent),
        worlds_(p, dds::kWorldModel),
        transitions_(p, dds::kRelationTransition),
        plans_(p, dds::kTaskPlan),
        results_(p, dds::kExecutionResult),
        statuses_(p, dds::kStatus) {
    count(images_);
    count(requests_);
    count(ranges_);
    count(segments_);
    count(worlds_);
    count(transitions_);
    count(plans_);
    count(results_);
    count(statuses_);
    thread_ = std::thread([this] { loop_.run(); });
  }
  ~Counters() {
    loop_.stop();
    thread_.join();
  }
  Counters(const Counters&) = delete;
  Counters& operator=(const Counters&) = delete;
  Counters(Counters&&) = delete;
  Counters& operator=(Counters&&) = delete;
  std::map<std::string, std::uint64_t> snapshot() {
    std::lock_guard lock(mutex_);
    return counts_;
  }

 private:
  template <class T>
  void count(dds::Reader<T>& r) {
    loop_.on(r, [this, name = r.topic_name()](T&) {
      std::lock_guard lock(mutex_);
      ++counts_[name];
    });
  }
  dds::Loop loop_;
  dds::Reader<msg::Image> images_;
  dds::Reader<msg::CaptureRequest> requests_;
  dds::Reader<msg::RangeImage> ranges_;
  dds::Reader<msg::SegmentEvent> segments_;
  dds::Reader<msg::WorldModel> worlds_;
  dds::Reader<msg::RelationTransition> transitions_;
  dds::Reader<msg::TaskPlan> plans_;
  dds::Reader<msg::ExecutionResult> results_;
  dds::Reader<msg::ServiceStatus> statuses_;
  std::mutex mutex_;
  std::map<std::string, std::uint64_t> counts_;
  std::thread thread_;
};

// Readers that want everything (rec::lossless_reader_qos: reliable, keep all) on every topic,
// counting what arrives, on a thread of their own. Raw samples: their participant registers
// only raw types.
class LosslessCounters {
 public:
  LosslessCounters() : participant_("bag-bench-lossless-reader", {.domain_id = domain()}) {
    for (const rec::TopicSpec& t : rec::pipeline_topics()) {
      readers_.push_back(std::make_unique<rec::RawReader>(participant_, t.name,
                                                          rec::raw_type_support(t.type_name),
                                                          rec::lossless_reader_qos(t.qos)));
    }
    thread_ = std::thread([this] { run(); });
  }
  ~LosslessCounters() {
    stop_ = true;
    guard_.set_trigger_value(true);
    thread_.join();
  }
  LosslessCounters(const LosslessCounters&) = delete;
  LosslessCounters& operator=(const LosslessCounters&) = delete;
  LosslessCounters(LosslessCounters&&) = delete;
  LosslessCounters& operator=(LosslessCounters&&) = delete;
  std::map<std::string, std::uint64_t> snapshot() {
    std::lock_guard lock(mutex_);
    return counts_;
  }

 private:
  void run() {
    eprosima::fastdds::dds::WaitSet wait_set;
    for (const auto& r : readers_) {
      wait_set.attach_condition(r->condition());
    }
    wait_set.attach_condition(guard_);
    eprosima::fastdds::dds::ConditionSeq triggered;
    rec::RawSample sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (!stop_) {
      wait_set.wait(triggered, eprosima::fastrtps::Duration_t(1.0));
      for (const auto& r : readers_) {
        while (r->take(sample, info)) {
          std::lock_guard lock(mutex_);
          ++counts_[r->topic()];
        }
      }
    }
    for (const auto& r : readers_) {
      wait_set.detach_condition(r->condition());
    }
    wait_set.detach_condition(guard_);
  }
  dds::Participant participant_;
  std::vector<std::unique_ptr<rec::RawReader>> readers_;
  eprosima::fastdds::dds::GuardCondition guard_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::map<std::string, std::uint64_t> counts_;
  std::thread thread_;
};

int replay(double seconds, double rate, bool reliable) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("apo-bag-bench-replay-" + std::to_string(getpid()) + ".mcap");
  generate(file, seconds, rec::Compression::kZstd);
  const auto events = apo::bench::schedule(seconds);
  // Either the pipeline's readers (their presets' QoS) or readers that want everything.
  std::optional<dds::Participant> participant;
  std::optional<Counters> counters;
  std::optional<LosslessCounters> lossless;
  if (reliable) {
    lossless.emplace();
  } else {
    participant.emplace("bag-bench-reader", dds::DdsOptions{.domain_id = domain()});
    counters.emplace(*participant);
  }
  const auto snapshot = [&] { return reliable ? lossless->snapshot() : counters->snapshot(); };
  std::vector<std::string> args = {
      bin("apo-bag"),       "play", file.string(), "--rate", std::to_string(rate),
      "--wait-for-readers", "1"};
  if (reliable) {
    args.emplace_back("--reliable");
  }
  const double cpu_before = children_cpu_s();
  const auto start = Clock::now();
  apo::testing::Process player(args, {{"APO_DOMAIN_ID", std::to_string(domain())}});
  const auto status = player.wait(std::chrono::seconds(static_cast<int>(seconds / rate) + 120));
  const double play_s = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu = children_cpu_s() - cpu_before;
  if (status != 0) {
    std::cerr << "the player failed (" << status.value_or(-1) << "):\n" << player.stderr_text();
    return 1;
  }
  const auto expected = expected_counts(events);
  // Best-effort frames still in the readers' queues: wait until the counts stop growing.
  auto counts = snapshot();
  for (int quiet = 0; quiet < 20 && counts != expected;) {
    std::this_thread::sleep_for(50ms);
    const auto now = snapshot();
    quiet = now == counts ? quiet + 1 : 0;
    counts = now;
  }
  std::printf(
      "replaying a %.0f s recording at %.0fx, %s: %.2f s (%.1f s expected), player CPU %.2f s\n",
      seconds, rate,
      reliable ? "--reliable into reliable keep-all readers"
               : "recorded QoS into readers with the pipeline's QoS",
      play_s, seconds / rate, cpu);
  std::uint64_t lost = 0;
  std::uint64_t lost_reliable = 0;  // on topics whose readers are reliable
  for (const auto& [topic, n] : expected) {
    const std::uint64_t got = counts[topic];
    const std::uint64_t missing = n > got ? n - got : 0;
    std::printf("  %-26s played %6llu  received %6llu  lost %llu\n", topic.c_str(),
                static_cast<unsigned long long>(n), static_cast<unsigned long long>(got),
                static_cast<unsigned long long>(missing));
    lost += missing;
    const bool reliable_reader =
        reliable || dds::reader_qos(rec::pipeline_topic(topic)->qos).reliability().kind ==
                        eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
    lost_reliable += reliable_reader ? missing : 0;
  }
  std::printf("  %s\n", lost == 0            ? "nothing lost"
                        : lost_reliable == 0 ? "best-effort samples were lost (expected: the "
                                               "readers fell behind and nothing waits for them)"
                                             : "SAMPLES OF RELIABLE READERS WERE LOST");
  std::filesystem::remove(file);
  // Best-effort losses are what the recorded QoS does; a reliable reader must get everything.
  return lost_reliable == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  const auto flag = [&](const char* name, const char* fallback) -> std::string {
    for (int i = 2; i + 1 < argc; ++i) {
      if (std::string(argv[i]) == name) {
        return argv[i + 1];
      }
    }
    return fallback;
  };
  setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    if (mode == "record") {
      return record(std::stod(flag("--seconds", "20")), flag("--compression", "zstd"));
    }
    if (mode == "replay") {
      const bool reliable =
          std::find(argv + 2, argv + argc, std::string("--reliable")) != argv + argc;
      return replay(std::stod(flag("--seconds", "60")), std::stod(flag("--rate", "10")), reliable);
    }
    if (mode == "generate" && argc > 2) {
      const auto c = rec::compression_from_string(flag("--compression", "zstd"));
      generate(argv[2], std::stod(flag("--seconds", "60")), c.value_or(rec::Compression::kZstd));
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "bag_bench: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "usage: bag_bench record [--seconds S] [--compression zstd|lz4|none]\n"
               "       bag_bench replay [--seconds S] [--rate R] [--reliable]\n"
               "       bag_bench generate FILE [--seconds S] [--compression C]\n";
  return 2;
}

// DDS benchmarks between two processes over shared memory, with the default (loopback) profile:
//
//   dds_bench latency [--rounds N]   half round-trip latency, 64 B and 1.2 MB samples, through the
//                                    project's Writer/Reader/Loop versus raw Fast DDS entities with
//                                    the same QoS, interleaved in one run; prints the overhead.
//   dds_bench stream [--seconds S]   640x480 float range images at 30 Hz for S seconds (default 60)
//                                    from one process to another; prints how many were lost.
//
// The parent forks the peer process itself and ends it when done.

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <sys/wait.h>

#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/writer.hpp"
#include "apo/msg/testing/samples.hpp"

namespace {

namespace dds = apo::dds;
namespace msg = apo::msg;
using Clock = std::chrono::steady_clock;
namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

constexpr dds::Topic<msg::RangeImage> kPing{"bench/ping", dds::QosPreset::kCommand};
constexpr dds::Topic<msg::RangeImage> kPong{"bench/pong", dds::QosPreset::kCommand};
constexpr dds::Topic<msg::RangeImage> kStream{"bench/stream", dds::QosPreset::kCapture};

int domain() { return 201 + static_cast<int>(getpid() % 30); }

// A range image of w*h floats: 64 B payload for 4x4, 1.2 MB for 640x480.
msg::RangeImage image(std::uint32_t w, std::uint32_t h) {
  msg::RangeImage m = msg::testing::sample<msg::RangeImage>();
  m.intrinsics().width(w);
  m.intrinsics().height(h);
  m.depth_m().assign(std::size_t{w} * h, 0.8f);
  return m;
}

// ---- the echo peers --------------------------------------------------------------------------

void echo_wrapped(int domain_id) {
  dds::Participant p("bench-echo", {.domain_id = domain_id});
  dds::Reader<msg::RangeImage> in(p, kPing);
  dds::Writer<msg::RangeImage> out(p, kPong);
  dds::Loop loop;
  loop.on(in, [&](msg::RangeImage& m) { out.write(m); });
  loop.run();
}

// The same echo with Fast DDS entities used directly: same types, same QoS, no validation.
struct RawEndpoints {
  fdds::TypeSupport type{new msg::RangeImagePubSubType()};
  fdds::DataReader* reader = nullptr;
  fdds::DataWriter* writer = nullptr;
  RawEndpoints(dds::Participant& p, const dds::Topic<msg::RangeImage>& in,
               const dds::Topic<msg::RangeImage>& out) {
    reader = p.subscriber().create_datareader(&p.topic(in.name, type), dds::reader_qos(in.qos));
    writer = p.publisher().create_datawriter(&p.topic(out.name, type), dds::writer_qos(out.qos));
  }
};

void echo_raw(int domain_id) {
  dds::Participant p("bench-echo-raw", {.domain_id = domain_id});
  RawEndpoints e(p, kPing, kPong);
  fdds::WaitSet ws;
  e.reader->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
  ws.attach_condition(e.reader->get_statuscondition());
  msg::RangeImage m;
  fdds::SampleInfo info;
  fdds::ConditionSeq active;
  while (true) {
    ws.wait(active, eprosima::fastrtps::Duration_t(1, 0));
    while (e.reader->take_next_sample(&m, &info) == ReturnCode::RETCODE_OK) {
      if (info.valid_data) {
        e.writer->write(&m);
      }
    }
  }
}

// Peers are fresh processes (fork + exec of this binary): forking a process that already runs
// Fast DDS threads would copy its locks but not its threads.
pid_t spawn(const char* mode, int domain_id, const std::string& extra = "") {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string d = std::to_string(domain_id);
    execl("/proc/self/exe", "dds_bench", mode, d.c_str(), extra.c_str(), nullptr);
    _exit(127);
  }
  return pid;
}

void end(pid_t pid) {
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
}

// ---- the ping sides --------------------------------------------------------------------------

struct Stats {
  double median_us;
  double p90_us;
};

Stats stats(std::vector<double> half_rtt_us) {
  std::sort(half_rtt_us.begin(), half_rtt_us.end());
  return {half_rtt_us[half_rtt_us.size() / 2], half_rtt_us[half_rtt_us.size() * 9 / 10]};
}

std::vector<double> ping_wrapped(int domain_id, const msg::RangeImage& sample, int rounds) {
  dds::Participant p("bench-ping", {.domain_id = domain_id});
  dds::Writer<msg::RangeImage> out(p, kPing);
  dds::Reader<msg::RangeImage> in(p, kPong);
  dds::Loop loop;
  bool got = false;
  loop.on(in, [&](msg::RangeImage&) { got = true; });
  out.wait_for_readers(1, std::chrono::seconds(20));
  in.wait_for_writers(1, std::chrono::seconds(20));
  std::vector<double> times;
  for (int i = -20; i < rounds; ++i) {  // 20 warm-up rounds
    got = false;
    const auto t0 = Clock::now();
    out.write(sample);
    loop.run_until([&] { return got; }, std::chrono::seconds(5));
    if (i >= 0) {
      times.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / 2);
    }
  }
  return times;
}

std::vector<double> ping_raw(int domain_id, const msg::RangeImage& sample, int rounds) {
  dds::Participant p("bench-ping-raw", {.domain_id = domain_id});
  RawEndpoints e(p, kPong, kPing);
  fdds::WaitSet ws;
  e.reader->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
  ws.attach_condition(e.reader->get_statuscondition());
  for (int k = 0; k < 4000; ++k) {  // up to 20 s for matching
    fdds::PublicationMatchedStatus pm;
    fdds::SubscriptionMatchedStatus sm;
    e.writer->get_publication_matched_status(pm);
    e.reader->get_subscription_matched_status(sm);
    if (pm.current_count > 0 && sm.current_count > 0) {
      break;
    }
    usleep(5000);
  }
  msg::RangeImage m;
  fdds::SampleInfo info;
  fdds::ConditionSeq active;
  std::vector<double> times;
  for (int i = -20; i < rounds; ++i) {
    const auto t0 = Clock::now();
    e.writer->write(const_cast<msg::RangeImage*>(&sample));
    bool got = false;
    while (!got) {
      ws.wait(active, eprosima::fastrtps::Duration_t(5, 0));
      while (e.reader->take_next_sample(&m, &info) == ReturnCode::RETCODE_OK) {
        got = got || info.valid_data;
      }
    }
    if (i >= 0) {
      times.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / 2);
    }
  }
  return times;
}

int latency(int rounds) {
  struct Case {
    const char* name;
    msg::RangeImage sample;
    int rounds;
  };
  const std::vector<Case> cases = {{"64 B", image(4, 4), rounds},
                                   {"1.2 MB", image(640, 480), std::max(50, rounds / 5)}};
  std::printf("half round-trip latency over shared memory, reliable, synchronous writer\n");
  std::printf("%-8s %-10s %12s %12s\n", "payload", "api", "median us", "p90 us");
  bool ok = true;
  constexpr int kRepetitions = 5;
  for (const Case& c : cases) {
    // Interleaved repetitions against drift; the verdict compares the pooled medians.
    std::vector<double> raw_all;
    std::vector<double> wrapped_all;
    for (int rep = 0; rep < kRepetitions; ++rep) {
      const int d = domain();
      pid_t peer = spawn("echo-raw", d);
      const std::vector<double> raw = ping_raw(d, c.sample, c.rounds);
      end(peer);
      peer = spawn("echo-wrapped", d);
      const std::vector<double> wrapped = ping_wrapped(d, c.sample, c.rounds);
      end(peer);
      const Stats r = stats(raw);
      const Stats w = stats(wrapped);
      std::printf("%-8s %-10s %12.1f %12.1f\n", c.name, "raw", r.median_us, r.p90_us);
      std::printf("%-8s %-10s %12.1f %12.1f\n", c.name, "apo::dds", w.median_us, w.p90_us);
      raw_all.insert(raw_all.end(), raw.begin(), raw.end());
      wrapped_all.insert(wrapped_all.end(), wrapped.begin(), wrapped.end());
    }
    const Stats r = stats(raw_all);
    const Stats w = stats(wrapped_all);
    const double overhead = w.median_us / r.median_us - 1.0;
    std::printf("%-8s pooled medians: raw %.1f us, apo::dds %.1f us: wrapper overhead %+.1f%% "
                "(target <= 10%%)\n",
                c.name, r.median_us, w.median_us, overhead * 100);
    ok = ok && overhead <= 0.10;
  }
  return ok ? 0 : 1;
}

// ---- stream ------------------------------------------------------------------------------------

void stream_publisher(int domain_id, std::uint64_t frames) {
  dds::Participant p("bench-stream-pub", {.domain_id = domain_id});
  dds::Writer<msg::RangeImage> out(p, kStream);
  out.wait_for_readers(1, std::chrono::seconds(20));
  msg::RangeImage m = image(640, 480);
  auto next = Clock::now();
  for (std::uint64_t i = 1; i <= frames; ++i) {
    m.capture_id(i);
    out.write(m);
    next += std::chrono::microseconds(33'333);
    std::this_thread::sleep_until(next);
  }
  out.wait_for_acknowledgments(std::chrono::seconds(10));
}

int stream(double seconds) {
  const int d = domain();
  const auto frames = static_cast<std::uint64_t>(seconds * 30);
  const pid_t publisher = spawn("stream-publisher", d, std::to_string(frames));
  dds::Participant p("bench-stream-sub", {.domain_id = d});
  dds::Reader<msg::RangeImage> in(p, kStream);
  dds::Loop loop;
  std::uint64_t received = 0;
  std::uint64_t last = 0;
  std::uint64_t gaps = 0;
  loop.on(in, [&](msg::RangeImage& m) {
    ++received;
    if (m.capture_id() != last + 1) {
      ++gaps;
    }
    last = m.capture_id();
  });
  const auto t0 = Clock::now();
  loop.run_until([&] { return last >= frames; },
                 std::chrono::seconds(static_cast<long>(seconds) + 30));
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  waitpid(publisher, nullptr, 0);
  std::printf(
      "range images 640x480 float (1.2 MB) at 30 Hz for %.0f s: sent %llu, received %llu, "
      "lost %llu, out-of-order gaps %llu, %.1f s\n",
      seconds, static_cast<unsigned long long>(frames), static_cast<unsigned long long>(received),
      static_cast<unsigned long long>(frames - received), static_cast<unsigned long long>(gaps),
      elapsed);
  return received == frames ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  const auto flag = [&](const char* name, double fallback) {
    for (int i = 2; i + 1 < argc; ++i) {
      if (std::string(argv[i]) == name) {
        return std::stod(argv[i + 1]);
      }
    }
    return fallback;
  };
  setvbuf(stdout, nullptr, _IOLBF, 0);
  if (mode == "echo-raw" && argc > 2) {
    echo_raw(std::stoi(argv[2]));
    return 0;
  }
  if (mode == "echo-wrapped" && argc > 2) {
    echo_wrapped(std::stoi(argv[2]));
    return 0;
  }
  if (mode == "stream-publisher" && argc > 3) {
    stream_publisher(std::stoi(argv[2]), std::stoull(argv[3]));
    return 0;
  }
  if (mode == "latency") {
    return latency(static_cast<int>(flag("--rounds", 1000)));
  }
  if (mode == "stream") {
    return stream(flag("--seconds", 60));
  }
  std::cerr << "usage: dds_bench latency [--rounds N] | stream [--seconds S]\n";
  return 2;
}

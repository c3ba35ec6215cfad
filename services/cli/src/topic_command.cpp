// apo topic list | echo TOPIC | hz TOPIC | pub TOPIC JSON: introspection in the style of ros2.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <string>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "apo/dds/loop.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "apo/msg/json.hpp"
#include "commands.hpp"

namespace apo::cli {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage =
    "usage: apo topic list [--wait S] [--json]\n"
    "       apo topic echo TOPIC [--full] [--count N] [--timeout S]\n"
    "       apo topic hz TOPIC [--window N] [--count N] [--timeout S]\n"
    "       apo topic pub TOPIC JSON|@FILE|- [--rate HZ] [--count N] [--once] [--wait-readers N]\n"
    "  pub: --count N stops publishing after N samples but keeps the writer (and its\n"
    "       transient-local history) until SIGINT; --once publishes one, waits for the\n"
    "       matched readers to acknowledge it and exits\n"
    "  (all take --domain N and --profile FILE)\n";

std::string known_topics() {
  std::string names;
  dds::for_each_topic([&](const auto& t) {
    names += names.empty() ? "" : ", ";
    names += t.name;
  });
  return names;
}

// Dispatches to f(topic) for a pipeline topic, or throws a UsageError naming the known ones.
template <class F>
void with_topic(const std::string& name, F&& f) {
  if (!dds::visit_topic(name, f)) {
    throw UsageError("unknown topic '" + name + "' (known: " + known_topics() + ")");
  }
}

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

// ---- list ------------------------------------------------------------------------------------

class DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  struct Endpoints {
    std::string type;
    std::string writer_qos;  // the QoS preset the first writer's discovered QoS corresponds to
    std::map<std::string, bool> writers;  // guid -> alive
    std::map<std::string, bool> readers;
  };

  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    const bool present = info.status != S::REMOVED_WRITER;
    record(info.info.topicName().to_string(), info.info.typeName().to_string(), guid(info.info),
           present, true);
    if (present) {
      std::lock_guard lock(mutex_);
      auto& qos = topics_[info.info.topicName().to_string()].writer_qos;
      if (qos.empty()) {
        qos = preset_name(info.info);
      }
    }
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERY_STATUS;
    record(info.info.topicName().to_string(), info.info.typeName().to_string(), guid(info.info),
           info.status != S::REMOVED_READER, false);
  }

  std::map<std::string, Endpoints> snapshot() {
    std::lock_guard lock(mutex_);
    return topics_;
  }

 private:
  // Names the preset (qos.hpp) whose writer QoS the discovered one is, from what discovery carries:
  // reliability, durability, liveliness lease and whether the topic is keyed.
  static std::string preset_name(const eprosima::fastrtps::rtps::WriterProxyData& w) {
    const auto& q = w.m_qos;
    if (q.m_reliability.kind == fdds::BEST_EFFORT_RELIABILITY_QOS) {
      return "sensor_data";
    }
    if (q.m_durability.kind == fdds::VOLATILE_DURABILITY_QOS) {
      return "command";
    }
    if (q.m_liveliness.lease_duration != eprosima::fastrtps::c_TimeInfinite) {
      return "status";
    }
    return w.topicKind() == eprosima::fastrtps::rtps::WITH_KEY ? "state" : "capture";
  }

  template <class Info>
  static std::string guid(const Info& info) {
    std::ostringstream out;
    out << info.guid();
    return out.str();
  }
  void record(const std::string& topic, const std::string& type, const std::string& guid,
              bool present, bool writer) {
    std::lock_guard lock(mutex_);
    Endpoints& e = topics_[topic];
    e.type = type;
    auto& side = writer ? e.writers : e.readers;
    if (present) {
      side[guid] = true;
    } else {
      side.erase(guid);
    }
  }

  std::mutex mutex_;
  std::map<std::string, Endpoints> topics_;
};

int list(const Args& args) {
  DiscoveryListener listener;
  dds::Participant participant("apo-topic-list", args.dds(), &listener);
  // Discovery has no end; wait long enough for the participants on this host to announce.
  std::this_thread::sleep_for(seconds(args.number("--wait", 1.5)));
  const auto topics = listener.snapshot();
  if (args.has("--json")) {
    for (const auto& [name, e] : topics) {
      std::cout << nlohmann::json{{"topic", name},
                                  {"type", e.type},
                                  {"writers", e.writers.size()},
                                  {"qos", e.writer_qos},
                                  {"readers", e.readers.size()}}
                       .dump()
                << "\n";
    }
    return 0;
  }
  std::cout << std::left << std::setw(28) << "TOPIC" << std::setw(32) << "TYPE" << std::setw(9)
            << "WRITERS"
            << "READERS\n";
  for (const auto& [name, e] : topics) {
    if (e.writers.empty() && e.readers.empty()) {
      continue;
    }
    std::cout << std::left << std::setw(28) << name << std::setw(32) << e.type << std::setw(9)
              << e.writers.size() << e.readers.size() << "\n";
  }
  return 0;
}

// ---- echo, hz --------------------------------------------------------------------------------

int echo(const Args& args, const std::string& name) {
  const bool full = args.has("--full");
  const auto max_count = static_cast<std::size_t>(args.number("--count", 0));
  const double timeout_s = args.number("--timeout", 0);
  int code = 0;
  with_topic(name, [&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    dds::StopOnSignals signals;
    dds::Participant participant("apo-topic-echo", args.dds());
    dds::Reader<T> reader(participant, topic);
    dds::Loop loop(&participant.health());
    std::size_t count = 0;
    loop.on(reader, [&](T& m) {
      const nlohmann::json j = msg::to_json(m);
      std::cout << msg::to_text(full ? j : msg::abbreviate(j, 32, 256)) << std::endl;
      if (max_count != 0 && ++count >= max_count) {
        loop.stop();
      }
    });
    signals.start(loop);
    if (timeout_s > 0) {
      const bool done = loop.run_until([&] { return loop.stopped(); }, seconds(timeout_s));
      code = (done || max_count == 0) ? 0 : 1;
      if (!done && max_count != 0) {
        std::cerr << "apo topic echo: " << count << " of " << max_count << " samples on " << name
                  << " within " << timeout_s << " s\n";
      }
    } else {
      loop.run();
    }
  });
  return code;
}

int hz(const Args& args, const std::string& name) {
  const auto window = static_cast<std::size_t>(args.number("--window", 100));
  const auto reports = static_cast<std::size_t>(args.number("--count", 0));
  const double timeout_s = args.number("--timeout", 0);
  with_topic(name, [&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    dds::StopOnSignals signals;
    dds::Participant participant("apo-topic-hz", args.dds());
    dds::Reader<T> reader(participant, topic);
    dds::Loop loop(&participant.health());
    std::deque<Clock::time_point> arrivals;
    std::size_t printed = 0;
    loop.on(reader, [&](T&) {
      arrivals.push_back(Clock::now());
      if (arrivals.size() > window + 1) {
        arrivals.pop_front();
      }
    });
    loop.every(std::chrono::seconds(1), [&] {
      if (arrivals.size() < 2) {
        std::cout << "no new messages" << std::endl;
      } else {
        std::vector<double> gaps;
        for (std::size_t i = 1; i < arrivals.size(); ++i) {
          gaps.push_back(std::chrono::duration<double>(arrivals[i] - arrivals[i - 1]).count());
        }
        const double mean = std::accumulate(gaps.begin(), gaps.end(), 0.0) / gaps.size();
        double var = 0;
        for (const double g : gaps) {
          var += (g - mean) * (g - mean);
        }
        const auto [lo, hi] = std::minmax_element(gaps.begin(), gaps.end());
        std::cout << std::fixed << std::setprecision(3) << "average rate: " << 1.0 / mean
                  << " Hz  min: " << *lo << " s  max: " << *hi
                  << " s  std dev: " << std::sqrt(var / gaps.size())
                  << " s  window: " << gaps.size() + 1 << std::endl;
      }
      if (reports != 0 && ++printed >= reports) {
        loop.stop();
      }
    });
    signals.start(loop);
    if (timeout_s > 0) {
      loop.run_until([&] { return loop.stopped(); }, seconds(timeout_s));
    } else {
      loop.run();
    }
  });
  return 0;
}

// ---- pub -------------------------------------------------------------------------------------

nlohmann::json read_json_argument(const std::string& text) {
  std::string content = text;
  std::string source = "JSON argument";
  if (text == "-" || (!text.empty() && text[0] == '@')) {
    source = text == "-" ? "stdin" : text.substr(1);
    std::stringstream buffer;
    if (text == "-") {
      buffer << std::cin.rdbuf();
    } else {
      std::ifstream in(source);
      if (!in) {
        throw UsageError("cannot open " + source);
      }
      buffer << in.rdbuf();
    }
    content = buffer.str();
  }
  try {
    return nlohmann::json::parse(content);
  } catch (const nlohmann::json::parse_error& e) {
    throw UsageError(source + ": invalid JSON: " + e.what());
  }
}

int pub(const Args& args, const std::string& name, const std::string& json_text) {
  const double rate = args.number("--rate", 1.0);
  const bool once = args.has("--once");
  const auto count = once ? std::size_t{1} : static_cast<std::size_t>(args.number("--count", 0));
  const int wait_readers = static_cast<int>(args.number("--wait-readers", 0));
  if (!(rate > 0)) {
    throw UsageError("--rate must be positive");
  }
  const nlohmann::json j = read_json_argument(json_text);
  int code = 0;
  with_topic(name, [&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    T sample;
    try {
      sample = msg::from_json<T>(j);
    } catch (const msg::JsonError& e) {
      throw UsageError(std::string("sample for ") + std::string(topic.name) + ": " + e.what());
    }
    dds::StopOnSignals signals;
    dds::Participant participant("apo-topic-pub", args.dds());
    dds::Writer<T> writer(participant, topic);
    dds::Loop loop(&participant.health());
    if (wait_readers > 0 && !writer.wait_for_readers(wait_readers, std::chrono::seconds(10))) {
      std::cerr << "apo topic pub: fewer than " << wait_readers << " readers on " << name
                << " after 10 s\n";
      code = 1;
      return;
    }
    std::size_t sent = 0;
    const auto send = [&] {
      if (count != 0 && sent >= count) {
        return;
      }
      if (sample.header().stamp_ns() == 0) {
        sample.header().stamp_ns(dds::now_ns());
      }
      writer.write(sample);
      ++sent;
      std::cerr << "published " << sent << std::endl;
      if (once) {
        writer.wait_for_acknowledgments(std::chrono::seconds(5));
        loop.stop();
      }
    };
    send();
    loop.every(seconds(1.0 / rate), send);
    signals.start(loop);
    loop.run();
  });
  return code;
}

}  // namespace

int topic_command(int argc, char** argv) {
  try {
    const Args args(argc, argv,
                    {"--wait", "--count", "--timeout", "--window", "--rate", "--wait-readers"},
                    {"--full", "--json", "--once"});
    const auto& pos = args.positional();
    if (pos.empty()) {
      throw UsageError("missing verb");
    }
    if (pos[0] == "list" && pos.size() == 1) {
      return list(args);
    }
    if (pos[0] == "echo" && pos.size() == 2) {
      return echo(args, pos[1]);
    }
    if (pos[0] == "hz" && pos.size() == 2) {
      return hz(args, pos[1]);
    }
    if (pos[0] == "pub" && pos.size() == 3) {
      return pub(args, pos[1], pos[2]);
    }
    throw UsageError("bad arguments");
  } catch (const UsageError& e) {
    std::cerr << "apo topic: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "apo topic: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace apo::cli

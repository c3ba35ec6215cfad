// apo bag record | play | info | reindex | check | cat: MCAP recordings of the pipeline's
// topics, in the style of `ros2 bag`.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "apo/bag/bag.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/service.hpp"
#include "apo/msg/json.hpp"
#include "apo/recorder/check.hpp"
#include "apo/recorder/info.hpp"
#include "apo/recorder/playback.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/reindex.hpp"
#include "conversions.hpp"
#include "player.hpp"
#include "recording.hpp"

namespace apo::bag {
namespace {

using recorder::McapError;

constexpr const char* kUsage =
    "usage: apo bag <verb> [args]\n"
    "  record [-o FILE] [TOPIC ... | --all]   record the pipeline's topics to an MCAP file\n"
    "         [--compression zstd|lz4|none] [--compression-level N] [--chunk-size BYTES]\n"
    "         [--chunk-duration S] [--split-size BYTES] [--split-duration S]\n"
    "         [--duration S] [--count N]\n"
    "  play FILE [--rate R] [--start-offset S] [--loop] [--topics T ...] [--remap A:=B ...]\n"
    "         [--wait-for-readers N] [--wait-timeout S] [--ack-timeout S] [--reliable]\n"
    "                                        inject a recording with its timing and the QoS it\n"
    "                                        was recorded with; --reliable: reliable writers that\n"
    "                                        wait (each write at most --ack-timeout) for reliable\n"
    "                                        readers to acknowledge, so none loses a sample\n"
    "  info FILE [--json]                    topics, types, counts, time range, size, compression\n"
    "  reindex FILE                          restore the summary of a cut-off recording (exit 1\n"
    "                                        if it still fails check)\n"
    "  check FILE                            verify the file's structure and every CRC\n"
    "  cat FILE [--topics T ...] [--full] [--count N]\n"
    "                                        print the messages as JSON lines\n"
    "  (record and play take --domain N and --profile FILE, or $APO_DOMAIN_ID and\n"
    "  $APO_FASTDDS_PROFILE)\n";

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// --flag, --flag VALUE (repeatable), --flag V1 V2 ... (lists: values up to the next option) and
// positionals; --domain and --profile go into the DDS options.
class CommandLine {
 public:
  CommandLine(int argc, char** argv, const std::set<std::string>& valued,
              const std::set<std::string>& lists, const std::set<std::string>& switches) {
    dds_ = dds::dds_options_from_environment();
    for (int i = 2; i < argc; ++i) {
      std::string arg = argv[i];
      if (arg == "-o") {
        arg = "--output";
      }
      if (arg.size() < 2 || arg.rfind("--", 0) != 0) {
        positional_.push_back(arg);
        continue;
      }
      const bool is_dds = arg == "--domain" || arg == "--profile";
      if (lists.contains(arg)) {
        auto& values = flags_[arg];
        while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) {
          values.push_back(argv[++i]);
        }
        if (values.empty()) {
          throw UsageError(arg + " needs at least one value");
        }
        continue;
      }
      if (!is_dds && !valued.contains(arg) && !switches.contains(arg)) {
        throw UsageError("unknown option '" + arg + "'");
      }
      if (switches.contains(arg)) {
        flags_[arg];
        continue;
      }
      if (i + 1 >= argc) {
        throw UsageError(arg + " needs a value");
      }
      const std::string value = argv[++i];
      if (arg == "--domain") {
        try {
          dds_.domain_id = dds::parse_domain_id(value, "--domain");
        } catch (const std::invalid_argument& e) {
          throw UsageError(e.what());
        }
      } else if (arg == "--profile") {
        dds_.profile_file = value;
      } else {
        flags_[arg].push_back(value);
      }
    }
  }

  const dds::DdsOptions& dds() const { return dds_; }
  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& flag) const { return flags_.contains(flag); }
  std::vector<std::string> values(const std::string& flag) const {
    const auto it = flags_.find(flag);
    return it == flags_.end() ? std::vector<std::string>{} : it->second;
  }
  std::optional<std::string> value(const std::string& flag) const {
    const auto v = values(flag);
    return v.empty() ? std::nullopt : std::optional(v.back());
  }
  double number(const std::string& flag, double fallback) const {
    const auto text = value(flag);
    if (!text) {
      return fallback;
    }
    try {
      std::size_t used = 0;
      const double v = std::stod(*text, &used);
      if (used == text->size() && std::isfinite(v)) {
        return v;
      }
    } catch (const std::exception&) {
    }
    throw UsageError(flag + ": '" + *text + "' is not a number");
  }
  std::uint64_t count(const std::string& flag, std::uint64_t fallback) const {
    const double v = number(flag, static_cast<double>(fallback));
    if (v < 0 || v != std::floor(v)) {
      throw UsageError(flag + " must be a non-negative integer");
    }
    return static_cast<std::uint64_t>(v);
  }
  std::string file() const {
    if (positional_.size() != 1) {
      throw UsageError("expected one FILE");
    }
    return positional_.front();
  }

 private:
  dds::DdsOptions dds_;
  std::vector<std::string> positional_;
  std::map<std::string, std::vector<std::string>> flags_;
};

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

int record(const CommandLine& args) {
  recorder::RecordingOptions options;
  options.topics = args.positional();
  if (args.has("--all") && !options.topics.empty()) {
    throw UsageError("give topics or --all, not both");
  }
  if (const auto c = args.value("--compression")) {
    const auto compression = recorder::compression_from_string(*c);
    if (!compression || c->empty()) {
      throw UsageError("--compression must be zstd, lz4 or none");
    }
    options.mcap.compression = *compression;
  }
  options.mcap.compression_level = static_cast<int>(args.count("--compression-level", 0));
  options.mcap.chunk_size = args.count("--chunk-size", options.mcap.chunk_size);
  if (options.mcap.chunk_size < 1024) {
    throw UsageError("--chunk-size must be at least 1024 bytes");
  }
  options.chunk_duration_s = args.number("--chunk-duration", options.chunk_duration_s);
  if (!(options.chunk_duration_s > 0)) {
    throw UsageError("--chunk-duration must be positive");
  }
  options.split_size_bytes = args.count("--split-size", 0);
  options.split_duration_s = args.number("--split-duration", 0);
  options.max_messages = args.count("--count", 0);
  const double duration_s = args.number("--duration", 0);
  options.output =
      args.value("--output")
          .value_or(recorder::recording_path(std::filesystem::current_path(), "apo", dds::now_ns())
                        .string());
  try {
    recorder::resolve_topics(options.topics);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }

  dds::StopOnSignals signals;  // before any thread exists
  dds::Loop loop;
  recorder::Recorder rec(args.dds(), "apo-bag-record", options, nullptr, [&] { loop.stop(); });
  const std::size_t topics =
      options.topics.empty() ? recorder::pipeline_topics().size() : options.topics.size();
  std::cerr << "[info] recording " << topics << " topics on domain " << args.dds().domain_id
            << " to " << options.output.string() << std::endl;
  signals.start(loop);
  if (duration_s > 0) {
    loop.run_until([&] { return loop.stopped(); }, seconds(duration_s));
  } else {
    loop.run();
  }
  rec.stop();
  for (const auto& f : rec.files()) {
    std::error_code ignored;
    std::cerr << "[info] wrote " << f.string() << " ("
              << recorder::format_bytes(std::filesystem::file_size(f, ignored)) << ")\n";
  }
  std::cerr << "[info] recorded " << rec.messages() << " messages" << std::endl;
  return 0;
}

int play(const CommandLine& args) {
  const std::string file = args.file();
  recorder::PlayOptions options;
  options.rate = args.number("--rate", 1.0);
  if (!(options.rate > 0)) {
    throw UsageError("--rate must be positive");
  }
  options.start_offset_s = args.number("--start-offset", 0.0);
  if (options.start_offset_s < 0) {
    throw UsageError("--start-offset must not be negative");
  }
  options.loop = args.has("--loop");
  if (args.has("--topics")) {
    const auto t = args.values("--topics");
    options.topics = std::set<std::string>(t.begin(), t.end());
  }
  for (const std::string& r : args.values("--remap")) {
    try {
      recorder::parse_remap(r, options.remap);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  options.wait_for_readers = static_cast<int>(args.count("--wait-for-readers", 0));
  options.wait_timeout_s = args.number("--wait-timeout", options.wait_timeout_s);
  options.ack_timeout_s = args.number("--ack-timeout", options.ack_timeout_s);
  if (options.wait_timeout_s < 0 || options.ack_timeout_s < 0) {
    throw UsageError("--wait-timeout and --ack-timeout must not be negative");
  }
  options.reliable = args.has("--reliable");
  if (options.reliable && !(options.ack_timeout_s > 0)) {
    // Each write may wait this long for acknowledgements: 0 would fail every write that finds
    // the few unacknowledged samples a paced writer keeps.
    throw UsageError("--reliable needs a positive --ack-timeout (the longest a write waits)");
  }
  options.progress = isatty(STDERR_FILENO) == 1;

  const recorder::McapReader reader(file);
  for (const std::string& w : reader.summary().warnings) {
    std::cerr << "[warn] " << file << ": " << w << "\n";
  }
  dds::StopOnSignals signals;
  dds::Participant participant("apo-bag-play", args.dds());
  dds::Loop loop;
  signals.start(loop);
  const recorder::PlayReport report =
      recorder::play(reader, participant, options, loop, std::cerr, std::cerr);
  std::cerr << "[info] played " << report.published << " messages"
            << (report.interrupted ? " (interrupted)" : "") << std::endl;
  if (report.stalled) {
    std::cerr << "apo bag play: error: " << *report.stalled << std::endl;
  }
  return report.acknowledged ? 0 : 1;
}

int info(const CommandLine& args) {
  const recorder::McapReader reader(args.file());
  if (args.has("--json")) {
    std::cout << msg::to_text(recorder::info_json(reader.summary())) << std::endl;
  } else {
    std::cout << recorder::format_info(reader.summary()) << std::flush;
  }
  return 0;
}

int reindex(const CommandLine& args) {
  const std::string file = args.file();
  const recorder::ReindexReport r = recorder::reindex(file);
  for (const std::string& p : r.problems) {
    std::cerr << "[warn] " << p << "\n";
  }
  std::cout << "reindexed " << file << ": " << r.chunks << " chunks, " << r.messages << " messages";
  if (r.was_truncated) {
    std::cout << "; the recording was cut off: " << recorder::format_bytes(r.bytes_dropped)
              << " after its last complete record dropped";
  }
  std::cout << std::endl;
  if (!r.repaired()) {
    // A corrupt chunk cannot be repaired, only left out of the index: the file still fails
    // `check`, and a script must not take it for sound.
    for (const std::string& p : r.remaining) {
      std::cerr << "[error] " << p << "\n";
    }
    std::cerr << "apo bag reindex: " << file << ": " << r.remaining.size()
              << (r.remaining.size() == 1 ? " problem remains" : " problems remain")
              << " after reindexing (apo bag check lists them); the file is readable without "
                 "the chunks left out"
              << std::endl;
    return 1;
  }
  return 0;
}

int check(const CommandLine& args) {
  const std::string file = args.file();
  const recorder::CheckReport r = recorder::check_file(file);
  for (const std::string& p : r.problems) {
    std::cout << file << ": " << p << "\n";
  }
  if (!r.ok()) {
    std::cout << file << ": " << r.problems.size() << " problems" << std::endl;
    return 1;
  }
  std::cout << file << ": ok (" << r.messages << " messages in " << r.chunks << " chunks)"
            << std::endl;
  return 0;
}

int cat(const CommandLine& args) {
  const recorder::McapReader reader(args.file());
  recorder::ReadOptions options;
  if (args.has("--topics")) {
    const auto t = args.values("--topics");
    options.topics = std::set<std::string>(t.begin(), t.end());
  }
  const bool full = args.has("--full");
  const std::uint64_t max = args.count("--count", 0);
  std::uint64_t n = 0;
  reader.read_messages(options, [&](const recorder::MessageView& m) {
    nlohmann::json line = {{"topic", m.channel.topic},
                           {"log_time_ns", m.header.log_time},
                           {"publish_time_ns", m.header.publish_time},
                           {"sequence", m.header.sequence}};
    const auto decoded =
        m.schema != nullptr ? recorder::cdr_to_json(m.schema->name, m.data) : std::nullopt;
    if (decoded) {
      line["message"] = full ? *decoded : msg::abbreviate(*decoded, 32, 256);
    } else {
      line["message"] = nullptr;
      line["bytes"] = m.data.size();
    }
    std::cout << msg::to_text(line) << '\n';
    return max == 0 || ++n < max;
  });
  std::cout << std::flush;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help" ||
      std::string(argv[1]) == "help") {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string verb = argv[1];
  for (int i = 2; i < argc; ++i) {
    if (std::string(argv[i]) == "-h" || std::string(argv[i]) == "--help") {
      std::cout << kUsage;  // `apo bag play --help`
      return 0;
    }
  }
  try {
    if (verb == "record") {
      return record(CommandLine(
          argc, argv,
          {"--output", "--compression", "--compression-level", "--chunk-size", "--chunk-duration",
           "--split-size", "--split-duration", "--duration", "--count"},
          {}, {"--all"}));
    }
    if (verb == "play") {
      return play(CommandLine(argc, argv,
                              {"--rate", "--start-offset", "--remap", "--wait-for-readers",
                               "--wait-timeout", "--ack-timeout"},
                              {"--topics"}, {"--loop", "--reliable"}));
    }
    if (verb == "info") {
      return info(CommandLine(argc, argv, {}, {}, {"--json"}));
    }
    if (verb == "reindex") {
      return reindex(CommandLine(argc, argv, {}, {}, {}));
    }
    if (verb == "check") {
      return check(CommandLine(argc, argv, {}, {}, {}));
    }
    if (verb == "cat") {
      return cat(CommandLine(argc, argv, {"--count"}, {"--topics"}, {"--full"}));
    }
    throw UsageError("unknown verb '" + verb + "'");
  } catch (const UsageError& e) {
    std::cerr << "apo bag: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const McapError& e) {
    std::cerr << "apo bag " << verb << ": " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "apo bag " << verb << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace apo::bag

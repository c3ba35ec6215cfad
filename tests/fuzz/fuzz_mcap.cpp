// The MCAP reader, as `apo bag info`, `cat`, `check` and `reindex` use it: the input is a file.
// It is written to a tmpfs file (the reader takes paths), then
//   info:    McapReader (summary read or rebuilt by a scan), format_info, info_json, and each
//            channel's QoS metadata as `apo bag play` reads it (replay_writer_qos);
//   cat:     every message in log-time order, decoded to JSON by its schema name (cdr_to_json)
//            and printed as `apo bag cat` prints it;
//   check:   check_file;
//   reindex: reindex in place; when it reports the file repaired, the file must open and read
//            without an error (a violation aborts: the fuzzer reports it).
// The reader may reject a file only with McapError; any other exception is a finding, and so is
// anything ASan or UBSan sees.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>

#include "apo/msg/json.hpp"
#include "apo/recorder/check.hpp"
#include "apo/recorder/info.hpp"
#include "apo/recorder/mcap.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/reindex.hpp"
#include "recorder/src/conversions.hpp"

namespace {

using namespace apo::recorder;
namespace fs = std::filesystem;

// One scratch file per process, removed at exit.
struct Scratch {
  fs::path path;
  Scratch() {
    const fs::path dir = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    path = dir / ("apo-fuzz-mcap-" + std::to_string(::getpid()) + ".mcap");
  }
  ~Scratch() {
    std::error_code ignored;
    fs::remove(path, ignored);
  }
};

const fs::path& scratch() {
  static const Scratch s;
  return s.path;
}

void write_file(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "fuzz_mcap: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// info and cat; returns the messages read.
std::uint64_t read_all(const fs::path& path) {
  const McapReader reader(path);
  (void)format_info(reader.summary());
  (void)apo::msg::to_text(info_json(reader.summary()));  // apo bag info --json
  for (const auto& [id, channel] : reader.summary().channels) {
    (void)replay_writer_qos(channel.metadata, nullptr);
  }
  for (const MetadataIndex& index : reader.summary().metadata_indexes) {
    (void)reader.read_metadata(index);
  }
  std::uint64_t messages = 0;
  // apo bag cat [--full]: one JSON line per message.
  reader.read_messages({}, [&](const MessageView& m) {
    ++messages;
    nlohmann::json line = {{"topic", m.channel.topic},
                           {"log_time_ns", m.header.log_time},
                           {"publish_time_ns", m.header.publish_time},
                           {"sequence", m.header.sequence}};
    const auto decoded = m.schema != nullptr ? cdr_to_json(m.schema->name, m.data) : std::nullopt;
    if (decoded) {
      line["message"] = apo::msg::abbreviate(*decoded, 32, 256);
      (void)apo::msg::to_text(*decoded);
    } else {
      line["message"] = nullptr;
      line["bytes"] = m.data.size();
    }
    (void)apo::msg::to_text(line);
    return true;
  });
  return messages;
}

void run(const fs::path& path) {
  try {
    (void)read_all(path);
  } catch (const McapError&) {
  }
  (void)check_file(path);
  ReindexReport report;
  try {
    report = reindex(path);
  } catch (const McapError&) {
    return;
  }
  if (report.repaired()) {
    try {
      (void)read_all(path);
    } catch (const McapError& e) {
      std::fprintf(stderr, "fuzz_mcap: reindex reported the file repaired, then: %s\n", e.what());
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path& path = scratch();
  write_file(path, data, size);
  try {
    run(path);
  } catch (const McapError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_mcap: %s escaped: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
  return 0;
}

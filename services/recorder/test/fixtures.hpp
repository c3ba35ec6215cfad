#pragma once

// Test files for the MCAP tests: a temporary directory, and recordings written with McapWriter
// whose contents the tests know.

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "apo/recorder/writer.hpp"
#include "temp_dir.hpp"

namespace apo::recorder::testing {

using apo::testing::TempDir;

struct TestMessage {
  std::string topic;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> data;
};

inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Three topics at different rates and sizes, log times interleaved (and, on /c, a little out of
// order, as receive times of different writers are), over `count` messages.
inline std::vector<TestMessage> sample_messages(int count, std::uint32_t seed = 7) {
  std::mt19937 rng(seed);
  std::vector<TestMessage> out;
  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  for (int i = 0; i < count; ++i) {
    TestMessage m;
    const int kind = i % 5;
    m.topic = kind < 3 ? "/a" : (kind == 3 ? "/b" : "/c");
    m.log_time = t0 + static_cast<std::uint64_t>(i) * 10'000'000ULL;
    if (m.topic == "/c") {
      m.log_time -= 15'000'000ULL;  // earlier than the message before it
    }
    m.publish_time = m.log_time - 1000;
    m.sequence = static_cast<std::uint32_t>(i);
    const std::size_t size = m.topic == "/b" ? 3000 + rng() % 2000 : 10 + rng() % 200;
    m.data.resize(size);
    // Compressible but not constant.
    for (std::size_t k = 0; k < size; ++k) {
      m.data[k] = static_cast<std::uint8_t>((k / 7 + i) % 251);
    }
    m.data[0] = 0x00;
    m.data[1] = 0x01;  // a CDR little-endian encapsulation, as on the wire
    out.push_back(std::move(m));
  }
  return out;
}

// Writes `messages` with one schema per topic; returns the channel id of each topic.
inline std::map<std::string, std::uint16_t> write_file(const std::filesystem::path& path,
                                                       const std::vector<TestMessage>& messages,
                                                       const WriterOptions& options = {}) {
  McapWriter w(path, options);
  std::map<std::string, std::uint16_t> channels;
  for (const TestMessage& m : messages) {
    if (!channels.contains(m.topic)) {
      const std::uint16_t schema =
          w.add_schema("test::" + m.topic.substr(1), "omgidl", "struct X { long x; };");
      channels[m.topic] =
          w.add_channel(schema, m.topic, "cdr", {{"qos_preset", "state"}, {"topic", m.topic}});
    }
    w.write({channels[m.topic], m.sequence, m.log_time, m.publish_time}, m.data);
  }
  w.close();
  return channels;
}

}  // namespace apo::recorder::testing

#include "apo/recorder/info.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <iomanip>
#include <map>
#include <sstream>

namespace apo::recorder {
namespace {

struct Totals {
  std::map<std::string, std::uint64_t> chunks_by_compression;
  std::uint64_t compressed = 0;
  std::uint64_t uncompressed = 0;
};

Totals totals(const FileSummary& s) {
  Totals t;
  for (const ChunkIndex& c : s.chunk_indexes) {
    ++t.chunks_by_compression[c.compression.empty() ? "none" : c.compression];
    t.compressed += c.compressed_size;
    t.uncompressed += c.uncompressed_size;
  }
  return t;
}

std::uint64_t count_of(const FileSummary& s, std::uint16_t id) {
  const auto it = s.statistics.channel_message_counts.find(id);
  return it == s.statistics.channel_message_counts.end() ? 0 : it->second;
}

double duration_s(const FileSummary& s) {
  return s.statistics.message_count == 0 ? 0.0
                                         : static_cast<double>(s.statistics.message_end_time -
                                                               s.statistics.message_start_time) *
                                               1e-9;
}

std::string qos_text(const StringMap& m) {
  const auto get = [&](const char* key) {
    const auto it = m.find(key);
    return it == m.end() ? std::string() : it->second;
  };
  if (get("reliability").empty()) {
    return "";
  }
  std::string text = get("qos_preset").empty() ? "" : get("qos_preset") + ": ";
  text += get("reliability") + ", " + get("durability") + ", depth " + get("history_depth");
  return text;
}

}  // namespace

std::string format_bytes(std::uint64_t bytes) {
  char text[32];
  if (bytes < 1024) {
    std::snprintf(text, sizeof(text), "%llu B", static_cast<unsigned long long>(bytes));
  } else if (bytes < (1 << 20)) {
    std::snprintf(text, sizeof(text), "%.1f KiB", static_cast<double>(bytes) / 1024.0);
  } else if (bytes < (std::uint64_t{1} << 30)) {
    std::snprintf(text, sizeof(text), "%.1f MiB", static_cast<double>(bytes) / (1 << 20));
  } else {
    std::snprintf(text, sizeof(text), "%.2f GiB",
                  static_cast<double>(bytes) / static_cast<double>(std::uint64_t{1} << 30));
  }
  return text;
}

std::string format_time(std::uint64_t ns) {
  const std::time_t seconds = static_cast<std::time_t>(ns / 1'000'000'000ULL);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char date[32];
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M:%S", &utc);
  char text[64];
  std::snprintf(text, sizeof(text), "%s.%03llu UTC", date,
                static_cast<unsigned long long>((ns / 1'000'000ULL) % 1000));
  return text;
}

std::string format_info(const FileSummary& s) {
  std::ostringstream out;
  const Totals t = totals(s);
  const auto row = [&](const char* key) -> std::ostream& {
    return out << std::left << std::setw(14) << key;
  };
  row("path:") << s.path << "\n";
  row("size:") << format_bytes(s.file_size) << "\n";
  row("library:") << s.header.library << "\n";
  if (!s.header.profile.empty()) {
    row("profile:") << s.header.profile << "\n";
  }
  row("messages:") << s.statistics.message_count << "\n";
  if (s.statistics.message_count > 0) {
    char duration[32];
    std::snprintf(duration, sizeof(duration), "%.3f s", duration_s(s));
    row("duration:") << duration << "\n";
    row("start:") << format_time(s.statistics.message_start_time) << " ("
                  << s.statistics.message_start_time << " ns)\n";
    row("end:") << format_time(s.statistics.message_end_time) << " ("
                << s.statistics.message_end_time << " ns)\n";
  }
  row("chunks:") << s.chunk_indexes.size();
  if (!t.chunks_by_compression.empty()) {
    out << " (";
    bool first = true;
    for (const auto& [name, n] : t.chunks_by_compression) {
      out << (first ? "" : ", ") << name << ": " << n;
      first = false;
    }
    out << ")";
  }
  out << "\n";
  if (t.uncompressed > 0) {
    char ratio[32];
    std::snprintf(ratio, sizeof(ratio), "%.1f%%",
                  100.0 * static_cast<double>(t.compressed) / static_cast<double>(t.uncompressed));
    row("compression:") << format_bytes(t.uncompressed) << " -> " << format_bytes(t.compressed)
                        << " (" << ratio << ")\n";
  }
  row("summary:") << (s.from_summary ? "read from the file" : "rebuilt by scanning the file")
                  << "\n";
  std::size_t topic_width = 6;
  std::size_t type_width = 5;
  for (const auto& [id, c] : s.channels) {
    topic_width = std::max(topic_width, c.topic.size());
    const Schema* schema = s.schema_of(c);
    type_width = std::max(type_width, schema != nullptr ? schema->name.size() : 1);
  }
  out << "topics:\n";
  for (const auto& [id, c] : s.channels) {
    const Schema* schema = s.schema_of(c);
    out << "  " << std::left << std::setw(static_cast<int>(topic_width) + 2) << c.topic
        << std::right << std::setw(8) << count_of(s, id) << " msgs  " << std::left
        << std::setw(static_cast<int>(type_width) + 2) << (schema != nullptr ? schema->name : "-")
        << c.message_encoding;
    if (const std::string qos = qos_text(c.metadata); !qos.empty()) {
      out << "  [" << qos << "]";
    }
    out << "\n";
  }
  for (const std::string& w : s.warnings) {
    out << "warning: " << w << "\n";
  }
  return out.str();
}

nlohmann::json info_json(const FileSummary& s) {
  const Totals t = totals(s);
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& [id, c] : s.channels) {
    const Schema* schema = s.schema_of(c);
    channels.push_back({{"id", id},
                        {"topic", c.topic},
                        {"type", schema != nullptr ? schema->name : ""},
                        {"schema_encoding", schema != nullptr ? schema->encoding : ""},
                        {"encoding", c.message_encoding},
                        {"messages", count_of(s, id)},
                        {"metadata", c.metadata}});
  }
  return {{"path", s.path},
          {"size_bytes", s.file_size},
          {"profile", s.header.profile},
          {"library", s.header.library},
          {"messages", s.statistics.message_count},
          {"chunks", s.chunk_indexes.size()},
          {"start_ns", s.statistics.message_start_time},
          {"end_ns", s.statistics.message_end_time},
          {"duration_s", duration_s(s)},
          {"compression", t.chunks_by_compression},
          {"compressed_bytes", t.compressed},
          {"uncompressed_bytes", t.uncompressed},
          {"from_summary", s.from_summary},
          {"truncated", s.truncated},
          {"warnings", s.warnings},
          {"channels", channels}};
}

}  // namespace apo::recorder

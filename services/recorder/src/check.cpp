#include "apo/recorder/check.hpp"

#include <algorithm>
#include <cstring>
#include <set>

#include "apo/recorder/crc32.hpp"
#include "bytes.hpp"
#include "input_file.hpp"
#include "records.hpp"
#include "scan.hpp"

namespace apo::recorder {
namespace {

std::string hex(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08X", v);
  return text;
}

class Checker {
 public:
  Checker(const InputFile& file, CheckReport& report) : file_(file), report_(report) {}

  void run() {
    DataScan scan;
    try {
      scan = scan_data_section(file_);
    } catch (const McapError& e) {
      problem(e.what());
      return;
    }
    for (const auto& p : scan.problems) {
      problem(p);
    }
    for (const auto& p : scan.index_problems) {
      problem(p);
    }
    report_.messages = scan.statistics.message_count;
    report_.chunks = scan.chunks.size();
    for (const ScannedChunk& c : scan.chunks) {
      if (!c.corrupt && !c.indexes_complete()) {
        problem("the chunk at offset " + std::to_string(c.index.chunk_start_offset) + " has " +
                std::to_string(c.indexes_found.size()) + " correct message indexes for " +
                std::to_string(c.expected_indexes.size()) + " channels");
      }
    }
    if (!scan.found_data_end) {
      problem(scan.stop_reason.value_or("no Data End record"));
      return;
    }
    if (scan.stored_data_crc != 0 && scan.stored_data_crc != scan.crc_to_good_end) {
      problem("Data End at offset " + std::to_string(scan.data_end_offset) + ": data section CRC " +
              hex(scan.stored_data_crc) + " but the data's CRC-32 is " + hex(scan.crc_to_good_end));
    }
    check_summary(scan);
  }

 private:
  void problem(std::string text) { report_.problems.push_back(std::move(text)); }

  void check_summary(const DataScan& scan) {
    const std::uint64_t size = file_.size();
    const std::uint64_t data_end = scan.data_end_offset + kRecordPrefixSize + 4;
    if (size < data_end + kFooterAndMagicSize) {
      problem("the file ends " + std::to_string(size - data_end) +
              " bytes after Data End: no room for the footer and magic");
      return;
    }
    const std::uint64_t footer_offset = size - kFooterAndMagicSize;
    const auto tail = file_.read(footer_offset, kFooterAndMagicSize);
    if (std::memcmp(tail.data() + kFooterAndMagicSize - 8, kMagic.data(), 8) != 0) {
      problem("the file does not end with the MCAP magic");
    }
    if (tail[0] != static_cast<std::uint8_t>(Opcode::kFooter) ||
        load_le(tail.data() + 1, 8) != kFooterContentSize) {
      problem("no Footer record (opcode 0x02, length 20) before the trailing magic");
      return;
    }
    ByteReader fr(std::span<const std::uint8_t>(tail).subspan(kRecordPrefixSize, 20), footer_offset,
                  "Footer");
    const Footer footer = records::read_footer(fr);
    if (footer.summary_start == 0) {
      if (data_end != footer_offset) {
        problem("no summary, but " + std::to_string(footer_offset - data_end) +
                " bytes lie between Data End and the footer");
      }
      return;
    }
    if (footer.summary_start != data_end) {
      problem("the footer's summary_start " + std::to_string(footer.summary_start) +
              " is not the end of Data End (" + std::to_string(data_end) + ")");
      return;
    }
    const std::uint64_t offsets_start =
        footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_offset;
    if (offsets_start < footer.summary_start || offsets_start > footer_offset) {
      problem("the footer's summary_offset_start " + std::to_string(footer.summary_offset_start) +
              " lies outside the summary");
      return;
    }
    const auto summary = file_.read(footer.summary_start, footer_offset - footer.summary_start);
    if (footer.summary_crc != 0) {
      const std::uint32_t crc =
          crc32(std::span<const std::uint8_t>(tail).first(kRecordPrefixSize + 16), crc32(summary));
      if (crc != footer.summary_crc) {
        problem("summary CRC " + hex(footer.summary_crc) + " but the summary's CRC-32 is " +
                hex(crc));
      }
    }

    // The summary's records, grouped by opcode.
    struct Group {
      std::uint8_t opcode;
      std::uint64_t start;
      std::uint64_t length;
    };
    std::vector<Group> groups;
    std::set<std::uint8_t> closed;
    std::map<std::uint16_t, Schema> schemas;
    std::map<std::uint16_t, Channel> channels;
    std::vector<ChunkIndex> chunk_indexes;
    std::vector<SummaryOffset> offsets;
    int statistics_count = 0;
    Statistics statistics;
    std::uint64_t at = 0;
    const std::uint64_t end = footer_offset - footer.summary_start;
    while (at < end) {
      const std::uint64_t offset = footer.summary_start + at;
      if (end - at < kRecordPrefixSize) {
        problem("summary record prefix cut off at offset " + std::to_string(offset));
        return;
      }
      const std::uint8_t opcode = summary[at];
      const std::uint64_t length = load_le(summary.data() + at + 1, 8);
      if (length > end - at - kRecordPrefixSize) {
        problem(opcode_name(opcode) + " record at offset " + std::to_string(offset) +
                " runs into the footer");
        return;
      }
      const bool in_offsets = offset >= offsets_start;
      const auto op = static_cast<Opcode>(opcode);
      if (in_offsets != (op == Opcode::kSummaryOffset)) {
        problem(opcode_name(opcode) + " record at offset " + std::to_string(offset) +
                (in_offsets ? " in the summary offset section" : " before the summary offsets"));
      }
      if (!in_offsets) {
        if (groups.empty() || groups.back().opcode != opcode) {
          if (closed.contains(opcode)) {
            problem("summary records are not grouped by opcode: a second group of " +
                    opcode_name(opcode) + " at offset " + std::to_string(offset));
          }
          if (!groups.empty()) {
            closed.insert(groups.back().opcode);
          }
          groups.push_back({opcode, offset, 0});
        }
        groups.back().length += kRecordPrefixSize + length;
      }
      ByteReader r(std::span<const std::uint8_t>(summary).subspan(at + kRecordPrefixSize, length),
                   offset, opcode_name(opcode) + " record");
      try {
        switch (op) {
          case Opcode::kSchema: {
            const Schema s = records::read_schema(r);
            schemas[s.id] = s;
            break;
          }
          case Opcode::kChannel: {
            const Channel c = records::read_channel(r);
            channels[c.id] = c;
            break;
          }
          case Opcode::kChunkIndex:
            chunk_indexes.push_back(records::read_chunk_index(r));
            break;
          case Opcode::kStatistics:
            statistics = records::read_statistics(r);
            ++statistics_count;
            break;
          case Opcode::kSummaryOffset:
            offsets.push_back(records::read_summary_offset(r));
            break;
          case Opcode::kAttachmentIndex:
          case Opcode::kMetadataIndex:
            break;
          default:
            problem(opcode_name(opcode) + " record at offset " + std::to_string(offset) +
                    " does not belong in the summary");
        }
      } catch (const McapError& e) {
        problem(e.what());
      }
      at += kRecordPrefixSize + length;
    }

    // Against the data section.
    for (const auto& [id, c] : scan.channels) {
      const auto it = channels.find(id);
      if (it == channels.end()) {
        problem("the summary lacks channel " + std::to_string(id) + " (" + c.topic + ")");
      } else if (!(it->second == c)) {
        problem("the summary's channel " + std::to_string(id) + " differs from the data's");
      }
    }
    for (const auto& [id, s] : scan.schemas) {
      const auto it = schemas.find(id);
      if (it == schemas.end()) {
        problem("the summary lacks schema " + std::to_string(id) + " (" + s.name + ")");
      } else if (!(it->second == s)) {
        problem("the summary's schema " + std::to_string(id) + " differs from the data's");
      }
    }
    std::vector<ChunkIndex> expected;
    for (const ScannedChunk& c : scan.chunks) {
      if (!c.corrupt) {
        expected.push_back(c.index);
      }
    }
    if (chunk_indexes.size() != expected.size()) {
      problem("the summary has " + std::to_string(chunk_indexes.size()) + " chunk indexes for " +
              std::to_string(expected.size()) + " chunks");
    } else {
      for (std::size_t i = 0; i < expected.size(); ++i) {
        if (!(chunk_indexes[i] == expected[i])) {
          problem("chunk index " + std::to_string(i) + " does not describe the chunk at offset " +
                  std::to_string(expected[i].chunk_start_offset));
        }
      }
    }
    if (statistics_count != 1) {
      problem("the summary has " + std::to_string(statistics_count) +
              " Statistics records (one expected)");
    } else if (!(statistics == scan.statistics)) {
      problem("the Statistics record disagrees with the data (" +
              std::to_string(statistics.message_count) + " messages, " +
              std::to_string(statistics.chunk_count) + " chunks stated; " +
              std::to_string(scan.statistics.message_count) + " messages, " +
              std::to_string(scan.statistics.chunk_count) + " chunks found)");
    }
    std::sort(offsets.begin(), offsets.end(),
              [](const auto& a, const auto& b) { return a.group_start < b.group_start; });
    if (offsets.size() != groups.size()) {
      problem(std::to_string(offsets.size()) + " summary offsets for " +
              std::to_string(groups.size()) + " summary groups");
    } else {
      for (std::size_t i = 0; i < groups.size(); ++i) {
        const SummaryOffset want{groups[i].opcode, groups[i].start, groups[i].length};
        if (!(offsets[i] == want)) {
          problem("summary offset " + std::to_string(i) + " does not describe the " +
                  opcode_name(groups[i].opcode) + " group at offset " +
                  std::to_string(groups[i].start));
        }
      }
    }
  }

  const InputFile& file_;
  CheckReport& report_;
};

}  // namespace

CheckReport check_file(const std::filesystem::path& path) {
  InputFile file(path);
  CheckReport report;
  Checker(file, report).run();
  return report;
}

}  // namespace apo::recorder

#include "apo/recorder/reindex.hpp"

#include "apo/recorder/check.hpp"
#include "apo/recorder/crc32.hpp"
#include "bytes.hpp"
#include "input_file.hpp"
#include "records.hpp"
#include "scan.hpp"
#include "summary.hpp"

namespace apo::recorder {

ReindexReport reindex(const std::filesystem::path& path) {
  InputFile file(path, /*writable=*/true);
  DataScan scan = scan_data_section(file);
  ReindexReport report;
  report.old_size = file.size();
  report.was_truncated = !scan.found_data_end;
  report.problems = scan.problems;
  report.problems.insert(report.problems.end(), scan.index_problems.begin(),
                         scan.index_problems.end());

  // The data section keeps every complete record; what follows is rewritten.
  const std::uint64_t cut = scan.good_end;
  std::vector<std::uint8_t> tail;
  ByteWriter w(tail);
  std::vector<ChunkIndex> chunk_indexes;
  for (std::size_t i = 0; i < scan.chunks.size(); ++i) {
    ScannedChunk& c = scan.chunks[i];
    if (c.corrupt) {
      continue;
    }
    const bool last = i + 1 == scan.chunks.size();
    const bool indexes_reach_cut =
        c.index.chunk_start_offset + c.index.chunk_length + c.index.message_index_length == cut;
    if (!c.indexes_complete()) {
      if (last && indexes_reach_cut) {
        // The crash cut the chunk's message indexes: the missing ones are appended after those
        // that made it, so they stay one contiguous run.
        for (const auto& [channel_id, entries] : c.expected_indexes) {
          if (c.indexes_found.contains(channel_id)) {
            continue;
          }
          const std::uint64_t offset = cut + tail.size();
          records::write(w, MessageIndex{channel_id, entries});
          c.index.message_index_offsets[channel_id] = offset;
        }
        c.index.message_index_length =
            cut + tail.size() - (c.index.chunk_start_offset + c.index.chunk_length);
      } else {
        // Indexes elsewhere are wrong or missing: the chunk is indexed without them (readers
        // then read it whole).
        c.index.message_index_offsets.clear();
      }
    }
    chunk_indexes.push_back(c.index);
  }

  const std::uint32_t data_crc = crc32(tail, scan.crc_to_good_end);
  records::write_data_end(w, data_crc);
  append_summary(tail, cut,
                 {scan.schemas, scan.channels, scan.statistics, chunk_indexes,
                  scan.attachment_indexes, scan.metadata_indexes});
  file.replace_tail(cut, tail);

  report.new_size = file.size();
  report.bytes_dropped = report.old_size - cut;
  report.chunks = chunk_indexes.size();
  report.messages = scan.statistics.message_count;
  report.remaining = check_file(path).problems;
  return report;
}

}  // namespace apo::recorder

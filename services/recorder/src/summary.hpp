#pragma once

// The summary section as the writer and reindex produce it: Schemas, Channels, Statistics,
// Chunk Indexes, Attachment Indexes, Metadata Indexes (grouped by opcode), one Summary Offset per
// group, the Footer with the summary CRC, and the trailing magic.

#include <cstdint>
#include <map>
#include <vector>

#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

struct SummaryContent {
  const std::map<std::uint16_t, Schema>& schemas;
  const std::map<std::uint16_t, Channel>& channels;
  const Statistics& statistics;
  const std::vector<ChunkIndex>& chunk_indexes;
  const std::vector<AttachmentIndex>& attachment_indexes;
  const std::vector<MetadataIndex>& metadata_indexes;
};

// Appends the summary, the summary offsets, the footer and the magic to `out`, whose first byte
// is at file offset `base` (so the summary starts at base + out.size()).
void append_summary(std::vector<std::uint8_t>& out, std::uint64_t base,
                    const SummaryContent& content);

}  // namespace apo::recorder

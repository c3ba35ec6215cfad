#include "summary.hpp"

#include "apo/recorder/crc32.hpp"
#include "bytes.hpp"
#include "records.hpp"

namespace apo::recorder {

void append_summary(std::vector<std::uint8_t>& out, std::uint64_t base,
                    const SummaryContent& content) {
  ByteWriter w(out);
  const std::size_t summary_begin = out.size();
  std::vector<SummaryOffset> groups;
  const auto group = [&](Opcode op, auto&& write_group) {
    const std::size_t start = out.size();
    write_group();
    if (out.size() > start) {
      groups.push_back({static_cast<std::uint8_t>(op), base + start, out.size() - start});
    }
  };
  group(Opcode::kSchema, [&] {
    for (const auto& [id, s] : content.schemas) {
      records::write(w, s);
    }
  });
  group(Opcode::kChannel, [&] {
    for (const auto& [id, c] : content.channels) {
      records::write(w, c);
    }
  });
  group(Opcode::kStatistics, [&] { records::write(w, content.statistics); });
  group(Opcode::kChunkIndex, [&] {
    for (const auto& c : content.chunk_indexes) {
      records::write(w, c);
    }
  });
  group(Opcode::kAttachmentIndex, [&] {
    for (const auto& a : content.attachment_indexes) {
      const auto at = w.begin_record(Opcode::kAttachmentIndex);
      w.u64(a.offset);
      w.u64(a.length);
      w.u64(a.log_time);
      w.u64(a.create_time);
      w.u64(a.data_size);
      w.string(a.name);
      w.string(a.media_type);
      w.end_record(at);
    }
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const auto& m : content.metadata_indexes) {
      records::write(w, m);
    }
  });
  const std::uint64_t summary_offset_start = base + out.size();
  for (const auto& g : groups) {
    records::write(w, g);
  }
  // The footer's CRC covers the summary up to and including the footer's summary_offset_start.
  const std::size_t footer_at = out.size();
  records::write(w, Footer{base + summary_begin, summary_offset_start, 0});
  const std::size_t crc_end = footer_at + kRecordPrefixSize + 16;
  const std::uint32_t summary_crc =
      crc32(std::span<const std::uint8_t>(out).subspan(summary_begin, crc_end - summary_begin));
  for (int i = 0; i < 4; ++i) {
    out[crc_end + i] = static_cast<std::uint8_t>(summary_crc >> (8 * i));
  }
  w.bytes(kMagic);
}

}  // namespace apo::recorder

#pragma once

#include <span>
#include <string>

#include "bytes.hpp"

namespace apo::recorder {

template <class F>
void for_each_chunk_record(std::span<const std::uint8_t> records, std::uint64_t chunk_offset,
                           F&& f) {
  std::uint64_t at = 0;
  while (at < records.size()) {
    if (records.size() - at < kRecordPrefixSize) {
      throw McapError("chunk at offset " + std::to_string(chunk_offset) +
                      ": record prefix cut off at byte " + std::to_string(at) + " of its records");
    }
    const std::uint8_t opcode = records[at];
    const std::uint64_t length = load_le(records.data() + at + 1, 8);
    if (length > records.size() - at - kRecordPrefixSize) {
      throw McapError("chunk at offset " + std::to_string(chunk_offset) + ": " +
                      opcode_name(opcode) + " record at byte " + std::to_string(at) +
                      " of its records declares " + std::to_string(length) +
                      " bytes, more than the chunk holds");
    }
    f(opcode, at, records.subspan(at + kRecordPrefixSize, length));
    at += kRecordPrefixSize + length;
  }
}

}  // namespace apo::recorder

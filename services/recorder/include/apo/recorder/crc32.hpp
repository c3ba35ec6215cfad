#pragma once

/// CRC-32 as MCAP uses it (IEEE 802.3, reflected polynomial 0xEDB88320, initial value and final
/// xor 0xFFFFFFFF): the checksum of chunks, the data section and the summary.

#include <cstdint>
#include <span>

namespace apo::recorder {

/// Extends `crc` (the CRC of the bytes before, 0 for none) over `bytes`.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

/// Incremental CRC-32 of a byte stream.
class Crc32 {
 public:
  void update(std::span<const std::uint8_t> bytes) { value_ = crc32(bytes, value_); }
  std::uint32_t value() const { return value_; }

 private:
  std::uint32_t value_ = 0;
};

}  // namespace apo::recorder

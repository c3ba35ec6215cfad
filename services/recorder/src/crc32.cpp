#include "apo/recorder/crc32.hpp"

#include <zlib.h>

namespace apo::recorder {

// zlib's crc32 is exactly MCAP's CRC-32 (and fast: braided, several bytes per step).
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  if (bytes.empty()) {
    return crc;
  }
  return static_cast<std::uint32_t>(::crc32_z(crc, bytes.data(), bytes.size()));
}

}  // namespace apo::recorder

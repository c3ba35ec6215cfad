#pragma once

/// Fingerprints of samples for the stages that drop duplicates (a sample re-sent by a restarted
/// stage, or the same content under another header) and for their publication ledgers
/// (apo/common/publication_ledger.hpp). 64 bits of FNV-1a per sample instead of the sample's
/// text: a stage remembers thousands of segments.

#include <cstdint>
#include <string_view>

#include "apo/common/state_file.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/types.hpp"

namespace apo::dds {

/// The fingerprint of a sample's content without its header: stamps and sequence numbers differ
/// between duplicates.
template <class T>
std::uint64_t content_fingerprint(T sample) {
  sample.header(msg::Header());
  return fnv1a64(msg::to_json(sample).dump());
}

/// `value` folded into fingerprint `h` (order matters).
inline std::uint64_t combine_fingerprints(std::uint64_t h, std::uint64_t value) {
  return fnv1a64(std::string_view(reinterpret_cast<const char*>(&value), sizeof value), h);
}

}  // namespace apo::dds

#include "apo/common/publication_ledger.hpp"

#include <stdexcept>

namespace apo {

bool PublicationLedger::published(std::uint64_t segment, std::uint64_t output) const {
  const auto it = entries_.find(segment);
  return it != entries_.end() && it->second.output == output;
}

bool PublicationLedger::done_from(std::uint64_t segment, std::uint64_t input) const {
  const auto it = entries_.find(segment);
  return it != entries_.end() && it->second.input == input;
}

void PublicationLedger::record(std::uint64_t segment, std::uint64_t input, std::uint64_t output) {
  entries_[segment] = {input, output};
  while (entries_.size() > max_segments_) {
    entries_.erase(entries_.begin());
  }
}

nlohmann::json PublicationLedger::to_json() const {
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& [segment, e] : entries_) {
    segments.push_back({segment, e.input, e.output});
  }
  return {{"format", "apo-ledger/1"}, {"segments", segments}};
}

PublicationLedger PublicationLedger::from_json(const nlohmann::json& j, std::size_t max_segments) {
  if (!j.is_object() || !j.contains("format") || j["format"] != "apo-ledger/1") {
    throw std::runtime_error("not a publication ledger (format apo-ledger/1)");
  }
  if (!j.contains("segments") || !j["segments"].is_array()) {
    throw std::runtime_error("ledger: 'segments' must be an array");
  }
  PublicationLedger ledger(max_segments);
  for (std::size_t i = 0; i < j["segments"].size(); ++i) {
    const nlohmann::json& s = j["segments"][i];
    if (!s.is_array() || s.size() != 3 || !s[0].is_number_unsigned() ||
        !s[1].is_number_unsigned() || !s[2].is_number_unsigned()) {
      throw std::runtime_error("ledger: segments[" + std::to_string(i) +
                               "] must be [segment, input, output] of unsigned integers");
    }
    ledger.record(s[0].get<std::uint64_t>(), s[1].get<std::uint64_t>(), s[2].get<std::uint64_t>());
  }
  return ledger;
}

PersistentLedger::PersistentLedger(std::optional<std::filesystem::path> directory,
                                   const std::string& name) {
  if (!directory) {
    return;
  }
  file_.emplace(*directory / (name + ".state"));
  LoadedState loaded = file_->load();
  load_error_ = loaded.error;
  if (loaded.data) {
    try {
      ledger_ = PublicationLedger::from_json(loaded.data->state);
    } catch (const std::exception& e) {
      load_error_ = "state file " + file_->path().string() + " ignored: " + e.what();
    }
  }
}

void PersistentLedger::record(std::uint64_t segment, std::uint64_t input, std::uint64_t output) {
  ledger_.record(segment, input, output);
  if (file_) {
    file_->save(ledger_.to_json());
  }
}

}  // namespace apo

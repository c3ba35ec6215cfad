#pragma once

/// JSON form of every APO message, for `apo topic echo/pub`, recordings, tests and documents.
///
/// Fields keep their IDL names; enums are their names from enums.hpp ("E", "S-to-A");
/// sequence<octet> is a base64 string; NaN (no return in a range image) is null. Decoding accepts
/// any subset of the fields (the rest keep their defaults) and rejects unknown keys, wrong types
/// and unknown enum names with a JsonError naming the path, e.g. `objects[1].X_WO.position.x`.

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/msg/fields.hpp"

namespace apo::msg {

class JsonError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The JSON object of a message (or a nested struct).
template <Struct T>
nlohmann::json to_json(const T& m);

/// The message described by j; throws JsonError.
template <Struct T>
T from_json(const nlohmann::json& j);

/// A copy of j where every array longer than max_elements and every string longer than
/// max_string_chars is replaced by a short description ("<307200 elements>"), for terminals.
nlohmann::json abbreviate(const nlohmann::json& j, std::size_t max_elements,
                          std::size_t max_string_chars);

/// The text of j, as the CLI prints it. A string field is any bytes on the wire or in a file, so
/// invalid UTF-8 is replaced by U+FFFD instead of throwing (nlohmann's dump() would).
std::string to_text(const nlohmann::json& j, int indent = -1);

std::string base64_encode(std::span<const std::uint8_t> bytes);
/// Throws JsonError on characters outside the base64 alphabet or a bad length.
std::vector<std::uint8_t> base64_decode(std::string_view text);

}  // namespace apo::msg

#include "apo/msg/json.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include "apo/msg/enums.hpp"

namespace apo::msg {
namespace {

using nlohmann::json;

template <class T>
struct IsVector : std::false_type {};
template <class T, class A>
struct IsVector<std::vector<T, A>> : std::true_type {};

const char* json_type_name(const json& j) { return j.type_name(); }

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw JsonError(path.empty() ? what : path + ": " + what);
}

template <class T>
json encode(const T& v) {
  if constexpr (Struct<T>) {
    json j = json::object();
    for_each_field(v, [&j](const char* key, const auto& member) { j[key] = encode(member); });
    return j;
  } else if constexpr (NamedEnum<T>) {
    const std::string_view name = to_string(v);
    if (name.empty()) {
      return static_cast<std::uint32_t>(v);  // out of range: show the raw value
    }
    return std::string(name);
  } else if constexpr (std::is_same_v<T, std::vector<std::uint8_t>>) {
    return base64_encode(v);
  } else if constexpr (IsVector<T>::value) {
    json j = json::array();
    for (const auto& e : v) {
      j.push_back(encode(e));
    }
    return j;
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v)) {
      return nullptr;  // JSON has no NaN or infinity
    }
    return v;
  } else {
    return v;  // integers, bool, std::string
  }
}

template <class T>
void decode(const json& j, T& out, const std::string& path) {
  if constexpr (Struct<T>) {
    if (!j.is_object()) {
      fail(path, std::string("expected object, got ") + json_type_name(j));
    }
    std::size_t matched = 0;
    for_each_field(out, [&](const char* key, auto& member) {
      const auto it = j.find(key);
      if (it != j.end()) {
        ++matched;
        decode(*it, member, path.empty() ? key : path + "." + key);
      }
    });
    if (matched != j.size()) {
      for (const auto& item : j.items()) {
        const std::string& key = item.key();  // a plain name: lambdas may capture it (clang 14)
        bool known = false;
        for_each_field(out, [&](const char* k, auto&) { known = known || key == k; });
        if (!known) {
          fail(path.empty() ? key : path + "." + key, "unknown key");
        }
      }
    }
  } else if constexpr (NamedEnum<T>) {
    if (!j.is_string()) {
      fail(path, std::string("expected enum name string, got ") + json_type_name(j));
    }
    const auto value = enum_from_string<T>(j.get<std::string>());
    if (!value) {
      std::string names;
      for (const auto n : EnumNames<T>::kNames) {
        names += names.empty() ? "" : ", ";
        names += n;
      }
      fail(path, "unknown value '" + j.get<std::string>() + "' (one of: " + names + ")");
    }
    out = *value;
  } else if constexpr (std::is_same_v<T, std::vector<std::uint8_t>>) {
    if (!j.is_string()) {
      fail(path, std::string("expected base64 string, got ") + json_type_name(j));
    }
    try {
      out = base64_decode(j.get<std::string>());
    } catch (const JsonError& e) {
      fail(path, e.what());
    }
  } else if constexpr (IsVector<T>::value) {
    if (!j.is_array()) {
      fail(path, std::string("expected array, got ") + json_type_name(j));
    }
    out.clear();
    out.resize(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      // std::vector<bool> has no element references; no IDL field uses sequence<boolean>.
      decode(j[i], out[i], path + "[" + std::to_string(i) + "]");
    }
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!j.is_boolean()) {
      fail(path, std::string("expected boolean, got ") + json_type_name(j));
    }
    out = j.get<bool>();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!j.is_string()) {
      fail(path, std::string("expected string, got ") + json_type_name(j));
    }
    out = j.get<std::string>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (j.is_null()) {
      out = std::numeric_limits<T>::quiet_NaN();
    } else if (j.is_number()) {
      out = j.get<T>();
    } else {
      fail(path, std::string("expected number, got ") + json_type_name(j));
    }
  } else {
    static_assert(std::is_integral_v<T>);
    if (!j.is_number_integer()) {
      fail(path, std::string("expected integer, got ") + json_type_name(j));
    }
    if constexpr (std::is_unsigned_v<T>) {
      if (j.is_number_unsigned() || j.get<std::int64_t>() >= 0) {
        const auto v = j.get<std::uint64_t>();
        if (v > std::numeric_limits<T>::max()) {
          fail(path, "integer out of range: " + std::to_string(v));
        }
        out = static_cast<T>(v);
        return;
      }
      fail(path, "expected a non-negative integer, got " + j.dump());
    } else {
      if (j.is_number_unsigned() &&
          j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
        fail(path, "integer out of range: " + j.dump());
      }
      const auto v = j.get<std::int64_t>();
      if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
        fail(path, "integer out of range: " + std::to_string(v));
      }
      out = static_cast<T>(v);
    }
  }
}

constexpr std::string_view kBase64 =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

}  // namespace

template <Struct T>
nlohmann::json to_json(const T& m) {
  return encode(m);
}

template <Struct T>
T from_json(const nlohmann::json& j) {
  T m;
  decode(j, m, "");
  return m;
}

std::string to_text(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

nlohmann::json abbreviate(const nlohmann::json& j, std::size_t max_elements,
                          std::size_t max_string_chars) {
  if (j.is_array()) {
    if (j.size() > max_elements) {
      return "<" + std::to_string(j.size()) + " elements>";
    }
    json out = json::array();
    for (const auto& e : j) {
      out.push_back(abbreviate(e, max_elements, max_string_chars));
    }
    return out;
  }
  if (j.is_object()) {
    json out = json::object();
    for (const auto& [key, value] : j.items()) {
      out[key] = abbreviate(value, max_elements, max_string_chars);
    }
    return out;
  }
  if (j.is_string() && j.get_ref<const std::string&>().size() > max_string_chars) {
    return "<" + std::to_string(j.get_ref<const std::string&>().size()) + " chars>";
  }
  return j;
}

std::string base64_encode(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += kBase64[(v >> 6) & 63];
    out += kBase64[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    const std::uint32_t v = (bytes[i] << 16) | (rest == 2 ? bytes[i + 1] << 8 : 0);
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += rest == 2 ? kBase64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::vector<std::uint8_t> base64_decode(std::string_view text) {
  if (text.size() % 4 != 0) {
    throw JsonError("base64 length " + std::to_string(text.size()) + " is not a multiple of 4");
  }
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    std::uint32_t v = 0;
    int padding = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const char c = text[i + k];
      std::uint32_t sextet = 0;
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        ++padding;
      } else {
        const auto pos = kBase64.find(c);
        if (pos == std::string_view::npos || padding > 0) {
          throw JsonError("invalid base64 character at offset " + std::to_string(i + k));
        }
        sextet = static_cast<std::uint32_t>(pos);
      }
      v = (v << 6) | sextet;
    }
    out.push_back(static_cast<std::uint8_t>(v >> 16));
    if (padding < 2) {
      out.push_back(static_cast<std::uint8_t>(v >> 8));
    }
    if (padding < 1) {
      out.push_back(static_cast<std::uint8_t>(v));
    }
  }
  return out;
}

// The types the codecs are instantiated for: every message and the structs tests build alone.
#define APO_MSG_JSON_INSTANTIATE(T)               \
  template nlohmann::json to_json<T>(const T& m); \
  template T from_json<T>(const nlohmann::json& j);

APO_MSG_JSON_INSTANTIATE(Header)
APO_MSG_JSON_INSTANTIATE(Pose)
APO_MSG_JSON_INSTANTIATE(Image)
APO_MSG_JSON_INSTANTIATE(RangeImage)
APO_MSG_JSON_INSTANTIATE(CaptureRequest)
APO_MSG_JSON_INSTANTIATE(SegmentEvent)
APO_MSG_JSON_INSTANTIATE(ObjectInstance)
APO_MSG_JSON_INSTANTIATE(WorldModel)
APO_MSG_JSON_INSTANTIATE(ContactPair)
APO_MSG_JSON_INSTANTIATE(RelationState)
APO_MSG_JSON_INSTANTIATE(FaceContact)
APO_MSG_JSON_INSTANTIATE(CorrectedObject)
APO_MSG_JSON_INSTANTIATE(ContactRepair)
APO_MSG_JSON_INSTANTIATE(RelationTransition)
APO_MSG_JSON_INSTANTIATE(Grasp)
APO_MSG_JSON_INSTANTIATE(PlanStep)
APO_MSG_JSON_INSTANTIATE(TaskPlan)
APO_MSG_JSON_INSTANTIATE(StepResult)
APO_MSG_JSON_INSTANTIATE(ExecutionResult)
APO_MSG_JSON_INSTANTIATE(ServiceStatus)
#undef APO_MSG_JSON_INSTANTIATE

}  // namespace apo::msg

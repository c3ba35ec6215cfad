#include "apo/common/params.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

namespace apo {

struct ParamReader::Document {
  nlohmann::json json;
  std::string source;
};

struct ParamReader::Node {
  std::shared_ptr<const Document> document;
  const nlohmann::json* value = nullptr;  // an object inside document->json
  std::string prefix;
  std::vector<std::string> accepted;  // in the order asked
  std::vector<std::shared_ptr<Node>> children;
};

namespace {

using Json = nlohmann::json;

[[noreturn]] void throw_at(const std::string& source, const std::string& path,
                           std::string_view what) {
  throw ParamError(source + ": key \"" + path + "\": " + std::string(what));
}

// "string", "number 2.5", "array of 2 elements": what a value is, for messages.
std::string describe(const Json& j) {
  if (j.is_number()) {
    return "number " + j.dump();
  }
  if (j.is_array()) {
    return "array of " + std::to_string(j.size()) + " elements";
  }
  return j.type_name();
}

// Element context for converters: where a value sits, to build error messages.
struct Where {
  const std::string& source;
  std::string path;

  [[noreturn]] void fail(std::string_view what) const { throw_at(source, path, what); }
  Where at(std::size_t index) const { return {source, path + "[" + std::to_string(index) + "]"}; }
};

double to_double(const Json& j, const Where& where) {
  if (!j.is_number()) {
    where.fail("expected number, got " + std::string(j.type_name()));
  }
  const double value = j.get<double>();
  if (!std::isfinite(value)) {
    where.fail("expected a finite number, got " + j.dump());
  }
  return value;
}

template <typename Int>
Int to_integer(const Json& j, const Where& where) {
  constexpr auto kMin = std::numeric_limits<Int>::min();
  constexpr auto kMax = std::numeric_limits<Int>::max();
  const std::string range =
      " out of range [" + std::to_string(kMin) + ", " + std::to_string(kMax) + "]";
  if (j.is_number_unsigned()) {
    const auto value = j.get<std::uint64_t>();
    if (value > static_cast<std::uint64_t>(kMax)) {
      where.fail("integer " + j.dump() + range);
    }
    return static_cast<Int>(value);
  }
  if (j.is_number_integer()) {
    const auto value = j.get<std::int64_t>();
    // Int is int or uint64_t: compare in the signed domain only where it is meaningful.
    if (value < 0 && kMin == 0) {
      where.fail("integer " + j.dump() + range);
    }
    if constexpr (std::numeric_limits<Int>::is_signed) {
      if (value < static_cast<std::int64_t>(kMin) || value > static_cast<std::int64_t>(kMax)) {
        where.fail("integer " + j.dump() + range);
      }
    }
    return static_cast<Int>(value);
  }
  if (j.is_number_float()) {
    const double value = j.get<double>();
    if (!std::isfinite(value) || value != std::floor(value)) {
      where.fail("expected integer, got number " + j.dump());
    }
    // 2^63 and 2^64 are exact doubles; compare against them rather than kMax.
    const double upper = std::ldexp(1.0, std::numeric_limits<Int>::digits);
    if (value < static_cast<double>(kMin) || value >= upper) {
      where.fail("integer " + j.dump() + range);
    }
    return static_cast<Int>(value);
  }
  where.fail("expected integer, got " + std::string(j.type_name()));
}

void convert(const Json& j, const Where& where, bool& value) {
  if (!j.is_boolean()) {
    where.fail("expected boolean, got " + std::string(j.type_name()));
  }
  value = j.get<bool>();
}

void convert(const Json& j, const Where& where, int& value) { value = to_integer<int>(j, where); }

void convert(const Json& j, const Where& where, std::uint64_t& value) {
  value = to_integer<std::uint64_t>(j, where);
}

void convert(const Json& j, const Where& where, double& value) { value = to_double(j, where); }

void convert(const Json& j, const Where& where, float& value) {
  const double v = to_double(j, where);
  if (std::abs(v) > static_cast<double>(std::numeric_limits<float>::max())) {
    where.fail("number " + j.dump() + " out of range for float");
  }
  value = static_cast<float>(v);
}

void convert(const Json& j, const Where& where, std::string& value) {
  if (!j.is_string()) {
    where.fail("expected string, got " + std::string(j.type_name()));
  }
  value = j.get<std::string>();
}

template <typename T>
void convert_array(const Json& j, const Where& where, std::vector<T>& value,
                   std::string_view element) {
  if (!j.is_array()) {
    where.fail("expected array of " + std::string(element) + ", got " + std::string(j.type_name()));
  }
  std::vector<T> result(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    convert(j[i], where.at(i), result[i]);
  }
  value = std::move(result);
}

void convert(const Json& j, const Where& where, std::vector<double>& value) {
  convert_array(j, where, value, "numbers");
}

void convert(const Json& j, const Where& where, std::vector<int>& value) {
  convert_array(j, where, value, "integers");
}

void convert(const Json& j, const Where& where, std::vector<std::string>& value) {
  convert_array(j, where, value, "strings");
}

void convert(const Json& j, const Where& where, Eigen::Vector3d& value) {
  if (!j.is_array() || j.size() != 3) {
    where.fail("expected array of 3 numbers, got " + describe(j));
  }
  Eigen::Vector3d result;
  for (int i = 0; i < 3; ++i) {
    result[i] = to_double(j[i], where.at(i));
  }
  value = result;
}

void convert(const Json& j, const Where& where, std::vector<Eigen::Vector3d>& value) {
  convert_array(j, where, value, "[x, y, z] arrays");
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) {
    out += (out.empty() ? "" : ", ") + item;
  }
  return out;
}

}  // namespace

ParamReader::ParamReader(nlohmann::json json, std::string source) {
  auto document = std::make_shared<Document>(Document{std::move(json), std::move(source)});
  if (!document->json.is_object()) {
    throw ParamError(document->source + ": expected a JSON object, got " +
                     describe(document->json));
  }
  node_ = std::make_shared<Node>();
  node_->value = &document->json;
  node_->document = std::move(document);
}

ParamReader::ParamReader(std::shared_ptr<Node> node) : node_(std::move(node)) {}

const nlohmann::json* ParamReader::lookup(std::string_view key) {
  const std::string name(key);
  if (std::find(node_->accepted.begin(), node_->accepted.end(), name) == node_->accepted.end()) {
    node_->accepted.push_back(name);
  }
  const auto it = node_->value->find(name);
  return it == node_->value->end() ? nullptr : &*it;
}

template <ParamValue T>
bool ParamReader::read(std::string_view key, T& value) {
  const nlohmann::json* j = lookup(key);
  if (j == nullptr) {
    return false;
  }
  convert(*j, Where{source(), path(key)}, value);
  return true;
}

template <ParamValue T>
void ParamReader::require(std::string_view key, T& value) {
  if (!read(key, value)) {
    fail(key, "missing required key");
  }
}

bool ParamReader::has(std::string_view key) { return lookup(key) != nullptr; }

const nlohmann::json* ParamReader::raw(std::string_view key) { return lookup(key); }

ParamReader ParamReader::child(const nlohmann::json& value, std::string prefix) {
  auto node = std::make_shared<Node>();
  node->document = node_->document;
  node->value = &value;
  node->prefix = std::move(prefix);
  node_->children.push_back(node);
  return ParamReader(std::move(node));
}

ParamReader ParamReader::object(std::string_view key) {
  // A missing object reads as {}, so its fields keep their defaults.
  static const nlohmann::json empty_object = nlohmann::json::object();
  const nlohmann::json* j = lookup(key);
  if (j == nullptr) {
    return child(empty_object, path(key));
  }
  if (!j->is_object()) {
    fail(key, "expected object, got " + describe(*j));
  }
  return child(*j, path(key));
}

ParamReader ParamReader::require_object(std::string_view key) {
  if (!has(key)) {
    fail(key, "missing required key");
  }
  return object(key);
}

std::vector<ParamReader> ParamReader::array(std::string_view key) {
  const nlohmann::json* j = lookup(key);
  std::vector<ParamReader> readers;
  if (j == nullptr) {
    return readers;
  }
  if (!j->is_array()) {
    fail(key, "expected array of objects, got " + describe(*j));
  }
  for (std::size_t i = 0; i < j->size(); ++i) {
    const std::string element_path = path(key) + "[" + std::to_string(i) + "]";
    if (!(*j)[i].is_object()) {
      throw_at(source(), element_path, "expected object, got " + describe((*j)[i]));
    }
    readers.push_back(child((*j)[i], element_path));
  }
  return readers;
}

std::vector<ParamReader> ParamReader::require_array(std::string_view key) {
  if (!has(key)) {
    fail(key, "missing required key");
  }
  return array(key);
}

void ParamReader::check_unknown_keys(const Node& node) {
  std::vector<std::string> unknown;
  for (const auto& [key, value] : node.value->items()) {
    if (std::find(node.accepted.begin(), node.accepted.end(), key) == node.accepted.end()) {
      unknown.push_back("\"" + (node.prefix.empty() ? key : node.prefix + "." + key) + "\"");
    }
  }
  if (!unknown.empty()) {
    std::vector<std::string> accepted = node.accepted;
    std::sort(accepted.begin(), accepted.end());
    throw ParamError(node.document->source + ": unknown key" + (unknown.size() > 1 ? "s " : " ") +
                     join(unknown) + " (accepted" +
                     (node.prefix.empty() ? "" : " in \"" + node.prefix + "\"") + ": " +
                     (accepted.empty() ? "none" : join(accepted)) + ")");
  }
  for (const auto& child : node.children) {
    check_unknown_keys(*child);
  }
}

void ParamReader::finish() const { check_unknown_keys(*node_); }

void ParamReader::fail(std::string_view key, std::string_view what) const {
  throw_at(source(), path(key), what);
}

void ParamReader::fail(std::string_view what) const {
  if (prefix().empty()) {
    throw ParamError(source() + ": " + std::string(what));
  }
  throw_at(source(), prefix(), what);
}

std::string ParamReader::path(std::string_view key) const {
  return node_->prefix.empty() ? std::string(key) : node_->prefix + "." + std::string(key);
}

const std::string& ParamReader::prefix() const { return node_->prefix; }

const std::string& ParamReader::source() const { return node_->document->source; }

template bool ParamReader::read(std::string_view, bool&);
template bool ParamReader::read(std::string_view, int&);
template bool ParamReader::read(std::string_view, std::uint64_t&);
template bool ParamReader::read(std::string_view, float&);
template bool ParamReader::read(std::string_view, double&);
template bool ParamReader::read(std::string_view, std::string&);
template bool ParamReader::read(std::string_view, std::vector<double>&);
template bool ParamReader::read(std::string_view, std::vector<int>&);
template bool ParamReader::read(std::string_view, std::vector<std::string>&);
template bool ParamReader::read(std::string_view, Eigen::Vector3d&);
template bool ParamReader::read(std::string_view, std::vector<Eigen::Vector3d>&);
template void ParamReader::require(std::string_view, bool&);
template void ParamReader::require(std::string_view, int&);
template void ParamReader::require(std::string_view, std::uint64_t&);
template void ParamReader::require(std::string_view, float&);
template void ParamReader::require(std::string_view, double&);
template void ParamReader::require(std::string_view, std::string&);
template void ParamReader::require(std::string_view, std::vector<double>&);
template void ParamReader::require(std::string_view, std::vector<int>&);
template void ParamReader::require(std::string_view, std::vector<std::string>&);
template void ParamReader::require(std::string_view, Eigen::Vector3d&);
template void ParamReader::require(std::string_view, std::vector<Eigen::Vector3d>&);

nlohmann::json parse_json(std::string_view text, const std::string& source) {
  // nlohmann keeps the last of duplicate keys silently; a repeated key in a hand-edited file is
  // almost always a mistake, so the parser callback rejects it.
  std::vector<std::set<std::string>> open_objects;
  const auto callback = [&](int /*depth*/, nlohmann::json::parse_event_t event,
                            nlohmann::json& parsed) {
    switch (event) {
      case nlohmann::json::parse_event_t::object_start:
        open_objects.emplace_back();
        break;
      case nlohmann::json::parse_event_t::object_end:
        open_objects.pop_back();
        break;
      case nlohmann::json::parse_event_t::key:
        if (!open_objects.back().insert(parsed.get<std::string>()).second) {
          throw ParamError(source + ": duplicate key \"" + parsed.get<std::string>() + "\"");
        }
        break;
      default:
        break;
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), callback);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's own line/column is unreliable with a parser callback; derive them from the
    // byte offset (1-based: the last character read) and keep the library's reason.
    const std::size_t offset = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    const std::string_view before = text.substr(0, offset);
    const std::size_t line =
        1 + static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
    const std::size_t line_start = before.rfind('\n');
    const std::size_t column =
        offset - (line_start == std::string_view::npos ? 0 : line_start + 1) + 1;
    std::string reason = e.what();
    const auto position_end = reason.find(": ", reason.find("parse error"));
    if (position_end != std::string::npos) {
      reason = reason.substr(position_end + 2);
    }
    throw ParamError(source + ": parse error at line " + std::to_string(line) + ", column " +
                     std::to_string(column) + ": " + reason);
  } catch (const nlohmann::json::exception& e) {
    // A number too large for a double (1e400) is nlohmann's out_of_range 406, not a parse error.
    std::string reason = e.what();
    const auto id_end = reason.find("] ");
    if (id_end != std::string::npos) {
      reason = reason.substr(id_end + 2);
    }
    throw ParamError(source + ": " + reason);
  }
}

nlohmann::json load_json_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ParamError("cannot open JSON file '" + path.string() + "': " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    throw ParamError("cannot read JSON file '" + path.string() + "'");
  }
  return parse_json(text.str(), path.string());
}

}  // namespace apo

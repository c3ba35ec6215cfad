#pragma once

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace apo {

/// An error in a configuration or data file. The message names the source (usually the file
/// name), the key path inside the document (`sub.key`, `faces[3].loop[2]`) and what is wrong, e.g.
/// `segmenter.json: key "threshold": expected number, got string`.
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The field types ParamReader::read and ParamReader::require fill. Numbers must be finite;
/// `int` and `std::uint64_t` accept only integral values in range; `Eigen::Vector3d` is an array
/// of exactly three numbers.
template <typename T>
concept ParamValue = std::same_as<T, bool> || std::same_as<T, int> ||
    std::same_as<T, std::uint64_t> || std::same_as<T, float> || std::same_as<T, double> ||
    std::same_as<T, std::string> || std::same_as<T, std::vector<double>> ||
    std::same_as<T, std::vector<int>> || std::same_as<T, std::vector<std::string>> ||
    std::same_as<T, Eigen::Vector3d> || std::same_as<T, std::vector<Eigen::Vector3d>>;

/// Reads one JSON object into the fields of a plain struct: the one way services parse their
/// configuration and the loaders parse data files.
///
///     SegmenterParams p;                      // defaults live on the fields
///     ParamReader r(json, "segmenter.json");
///     r.read("threshold", p.threshold);       // a missing key keeps the default
///     r.read("settle_time_s", p.settle_time_s);
///     r.finish();                             // unknown keys are errors
///
/// Every key asked for (by read, require, has, raw, object or array) is an accepted key, present
/// or not. finish() throws on keys the document has but nobody asked for, in this reader and in
/// every child reader made by object() and array(). Child readers report their keys with the
/// parent's path (`sub.key`, `faces[3].name`). A reader keeps its own copy of the document;
/// copies of a reader share their state.
///
/// All errors are ParamError.
class ParamReader {
 public:
  /// @throws ParamError if `json` is not an object.
  ParamReader(nlohmann::json json, std::string source);

  /// Reads `key` into `value` if present (returns true); otherwise leaves `value` unchanged.
  /// @throws ParamError if the value has the wrong type or is out of range for T.
  template <ParamValue T>
  bool read(std::string_view key, T& value);

  /// As read(), but a missing key is an error.
  template <ParamValue T>
  void require(std::string_view key, T& value);

  /// True if the document has `key`. Marks `key` accepted.
  bool has(std::string_view key);

  /// The raw value of `key`, or nullptr if absent. Marks `key` accepted; the pointer lives as
  /// long as any copy of this reader.
  const nlohmann::json* raw(std::string_view key);

  /// The reader of the nested object `key`; an empty object if `key` is absent.
  /// @throws ParamError if the value is not an object.
  ParamReader object(std::string_view key);

  /// As object(), but a missing key is an error.
  ParamReader require_object(std::string_view key);

  /// Readers of the elements of the array of objects `key` (paths `key[0]`, `key[1]`, ...);
  /// empty if `key` is absent.
  /// @throws ParamError if the value is not an array or an element is not an object.
  std::vector<ParamReader> array(std::string_view key);

  /// As array(), but a missing key is an error.
  std::vector<ParamReader> require_array(std::string_view key);

  /// @throws ParamError if this reader or any of its children saw a key nobody asked for; the
  /// message lists the accepted keys.
  void finish() const;

  /// Throws a ParamError about `key` of this object: `source: key "path.key": what`. `key` may
  /// carry an index suffix, e.g. `loop[2]`.
  [[noreturn]] void fail(std::string_view key, std::string_view what) const;

  /// Throws a ParamError about this object as a whole.
  [[noreturn]] void fail(std::string_view what) const;

  /// The full path of `key` in the document, e.g. `faces[3].loop`.
  std::string path(std::string_view key) const;

  /// The path of this object in the document ("" for the root).
  const std::string& prefix() const;

  /// The name of the document given to the constructor.
  const std::string& source() const;

 private:
  struct Document;
  struct Node;

  explicit ParamReader(std::shared_ptr<Node> node);
  const nlohmann::json* lookup(std::string_view key);
  ParamReader child(const nlohmann::json& value, std::string prefix);
  static void check_unknown_keys(const Node& node);

  std::shared_ptr<Node> node_;
};

/// Parses JSON text. Duplicate keys in an object are errors.
/// @throws ParamError naming `source` and the position of the error (line and column), e.g. for
/// a truncated document.
nlohmann::json parse_json(std::string_view text, const std::string& source);

/// Reads and parses a JSON file, as parse_json with the file name as source.
/// @throws ParamError if the file cannot be read or parsed.
nlohmann::json load_json_file(const std::filesystem::path& path);

}  // namespace apo

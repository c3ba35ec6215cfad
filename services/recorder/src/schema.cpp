#include "apo/recorder/schema.hpp"

#include <regex>
#include <set>
#include <sstream>
#include <vector>

namespace apo::recorder {
namespace {

const IdlFile* find_file(std::string_view name, std::span<const IdlFile> files) {
  for (const IdlFile& f : files) {
    if (f.name == name) {
      return &f;
    }
  }
  return nullptr;
}

// Appends `file` after the files it includes (depth first, each once), without #include lines.
void append_flattened(const IdlFile& file, std::span<const IdlFile> files,
                      std::set<std::string_view>& done, std::string& out) {
  if (!done.insert(file.name).second) {
    return;
  }
  static const std::regex include_line(R"re(^\s*#\s*include\s*["<]([^">]+)[">])re");
  std::istringstream in{std::string(file.text)};
  std::string body;
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, include_line)) {
      if (const IdlFile* included = find_file(m[1].str(), files)) {
        append_flattened(*included, files, done, out);
      }
      continue;
    }
    body += line;
    body += '\n';
  }
  out += body;
}

}  // namespace

std::optional<std::string> omgidl_schema(std::string_view type_name,
                                         std::span<const IdlFile> files) {
  const std::size_t colon = type_name.rfind("::");
  const std::string simple(colon == std::string_view::npos ? type_name
                                                           : type_name.substr(colon + 2));
  if (simple.empty()) {
    return std::nullopt;
  }
  const std::regex definition("\\b(struct|enum|union)\\s+" + simple + "\\s*\\{");
  for (const IdlFile& f : files) {
    if (std::regex_search(f.text.begin(), f.text.end(), definition)) {
      std::set<std::string_view> done;
      std::string out;
      append_flattened(f, files, done, out);
      return out;
    }
  }
  return std::nullopt;
}

}  // namespace apo::recorder

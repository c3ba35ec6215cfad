#include "unit_file.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>
#include <stdexcept>

namespace apo::systemd_test {
namespace {

std::string trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) {
    return "";
  }
  const size_t end = text.find_last_not_of(" \t\r");
  return text.substr(begin, end - begin + 1);
}

bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

std::string lookup(const std::string& name, const Environment& environment) {
  const auto it = environment.find(name);
  if (it == environment.end()) {
    throw std::invalid_argument("unknown variable $" + name);
  }
  return it->second;
}

}  // namespace

UnitFile UnitFile::parse(const std::string& text) {
  UnitFile unit;
  std::istringstream in(text);
  std::string line;
  std::string section;
  std::string pending;  // a line continued with a trailing backslash
  while (std::getline(in, line)) {
    if (!pending.empty()) {
      line = pending.append(" ").append(trim(line));
      pending.clear();
    }
    const std::string trimmed = trim(line);
    if (trimmed.empty() || trimmed.front() == '#' || trimmed.front() == ';') {
      continue;
    }
    if (trimmed.back() == '\\') {
      pending = trim(trimmed.substr(0, trimmed.size() - 1));
      continue;
    }
    if (trimmed.front() == '[' && trimmed.back() == ']') {
      section = trimmed.substr(1, trimmed.size() - 2);
      continue;
    }
    const size_t equals = trimmed.find('=');
    if (equals == std::string::npos) {
      throw std::invalid_argument("not a Key=value line: " + trimmed);
    }
    const std::string key = trim(trimmed.substr(0, equals));
    const std::string value = trim(trimmed.substr(equals + 1));
    auto& values = unit.sections_[section][key];
    if (value.empty()) {
      values.clear();
    } else {
      values.push_back(value);
    }
  }
  return unit;
}

std::optional<std::string> UnitFile::get(const std::string& section, const std::string& key) const {
  const auto values = get_all(section, key);
  if (values.empty()) {
    return std::nullopt;
  }
  return values.back();
}

std::vector<std::string> UnitFile::get_all(const std::string& section,
                                           const std::string& key) const {
  const auto s = sections_.find(section);
  if (s == sections_.end()) {
    return {};
  }
  const auto k = s->second.find(key);
  return k == s->second.end() ? std::vector<std::string>{} : k->second;
}

std::string unit_file_name(const std::string& unit_name) {
  const size_t at = unit_name.find('@');
  const size_t dot = unit_name.rfind('.');
  if (at == std::string::npos || dot == std::string::npos || dot < at) {
    return unit_name;
  }
  return unit_name.substr(0, at + 1) + unit_name.substr(dot);
}

std::string resolve_specifiers(const std::string& text, const std::string& unit_name) {
  const size_t dot = unit_name.rfind('.');
  const std::string stem = unit_name.substr(0, dot);
  const size_t at = stem.find('@');
  const std::string prefix = stem.substr(0, at);
  const std::string instance = at == std::string::npos ? "" : stem.substr(at + 1);
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out.push_back(text[i]);
      continue;
    }
    if (i + 1 >= text.size()) {
      throw std::invalid_argument("dangling % in " + text);
    }
    switch (text[++i]) {
      case 'i':
      case 'I':
        out += instance;
        break;
      case 'n':
        out += unit_name;
        break;
      case 'N':
        out += stem;
        break;
      case 'p':
        out += prefix;
        break;
      case '%':
        out += '%';
        break;
      default:
        throw std::invalid_argument(std::string("unsupported specifier %") + text[i] + " in " +
                                    text);
    }
  }
  return out;
}

Environment parse_environment_file(const std::string& text) {
  Environment environment;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::string trimmed = trim(line);
    if (trimmed.empty() || trimmed.front() == '#' || trimmed.front() == ';') {
      continue;
    }
    const size_t equals = trimmed.find('=');
    if (equals == std::string::npos) {
      throw std::invalid_argument("not a KEY=value line: " + trimmed);
    }
    std::string value = trim(trimmed.substr(equals + 1));
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') &&
        value.back() == value.front()) {
      value = value.substr(1, value.size() - 2);
    }
    environment[trim(trimmed.substr(0, equals))] = value;
  }
  return environment;
}

std::vector<std::string> split_command_line(const std::string& line,
                                            const Environment& environment) {
  std::string rest = trim(line);
  while (!rest.empty() && (rest.front() == '-' || rest.front() == '+' || rest.front() == '!' ||
                           rest.front() == ':')) {
    rest.erase(0, 1);
  }
  if (!rest.empty() && rest.front() == '@') {
    throw std::invalid_argument("ExecStart=@ is not supported: " + line);
  }
  // Words, each with a flag saying whether it was a lone unquoted $NAME.
  std::vector<std::string> words;
  size_t i = 0;
  while (i < rest.size()) {
    while (i < rest.size() && std::isspace(static_cast<unsigned char>(rest[i]))) {
      ++i;
    }
    if (i >= rest.size()) {
      break;
    }
    const size_t word_start = i;
    std::string word;
    char quote = 0;
    while (i < rest.size() && (quote != 0 || !std::isspace(static_cast<unsigned char>(rest[i])))) {
      const char c = rest[i];
      if (quote == 0 && (c == '"' || c == '\'')) {
        quote = c;
        ++i;
      } else if (quote != 0 && c == quote) {
        quote = 0;
        ++i;
      } else if (c == '\\' && i + 1 < rest.size()) {
        word.push_back(rest[i + 1]);
        i += 2;
      } else if (c == '$' && i + 1 < rest.size() && rest[i + 1] == '{') {
        const size_t close = rest.find('}', i + 2);
        if (close == std::string::npos) {
          throw std::invalid_argument("unterminated ${ in " + line);
        }
        word += lookup(rest.substr(i + 2, close - i - 2), environment);
        i = close + 1;
      } else {
        word.push_back(c);
        ++i;
      }
    }
    if (quote != 0) {
      throw std::invalid_argument("unterminated quote in " + line);
    }
    const std::string raw = rest.substr(word_start, i - word_start);
    if (raw.size() > 1 && raw.front() == '$' && raw[1] != '{' &&
        std::all_of(raw.begin() + 1, raw.end(), is_name_char)) {
      std::istringstream split(lookup(raw.substr(1), environment));
      std::string part;
      while (split >> part) {
        words.push_back(part);
      }
    } else {
      words.push_back(word);
    }
  }
  return words;
}

double parse_timespan_s(const std::string& text) {
  std::istringstream in(text);
  double total = 0.0;
  double number = 0.0;
  while (in >> number) {
    std::string unit;
    while (in.peek() != EOF && std::isalpha(in.peek())) {
      unit.push_back(static_cast<char>(in.get()));
    }
    if (unit.empty() || unit == "s" || unit == "sec") {
      total += number;
    } else if (unit == "ms" || unit == "msec") {
      total += number / 1000.0;
    } else if (unit == "min" || unit == "m") {
      total += number * 60.0;
    } else {
      throw std::invalid_argument("unsupported time span " + text);
    }
  }
  return total;
}

}  // namespace apo::systemd_test

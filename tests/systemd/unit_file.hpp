#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

// Just enough of systemd's unit-file and environment-file syntax (systemd.syntax(7),
// systemd.service(5), systemd.exec(5)) to run a unit's ExecStart= line outside systemd.

namespace apo::systemd_test {

using Environment = std::map<std::string, std::string>;

/// A unit file: the values of each "Key=" in each "[Section]", in order. An empty assignment
/// clears the key's earlier values, as in systemd.
class UnitFile {
 public:
  static UnitFile parse(const std::string& text);

  /// The last value of `key` in `section`, if any.
  std::optional<std::string> get(const std::string& section, const std::string& key) const;
  /// Every value of `key` in `section`.
  std::vector<std::string> get_all(const std::string& section, const std::string& key) const;

 private:
  std::map<std::string, std::map<std::string, std::vector<std::string>>> sections_;
};

/// The unit file that defines `unit_name`: itself, or for "a@b.service" the template
/// "a@.service" when there is no "a@b.service" file.
std::string unit_file_name(const std::string& unit_name);

/// `text` with the specifiers %i %I %n %N %p %% resolved for `unit_name`. Throws
/// std::invalid_argument on any other specifier.
std::string resolve_specifiers(const std::string& text, const std::string& unit_name);

/// The assignments of an EnvironmentFile= (KEY=value lines, '#'/';' comments, optional quotes).
Environment parse_environment_file(const std::string& text);

/// An ExecStart= command line split into argv: quotes, backslash escapes, "${NAME}" substituted
/// within a word and a lone "$NAME" word split on whitespace, from `environment`. The prefixes
/// "-", "+", "!", ":" are dropped; "@" is not supported. Throws std::invalid_argument for an
/// unknown variable (systemd would substitute "", which hides mistakes).
std::vector<std::string> split_command_line(const std::string& line,
                                            const Environment& environment);

/// A systemd time span ("5", "5s", "500ms", "1min 30s") in seconds.
double parse_timespan_s(const std::string& text);

}  // namespace apo::systemd_test

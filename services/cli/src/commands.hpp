#pragma once

// The subcommands of the `apo` CLI. Each takes its own argv (argv[0] = the subcommand name) and
// returns the process exit code: 0 success, 1 failure, 2 usage error.

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "apo/dds/participant.hpp"

namespace apo::cli {

int topic_command(int argc, char** argv);
int status_command(int argc, char** argv);
int demo_command(int argc, char** argv);

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A minimal command line: --flag, --flag VALUE, and positionals, with the DDS options every
/// subcommand shares (--domain N, --profile FILE) taken out.
class Args {
 public:
  /// `valued` lists the flags that take a value (besides --domain and --profile), `switches` those
  /// that do not. Throws UsageError on anything else.
  Args(int argc, char** argv, const std::vector<std::string>& valued,
       const std::vector<std::string>& switches);

  const dds::DdsOptions& dds() const { return dds_; }
  const std::vector<std::string>& positional() const { return positional_; }
  bool has(std::string_view flag) const;
  std::optional<std::string> value(std::string_view flag) const;
  double number(std::string_view flag, double fallback) const;

 private:
  dds::DdsOptions dds_;
  std::vector<std::string> positional_;
  std::vector<std::pair<std::string, std::string>> flags_;
};

}  // namespace apo::cli

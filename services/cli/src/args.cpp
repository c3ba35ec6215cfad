#include <algorithm>

#include "commands.hpp"

namespace apo::cli {

Args::Args(int argc, char** argv, const std::vector<std::string>& valued,
           const std::vector<std::string>& switches) {
  dds_ = dds::dds_options_from_environment();
  const auto contains = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.size() < 2 || arg.rfind("--", 0) != 0) {
      positional_.push_back(arg);
      continue;
    }
    const bool takes_value = arg == "--domain" || arg == "--profile" || contains(valued, arg);
    if (!takes_value && !contains(switches, arg)) {
      throw UsageError("unknown option '" + arg + "'");
    }
    std::string value;
    if (takes_value) {
      if (i + 1 >= argc) {
        throw UsageError(arg + " needs a value");
      }
      value = argv[++i];
    }
    if (arg == "--domain") {
      try {
        dds_.domain_id = dds::parse_domain_id(value, "--domain");
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    } else if (arg == "--profile") {
      dds_.profile_file = value;
    } else {
      flags_.emplace_back(arg, value);
    }
  }
}

bool Args::has(std::string_view flag) const {
  return std::any_of(flags_.begin(), flags_.end(), [&](const auto& f) { return f.first == flag; });
}

std::optional<std::string> Args::value(std::string_view flag) const {
  for (const auto& [name, value] : flags_) {
    if (name == flag) {
      return value;
    }
  }
  return std::nullopt;
}

double Args::number(std::string_view flag, double fallback) const {
  const auto text = value(flag);
  if (!text) {
    return fallback;
  }
  try {
    std::size_t used = 0;
    const double v = std::stod(*text, &used);
    if (used == text->size()) {
      return v;
    }
  } catch (const std::exception&) {
  }
  throw UsageError(std::string(flag) + ": '" + *text + "' is not a number");
}

}  // namespace apo::cli

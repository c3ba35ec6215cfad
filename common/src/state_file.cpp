#include "apo/common/state_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace apo {
namespace {

constexpr std::string_view kMagic = "APOSTATE 1 ";
// A state file is small; anything larger is not one of ours.
constexpr std::uint64_t kMaxBytes = 64ULL << 20;

std::string hex16(std::uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(v));
  return text;
}

std::uint64_t parse_size(const std::string& token, const char* what) {
  if (token.empty() || token.size() > 12 ||
      token.find_first_not_of("0123456789") != std::string::npos) {
    throw std::runtime_error(std::string("malformed header: bad ") + what + " '" + token + "'");
  }
  return std::stoull(token);
}

std::uint64_t checksum(std::string_view json, std::string_view blob) {
  return fnv1a64(blob, fnv1a64(json));
}

void write_all(int fd, std::string_view bytes, const std::string& name) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      throw std::runtime_error("cannot write " + name + ": " + std::strerror(errno));
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

}  // namespace

std::optional<std::filesystem::path> state_directory() {
  const char* value = std::getenv("STATE_DIRECTORY");
  if (value == nullptr || *value == '\0') {
    return std::nullopt;
  }
  std::string first(value);
  if (const std::size_t colon = first.find(':'); colon != std::string::npos) {
    first.resize(colon);  // systemd lists one directory per StateDirectory= entry
  }
  if (first.empty()) {
    return std::nullopt;
  }
  return std::filesystem::path(first);
}

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string format_state(const nlohmann::json& state, std::string_view blob) {
  const std::string json = state.dump();
  std::string out(kMagic);
  out += std::to_string(json.size()) + ' ' + std::to_string(blob.size()) + ' ' +
         hex16(checksum(json, blob)) + '\n';
  out += json;
  out += blob;
  return out;
}

StateData parse_state(std::string_view bytes) {
  if (!bytes.starts_with(kMagic)) {
    throw std::runtime_error("not a state file (no 'APOSTATE 1' header)");
  }
  const std::size_t eol = bytes.find('\n');
  if (eol == std::string_view::npos || eol > 80) {
    throw std::runtime_error("malformed header: no end of line");
  }
  std::istringstream header(std::string(bytes.substr(kMagic.size(), eol - kMagic.size())));
  std::string json_size_text;
  std::string blob_size_text;
  std::string sum_text;
  std::string extra;
  header >> json_size_text >> blob_size_text >> sum_text >> extra;
  if (!extra.empty() || sum_text.size() != 16 ||
      sum_text.find_first_not_of("0123456789abcdef") != std::string::npos) {
    throw std::runtime_error("malformed header");
  }
  const std::uint64_t json_size = parse_size(json_size_text, "JSON size");
  const std::uint64_t blob_size = parse_size(blob_size_text, "blob size");
  const std::string_view body = bytes.substr(eol + 1);
  if (body.size() != json_size + blob_size) {
    throw std::runtime_error("truncated or oversized: " + std::to_string(body.size()) +
                             " bytes after the header, the header says " +
                             std::to_string(json_size + blob_size));
  }
  const std::string_view json = body.substr(0, json_size);
  const std::string_view blob = body.substr(json_size);
  if (hex16(checksum(json, blob)) != sum_text) {
    throw std::runtime_error("checksum mismatch");
  }
  StateData data;
  try {
    data.state = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("invalid JSON: ") + e.what());
  }
  data.blob = std::string(blob);
  return data;
}

LoadedState StateFile::load() const {
  LoadedState out;
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) {
    return out;
  }
  try {
    const auto size = std::filesystem::file_size(path_, ec);
    if (ec) {
      throw std::runtime_error(ec.message());
    }
    if (size > kMaxBytes) {
      throw std::runtime_error("too large (" + std::to_string(size) + " bytes)");
    }
    std::ifstream in(path_, std::ios::binary);
    if (!in) {
      throw std::runtime_error("cannot be read");
    }
    std::string bytes(static_cast<std::size_t>(size), '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (in.gcount() != static_cast<std::streamsize>(bytes.size())) {
      throw std::runtime_error("cannot be read whole");
    }
    out.data = parse_state(bytes);
  } catch (const std::exception& e) {
    out.data.reset();
    out.error = "state file " + path_.string() + " ignored: " + e.what();
  }
  return out;
}

void StateFile::save(const nlohmann::json& state, std::string_view blob, bool durable) const {
  const std::string bytes = format_state(state, blob);
  std::error_code ec;
  if (path_.has_parent_path()) {
    std::filesystem::create_directories(path_.parent_path(), ec);
  }
  const std::string tmp = path_.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) {
    throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
  }
  try {
    write_all(fd, bytes, tmp);
    if (durable && ::fsync(fd) != 0) {
      throw std::runtime_error("cannot sync " + tmp + ": " + std::strerror(errno));
    }
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path_.c_str()) != 0) {
    const std::string error = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot replace " + path_.string() + ": " + error);
  }
}

void StateFile::remove() const {
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

}  // namespace apo

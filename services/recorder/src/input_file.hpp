#pragma once

// A read-only file with positioned reads whose errors name the file and the offset.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace apo::recorder {

class InputFile {
 public:
  // @throws McapError if the file cannot be opened or is not a regular file.
  explicit InputFile(const std::filesystem::path& path, bool writable = false);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  InputFile(InputFile&&) = delete;
  InputFile& operator=(InputFile&&) = delete;

  const std::string& name() const { return name_; }
  std::uint64_t size() const { return size_; }
  int fd() const { return fd_; }

  // Fills `out` from `offset`; @throws McapError on an I/O error or past the end.
  void read(std::uint64_t offset, std::span<std::uint8_t> out) const;
  std::vector<std::uint8_t> read(std::uint64_t offset, std::uint64_t n) const;

  // Writes at `offset` and truncates the file after the written bytes (for reindex).
  void replace_tail(std::uint64_t offset, std::span<const std::uint8_t> bytes);

 private:
  std::string name_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace apo::recorder

#include "input_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <sys/stat.h>

#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

InputFile::InputFile(const std::filesystem::path& path, bool writable) : name_(path.string()) {
  fd_ = ::open(path.c_str(), (writable ? O_RDWR : O_RDONLY) | O_CLOEXEC);
  if (fd_ < 0) {
    throw McapError(name_ + ": cannot open: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw McapError(name_ + ": not a regular file");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
}

InputFile::~InputFile() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

void InputFile::read(std::uint64_t offset, std::span<std::uint8_t> out) const {
  if (offset > size_ || out.size() > size_ - offset) {
    throw McapError(name_ + ": read of " + std::to_string(out.size()) + " bytes at offset " +
                    std::to_string(offset) + " goes past the end of the file (" +
                    std::to_string(size_) + " bytes)");
  }
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n =
        ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      throw McapError(name_ + ": read failed at offset " + std::to_string(offset + done) + ": " +
                      (n < 0 ? std::strerror(errno) : "unexpected end of file"));
    }
    done += static_cast<std::size_t>(n);
  }
}

std::vector<std::uint8_t> InputFile::read(std::uint64_t offset, std::uint64_t n) const {
  if (offset > size_ || n > size_ - offset) {
    throw McapError(name_ + ": read of " + std::to_string(n) + " bytes at offset " +
                    std::to_string(offset) + " goes past the end of the file (" +
                    std::to_string(size_) + " bytes)");
  }
  std::vector<std::uint8_t> out(n);
  read(offset, out);
  return out;
}

void InputFile::replace_tail(std::uint64_t offset, std::span<const std::uint8_t> bytes) {
  if (::ftruncate(fd_, static_cast<off_t>(offset)) != 0) {
    throw McapError(name_ + ": cannot truncate to " + std::to_string(offset) +
                    " bytes: " + std::strerror(errno));
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n =
        ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      throw McapError(name_ + ": write failed at offset " + std::to_string(offset + done) + ": " +
                      std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd_) != 0) {
    throw McapError(name_ + ": fsync failed: " + std::strerror(errno));
  }
  size_ = offset + bytes.size();
}

}  // namespace apo::recorder

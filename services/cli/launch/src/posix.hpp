#pragma once

#include <unistd.h>

#include <string_view>
#include <utility>

namespace apo::launch {

// Owns a file descriptor.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    if (this != &other) {
      reset(std::exchange(other.fd_, -1));
    }
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int release() { return std::exchange(fd_, -1); }
  void reset(int fd = -1) {
    if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

// Writes all of `data`, retrying on EINTR; a closed reader (EPIPE) is ignored: output is
// best effort and must never stop the supervisor.
void write_all(int fd, std::string_view data);

// Throws std::system_error naming `what` with the current errno.
[[noreturn]] void throw_errno(const char* what);

}  // namespace apo::launch

#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "posix.hpp"

namespace apo::launch {

// The server side of sd_notify for one child: a datagram socket bound at a path (in the
// launcher's private 0700 runtime directory, so only the same user can reach it; a path rather
// than an abstract name also works for a child in another network namespace).
class NotifySocket {
 public:
  // Binds at `path`; throws std::system_error.
  explicit NotifySocket(std::string path);
  ~NotifySocket();
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  NotifySocket(NotifySocket&&) = delete;
  NotifySocket& operator=(NotifySocket&&) = delete;

  int fd() const { return fd_.get(); }
  const std::string& path() const { return path_; }

  // Every datagram waiting now (non-blocking).
  std::vector<std::string> receive_all();

 private:
  std::string path_;
  Fd fd_;
};

// Splits a notify datagram into its "KEY=VALUE" assignments (lines without '=' are dropped).
std::vector<std::pair<std::string, std::string>> parse_notify_message(std::string_view message);

}  // namespace apo::launch

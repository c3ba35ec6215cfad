#include "apo/common/sd_notify.hpp"

#include <poll.h>
#include <stddef.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

namespace apo {
namespace {

// A datagram socket standing in for the supervisor's notify socket; it exports its address as
// $NOTIFY_SOCKET for the duration of the test.
class NotifyReceiver {
 public:
  // `abstract`: bind in the abstract namespace; otherwise at a path in a fresh temp directory.
  explicit NotifyReceiver(bool abstract) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    EXPECT_GE(fd_, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    socklen_t length = 0;
    if (abstract) {
      address_ = "@apo-sd-notify-test-" + std::to_string(::getpid());
      std::memcpy(addr.sun_path, address_.data(), address_.size());
      addr.sun_path[0] = '\0';
      length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size());
    } else {
      char dir_template[] = "/tmp/apo-sd-notify-test.XXXXXX";
      EXPECT_NE(::mkdtemp(dir_template), nullptr);
      dir_ = dir_template;
      address_ = dir_ + "/notify.sock";
      std::memcpy(addr.sun_path, address_.c_str(), address_.size() + 1);
      length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size() + 1);
    }
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), length), 0)
        << std::strerror(errno);
    ::setenv("NOTIFY_SOCKET", address_.c_str(), 1);
  }

  ~NotifyReceiver() {
    ::unsetenv("NOTIFY_SOCKET");
    ::close(fd_);
    if (!dir_.empty()) {
      std::filesystem::remove_all(dir_);
    }
  }

  NotifyReceiver(const NotifyReceiver&) = delete;
  NotifyReceiver& operator=(const NotifyReceiver&) = delete;
  NotifyReceiver(NotifyReceiver&&) = delete;
  NotifyReceiver& operator=(NotifyReceiver&&) = delete;

  // The next datagram, or nullopt if none arrives within a second.
  std::optional<std::string> receive() {
    pollfd pfd{fd_, POLLIN, 0};
    if (::poll(&pfd, 1, 1000) != 1) {
      return std::nullopt;
    }
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
    if (n < 0) {
      return std::nullopt;
    }
    return std::string(buffer, static_cast<size_t>(n));
  }

 private:
  int fd_ = -1;
  std::string address_;
  std::string dir_;
};

// Restores an environment variable when the test ends.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name); old != nullptr) {
      old_ = old;
    }
    if (value == nullptr) {
      ::unsetenv(name);
    } else {
      ::setenv(name, value, 1);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_.c_str(), old_->c_str(), 1);
    } else {
      ::unsetenv(name_.c_str());
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;
  ScopedEnv(ScopedEnv&&) = delete;
  ScopedEnv& operator=(ScopedEnv&&) = delete;

 private:
  std::string name_;
  std::optional<std::string> old_;
};

TEST(SdNotifyTest, UnsetSocketIsANoOp) {
  const ScopedEnv env("NOTIFY_SOCKET", nullptr);
  EXPECT_FALSE(sd_notify_send("READY=1"));
  EXPECT_FALSE(notify_ready());
}

TEST(SdNotifyTest, EmptyOrRelativeAddressIsRejected) {
  {
    const ScopedEnv env("NOTIFY_SOCKET", "");
    EXPECT_FALSE(notify_ready());
  }
  {
    const ScopedEnv env("NOTIFY_SOCKET", "relative/notify.sock");
    EXPECT_FALSE(notify_ready());
  }
  {
    const std::string too_long = "/" + std::string(200, 'x');
    const ScopedEnv env("NOTIFY_SOCKET", too_long.c_str());
    EXPECT_FALSE(notify_ready());
  }
}

TEST(SdNotifyTest, SendsToPathSocket) {
  NotifyReceiver receiver(false);
  EXPECT_TRUE(notify_ready());
  EXPECT_EQ(receiver.receive(), "READY=1");
  EXPECT_TRUE(sd_notify_send("STATUS=a\nMAINPID=1"));
  EXPECT_EQ(receiver.receive(), "STATUS=a\nMAINPID=1");
}

TEST(SdNotifyTest, SendsToAbstractSocket) {
  NotifyReceiver receiver(true);
  EXPECT_TRUE(notify_ready());
  EXPECT_EQ(receiver.receive(), "READY=1");
}

TEST(SdNotifyTest, HelpersSendTheirAssignments) {
  NotifyReceiver receiver(false);
  EXPECT_TRUE(notify_stopping());
  EXPECT_EQ(receiver.receive(), "STOPPING=1");
  EXPECT_TRUE(notify_watchdog());
  EXPECT_EQ(receiver.receive(), "WATCHDOG=1");
  EXPECT_TRUE(notify_status("segmenting task 3"));
  EXPECT_EQ(receiver.receive(), "STATUS=segmenting task 3");
}

TEST(SdNotifyTest, StatusNewlinesBecomeSpaces) {
  NotifyReceiver receiver(true);
  EXPECT_TRUE(notify_status("two\nlines"));
  EXPECT_EQ(receiver.receive(), "STATUS=two lines");
}

TEST(SdNotifyTest, MissingPeerFails) {
  const ScopedEnv env("NOTIFY_SOCKET", "@apo-sd-notify-test-nobody-listens-here");
  EXPECT_FALSE(notify_ready());
}

TEST(SdNotifyTest, WatchdogIntervalFromEnvironment) {
  const ScopedEnv pid("WATCHDOG_PID", nullptr);
  {
    const ScopedEnv usec("WATCHDOG_USEC", nullptr);
    EXPECT_EQ(watchdog_interval(), std::nullopt);
  }
  {
    const ScopedEnv usec("WATCHDOG_USEC", "2500000");
    EXPECT_EQ(watchdog_interval(), std::chrono::microseconds(2'500'000));
  }
  for (const char* bad : {"0", "", "-5", "12x", "abc"}) {
    const ScopedEnv usec("WATCHDOG_USEC", bad);
    EXPECT_EQ(watchdog_interval(), std::nullopt) << "WATCHDOG_USEC=" << bad;
  }
}

TEST(SdNotifyTest, WatchdogPidMustBeThisProcess) {
  const ScopedEnv usec("WATCHDOG_USEC", "1000000");
  {
    const std::string self = std::to_string(::getpid());
    const ScopedEnv pid("WATCHDOG_PID", self.c_str());
    EXPECT_EQ(watchdog_interval(), std::chrono::seconds(1));
  }
  {
    const std::string other = std::to_string(::getpid() + 1);
    const ScopedEnv pid("WATCHDOG_PID", other.c_str());
    EXPECT_EQ(watchdog_interval(), std::nullopt);
  }
  {
    const ScopedEnv pid("WATCHDOG_PID", "not-a-pid");
    EXPECT_EQ(watchdog_interval(), std::nullopt);
  }
}

}  // namespace
}  // namespace apo

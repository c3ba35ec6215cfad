#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>

namespace apo::launch {

// Cuts a byte stream into lines. A line longer than kMaxLine is emitted in pieces so one
// runaway writer cannot grow the launcher's memory without bound.
class LineSplitter {
 public:
  static constexpr size_t kMaxLine = size_t{16} * 1024;
  using Sink = std::function<void(std::string_view line)>;

  // Emits every complete line of `data` (without its '\n'); keeps the rest for later.
  void feed(std::string_view data, const Sink& sink);

  // Emits what is left as a last, unterminated line.
  void flush(const Sink& sink);

 private:
  std::string pending_;
};

}  // namespace apo::launch

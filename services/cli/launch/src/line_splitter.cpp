#include "line_splitter.hpp"

namespace apo::launch {

void LineSplitter::feed(std::string_view data, const Sink& sink) {
  while (!data.empty()) {
    const size_t newline = data.find('\n');
    if (newline == std::string_view::npos) {
      pending_.append(data);
      break;
    }
    pending_.append(data.substr(0, newline));
    data.remove_prefix(newline + 1);
    sink(pending_);
    pending_.clear();
  }
  while (pending_.size() >= kMaxLine) {
    sink(std::string_view(pending_).substr(0, kMaxLine));
    pending_.erase(0, kMaxLine);
  }
}

void LineSplitter::flush(const Sink& sink) {
  if (!pending_.empty()) {
    sink(pending_);
    pending_.clear();
  }
}

}  // namespace apo::launch

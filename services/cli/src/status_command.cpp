// apo status: the live services of a domain, from their heartbeats on apo/status. A process whose
// liveliness lease expired (killed, hung network) is reported dead.

#include <chrono>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <utility>
#include <vector>

#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include "apo/dds/loop.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/topics.hpp"
#include "apo/msg/enums.hpp"
#include "apo/msg/json.hpp"
#include "commands.hpp"

namespace apo::cli {
namespace {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

constexpr const char* kUsage =
    "usage: apo status [--wait S] [--json] [--watch]\n"
    "  --wait S   how long to listen for heartbeats before printing (default 1.5)\n"
    "  --watch    keep running; print a line whenever a service appears, changes state or dies\n"
    "  --json     JSON lines instead of a table\n";

struct Entry {
  msg::ServiceStatus status;
  bool alive = true;
  fdds::InstanceHandle_t writer;  // the heartbeat writer (one per process)
};

std::string label(const msg::ServiceStatus& s) {
  return s.service() + (s.implementation().empty() ? "" : "-" + s.implementation()) + "@" +
         s.host() + ":" + std::to_string(s.pid());
}

nlohmann::json entry_json(const Entry& e) {
  nlohmann::json j = msg::to_json(e.status);
  j["alive"] = e.alive;
  return j;
}

// Liveliness changes arrive as listener callbacks on a Fast DDS thread; they are queued here and
// applied on the loop thread.
class LivelinessQueue : public fdds::DataReaderListener {
 public:
  void on_liveliness_changed(fdds::DataReader*,
                             const fdds::LivelinessChangedStatus& status) override {
    std::lock_guard lock(mutex_);
    if (status.not_alive_count_change > 0) {
      lost_.push_back(status.last_publication_handle);
    }
  }
  std::vector<fdds::InstanceHandle_t> take_lost() {
    std::lock_guard lock(mutex_);
    return std::exchange(lost_, {});
  }

 private:
  std::mutex mutex_;
  std::vector<fdds::InstanceHandle_t> lost_;
};

class StatusTable {
 public:
  explicit StatusTable(dds::Reader<msg::ServiceStatus>& reader) : reader_(reader) {
    reader_.get().set_listener(&liveliness_, fdds::StatusMask::liveliness_changed());
  }
  ~StatusTable() { reader_.get().set_listener(nullptr); }
  StatusTable(const StatusTable&) = delete;
  StatusTable& operator=(const StatusTable&) = delete;

  // Takes what arrived; calls on_change(entry, what) for appearances, state changes and deaths.
  template <class F>
  void poll(F&& on_change) {
    msg::ServiceStatus m;
    fdds::SampleInfo info;
    while (reader_.get().take_next_sample(&m, &info) == ReturnCode::RETCODE_OK) {
      const auto key = info.instance_handle;
      if (info.valid_data) {
        if (const auto v = msg::validate(m); !v.ok()) {
          std::cerr << "[warn] dropped invalid heartbeat: " << v.error << "\n";
          continue;
        }
        auto [it, inserted] = entries_.try_emplace(key);
        const bool changed =
            inserted || !it->second.alive || it->second.status.state() != m.state();
        it->second.status = m;
        it->second.alive = true;
        it->second.writer = info.publication_handle;
        if (changed) {
          on_change(it->second, inserted ? "appeared" : "changed");
        }
      } else if (info.instance_state != fdds::ALIVE_INSTANCE_STATE) {
        mark_dead([&](const Entry& e) { return &e == &entries_[key]; }, on_change);
      }
    }
    // A writer whose liveliness lease expired: every instance it wrote is dead.
    for (const auto& writer : liveliness_.take_lost()) {
      mark_dead([&](const Entry& e) { return e.writer == writer; }, on_change);
    }
  }

  const std::map<fdds::InstanceHandle_t, Entry>& entries() const { return entries_; }

 private:
  template <class Pred, class F>
  void mark_dead(Pred&& pred, F&& on_change) {
    for (auto& [handle, e] : entries_) {
      if (e.alive && pred(e)) {
        e.alive = false;
        on_change(e, "dead");
      }
    }
  }

  dds::Reader<msg::ServiceStatus>& reader_;
  LivelinessQueue liveliness_;
  std::map<fdds::InstanceHandle_t, Entry> entries_;
};

std::string seconds_text(std::uint64_t ns) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << static_cast<double>(ns) / 1e9 << " s";
  return out.str();
}

void print_table(const StatusTable& table) {
  std::cout << std::left << std::setw(36) << "SERVICE" << std::setw(10) << "STATE" << std::setw(7)
            << "ALIVE" << std::setw(11) << "UPTIME" << std::setw(10) << "RECEIVED" << std::setw(11)
            << "PUBLISHED" << std::setw(9) << "DROPPED"
            << "LAST ERROR\n";
  for (const auto& [handle, e] : table.entries()) {
    const auto& s = e.status;
    std::cout << std::left << std::setw(36) << label(s) << std::setw(10)
              << msg::to_string(s.state()) << std::setw(7) << (e.alive ? "yes" : "NO")
              << std::setw(11) << seconds_text(s.uptime_ns()) << std::setw(10) << s.received()
              << std::setw(11) << s.published() << std::setw(9) << s.dropped_invalid()
              << s.last_error() << "\n";
  }
}

}  // namespace

int status_command(int argc, char** argv) {
  try {
    const Args args(argc, argv, {"--wait"}, {"--json", "--watch"});
    if (!args.positional().empty()) {
      throw UsageError("unexpected argument '" + args.positional()[0] + "'");
    }
    const bool json = args.has("--json");
    const bool watch = args.has("--watch");
    dds::StopOnSignals signals;
    dds::Participant participant("apo-status", args.dds());
    dds::Reader<msg::ServiceStatus> reader(participant, dds::kStatus);
    dds::Loop loop(&participant.health());
    StatusTable table(reader);
    const auto on_change = [&](const Entry& e, const char* what) {
      if (!watch) {
        return;
      }
      if (json) {
        nlohmann::json j = entry_json(e);
        j["event"] = what;
        std::cout << j.dump() << std::endl;
      } else {
        std::cout << what << ": " << label(e.status) << " " << msg::to_string(e.status.state())
                  << std::endl;
      }
    };
    loop.every(std::chrono::milliseconds(50), [&] { table.poll(on_change); });
    signals.start(loop);
    if (watch) {
      loop.run();
      return 0;
    }
    loop.run_until([] { return false; },
                   std::chrono::duration_cast<std::chrono::nanoseconds>(
                       std::chrono::duration<double>(args.number("--wait", 1.5))));
    table.poll(on_change);
    if (json) {
      for (const auto& [handle, e] : table.entries()) {
        std::cout << entry_json(e).dump() << "\n";
      }
    } else {
      print_table(table);
    }
    return 0;
  } catch (const UsageError& e) {
    std::cerr << "apo status: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "apo status: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace apo::cli

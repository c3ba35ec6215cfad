// apo status: the live services of a domain, from their heartbeats on apo/status.
//
// One row per process, keyed by the GUID of its heartbeat writer (every process has exactly one),
// not by the sample's instance handle: fastddsgen 2.3's getKey() hashes the key's alignment
// padding without clearing it, so a reader that computes the instance handle of a ServiceStatus
// (service, host, pid) from the data gets different handles for the same process, depending on
// the keys it hashed before (seen here: one stage listed three times). The newest heartbeat of a
// writer (by sequence number) wins.
//
// A process is dead once its heartbeats stop for kSilentDeadS (its 1 s liveliness lease plus
// half of it; heartbeats come every 250 ms from the service's loop), once its writer leaves the
// domain or unregisters, or once Fast DDS reports its liveliness lost. Fast DDS 2.9 does not
// expire an AUTOMATIC lease of a SIGKILLed process by itself (only its participant's, ~20 s
// later), so the silence is what tells within 2 s. Heartbeats again from the same writer (a loop
// that was blocked) make it alive again.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include "apo/dds/loop.hpp"
#include "apo/dds/qos.hpp"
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
using Clock = std::chrono::steady_clock;
using Handle = fdds::InstanceHandle_t;

constexpr const char* kUsage =
    "usage: apo status [--json] [--watch] [--timeout S] [--settle S]\n"
    "  (default) wait for the domain's processes to be discovered, print them once and exit:\n"
    "            0 when some answered, 1 (with a message) when none did within --timeout\n"
    "  --watch      keep running; print a line whenever a process appears, changes state, dies\n"
    "               or comes back\n"
    "  --json       JSON lines instead of a table\n"
    "  --timeout S  one-shot: the longest wait (default 6)\n"
    "  --settle S   one-shot: after one discovery announcement period (0.5 s in the loopback\n"
    "               profile), print once no new participant or heartbeat writer has appeared\n"
    "               for S and every writer found has sent a heartbeat (default 0.5)\n";

// Silence after which a process counts as dead: its liveliness lease (1 s) and half of it again,
// so that a kill is shown within 2 s (the last heartbeat is at most 250 ms before it).
constexpr double kSilentDeadS = dds::kStatusLeaseS * 1.5;
constexpr auto kPollPeriod = std::chrono::milliseconds(50);

double seconds_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

std::string one_decimal(double s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << s;
  return out.str();
}

std::string handle_text(const Handle& h) {
  std::ostringstream out;
  out << h;
  return out.str();
}

// One process: the newest heartbeat of its writer.
struct Entry {
  msg::ServiceStatus status;
  Handle writer;
  Clock::time_point last_heartbeat;
  bool alive = true;
  std::string dead_reason;  // why it is not alive
};

std::string label(const msg::ServiceStatus& s) {
  return s.service() + (s.implementation().empty() ? "" : "-" + s.implementation()) + "@" +
         s.host() + ":" + std::to_string(s.pid());
}

nlohmann::json entry_json(const Entry& e, Clock::time_point now) {
  nlohmann::json j = msg::to_json(e.status);
  j["alive"] = e.alive;
  j["dead_reason"] = e.alive ? nlohmann::json(nullptr) : nlohmann::json(e.dead_reason);
  j["heartbeat_age_s"] = std::max(0.0, seconds_between(e.last_heartbeat, now));
  j["writer"] = handle_text(e.writer);
  return j;
}

// Middleware callbacks arrive on Fast DDS threads; they are queued here and applied on the loop
// thread, which owns the table.
class ReaderEvents : public fdds::DataReaderListener {
 public:
  void on_liveliness_changed(fdds::DataReader*,
                             const fdds::LivelinessChangedStatus& status) override {
    if (status.not_alive_count_change > 0) {
      std::lock_guard lock(mutex_);
      lost_.emplace_back(status.last_publication_handle, "liveliness lost");
    }
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change < 0) {
      std::lock_guard lock(mutex_);
      lost_.emplace_back(status.last_publication_handle, "left the domain");
    }
  }
  std::vector<std::pair<Handle, std::string>> take_lost() {
    std::lock_guard lock(mutex_);
    return std::exchange(lost_, {});
  }

 private:
  std::mutex mutex_;
  std::vector<std::pair<Handle, std::string>> lost_;
};

// Counts participants discovered, so that a one-shot call waits for their endpoints too.
class ParticipantEvents : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(
      fdds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
      discovered_.fetch_add(1);
    }
  }
  int discovered() const { return discovered_.load(); }

 private:
  std::atomic<int> discovered_{0};
};

class StatusTable {
 public:
  explicit StatusTable(dds::Reader<msg::ServiceStatus>& reader) : reader_(reader) {
    reader_.get().set_listener(&events_, fdds::StatusMask::liveliness_changed()
                                             << fdds::StatusMask::subscription_matched());
  }
  ~StatusTable() { reader_.get().set_listener(nullptr); }
  StatusTable(const StatusTable&) = delete;
  StatusTable& operator=(const StatusTable&) = delete;

  // Takes what arrived and applies what the middleware and the clock say; calls
  // on_change(entry, what) for "appeared", "changed", "dead" and "revived".
  template <class F>
  void poll(Clock::time_point now, F&& on_change) {
    msg::ServiceStatus m;
    fdds::SampleInfo info;
    while (reader_.get().take_next_sample(&m, &info) == ReturnCode::RETCODE_OK) {
      if (info.valid_data) {
        on_heartbeat(m, info, now, on_change);
      } else if (info.instance_state != fdds::ALIVE_INSTANCE_STATE) {
        // Unregistered or disposed (a clean exit), or no writer left: the instance's writer.
        const auto it = writer_of_instance_.find(info.instance_handle);
        const Handle writer =
            entries_.contains(info.publication_handle) || it == writer_of_instance_.end()
                ? info.publication_handle
                : it->second;
        mark_dead(writer, "left the domain", on_change);
      }
    }
    for (const auto& [writer, reason] : events_.take_lost()) {
      mark_dead(writer, reason, on_change);
    }
    for (auto& [writer, e] : entries_) {
      const double silent_s = seconds_between(e.last_heartbeat, now);
      if (e.alive && silent_s >= kSilentDeadS) {
        e.alive = false;
        e.dead_reason = "no heartbeat for " + one_decimal(silent_s) + " s";
        on_change(e, "dead");
      }
    }
  }

  // The processes, sorted by service, host and pid.
  std::vector<const Entry*> sorted() const {
    std::vector<const Entry*> out;
    for (const auto& [writer, e] : entries_) {
      out.push_back(&e);
    }
    const auto key = [](const Entry* e) {
      return std::make_tuple(e->status.service(), e->status.host(), e->status.pid(), e->writer);
    };
    std::sort(out.begin(), out.end(),
              [&](const Entry* a, const Entry* b) { return key(a) < key(b); });
    return out;
  }

  std::size_t size() const { return entries_.size(); }

 private:
  template <class F>
  void on_heartbeat(const msg::ServiceStatus& m, const fdds::SampleInfo& info,
                    Clock::time_point now, F&& on_change) {
    if (const auto v = msg::validate(m); !v.ok()) {
      std::cerr << "[warn] dropped invalid heartbeat: " << v.error << "\n";
      return;
    }
    const Handle writer = info.publication_handle;
    writer_of_instance_[info.instance_handle] = writer;
    auto [it, inserted] = entries_.try_emplace(writer);
    Entry& e = it->second;
    // The same writer's samples may sit in several instances (see the top of this file), and are
    // taken instance by instance: only a newer one counts.
    if (!inserted && m.header().sequence_number() <= e.status.header().sequence_number()) {
      return;
    }
    const bool revived = !inserted && !e.alive;
    const bool changed = !inserted && e.status.state() != m.state();
    e.status = m;
    e.writer = writer;
    e.last_heartbeat = now;
    e.alive = true;
    e.dead_reason.clear();
    if (inserted) {
      on_change(e, "appeared");
    } else if (revived) {
      on_change(e, "revived");
    } else if (changed) {
      on_change(e, "changed");
    }
  }

  template <class F>
  void mark_dead(const Handle& writer, const std::string& reason, F&& on_change) {
    const auto it = entries_.find(writer);
    if (it == entries_.end() || !it->second.alive) {
      return;
    }
    Entry& e = it->second;
    e.alive = false;
    e.dead_reason = e.status.state() == msg::SERVICE_STOPPING ? "stopped" : reason;
    on_change(e, "dead");
  }

  dds::Reader<msg::ServiceStatus>& reader_;
  ReaderEvents events_;
  std::map<Handle, Entry> entries_;              // by heartbeat writer
  std::map<Handle, Handle> writer_of_instance_;  // instance handle -> writer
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
  for (const Entry* e : table.sorted()) {
    const auto& s = e->status;
    std::cout << std::left << std::setw(36) << label(s) << std::setw(10)
              << (e->alive ? msg::to_string(s.state()) : std::string_view("dead")) << std::setw(7)
              << (e->alive ? "yes" : "NO") << std::setw(11) << seconds_text(s.uptime_ns())
              << std::setw(10) << s.received() << std::setw(11) << s.published() << std::setw(9)
              << s.dropped_invalid() << s.last_error() << "\n";
  }
}

// How often every participant of the domain announces itself (SPDP), from this participant's
// own QoS: the profile is the same for all.
double announcement_period_s(dds::Participant& participant) {
  const auto& period = participant.get()
                           .get_qos()
                           .wire_protocol()
                           .builtin.discovery_config.leaseDuration_announcementperiod;
  return period.to_ns() / 1e9;
}

// One-shot: listens for one announcement period (a running participant that missed our first
// announcements shows up by its own periodic one: with Fast DDS's default period of 3 s,
// discovery of a remote took anywhere from 0.05 s to 3.1 s under load), then until no new
// participant or heartbeat writer has appeared for `settle_s` and every matched writer has sent a
// heartbeat; at most `timeout_s`. Returns how long it listened.
double wait_for_discovery(dds::Loop& loop, dds::Reader<msg::ServiceStatus>& reader,
                          const StatusTable& table, const ParticipantEvents& participants,
                          double listen_s, double settle_s, double timeout_s) {
  const auto start = Clock::now();
  auto last_growth = start;
  int matched = -1;
  int discovered = -1;
  std::size_t heard = 0;
  loop.run_until(
      [&] {
        const auto now = Clock::now();
        const int m = reader.matched_writers();
        const int d = participants.discovered();
        if (m != matched || d != discovered || table.size() != heard) {
          matched = m;
          discovered = d;
          heard = table.size();
          last_growth = now;
        }
        return seconds_between(start, now) >= listen_s &&
               seconds_between(last_growth, now) >= settle_s &&
               heard >= static_cast<std::size_t>(matched);
      },
      std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::duration<double>(timeout_s)));
  return seconds_between(start, Clock::now());
}

}  // namespace

int status_command(int argc, char** argv) {
  try {
    const Args args(argc, argv, {"--timeout", "--settle"}, {"--json", "--watch"});
    if (!args.positional().empty()) {
      throw UsageError("unexpected argument '" + args.positional()[0] + "'");
    }
    const bool json = args.has("--json");
    const bool watch = args.has("--watch");
    const double timeout_s = args.number("--timeout", 6.0);
    const double settle_s = args.number("--settle", 0.5);
    if (!(timeout_s > 0.0) || !(settle_s >= 0.0)) {
      throw UsageError("--timeout must be > 0 and --settle >= 0");
    }
    dds::StopOnSignals signals;
    ParticipantEvents participants;
    dds::Participant participant("apo-status", args.dds(), &participants);
    dds::Reader<msg::ServiceStatus> reader(participant, dds::kStatus);
    dds::Loop loop(&participant.health());
    StatusTable table(reader);
    const auto on_change = [&](const Entry& e, const char* what) {
      if (!watch) {
        return;
      }
      if (json) {
        nlohmann::json j = entry_json(e, Clock::now());
        j["event"] = what;
        std::cout << msg::to_text(j) << std::endl;
      } else {
        std::cout << what << ": " << label(e.status) << " "
                  << (e.alive ? std::string(msg::to_string(e.status.state()))
                              : "(" + e.dead_reason + ")")
                  << std::endl;
      }
    };
    loop.every(kPollPeriod, [&] { table.poll(Clock::now(), on_change); });
    signals.start(loop);
    if (watch) {
      loop.run();
      return 0;
    }
    const double listen_s = announcement_period_s(participant) + 0.2;
    const double listened_s =
        wait_for_discovery(loop, reader, table, participants, listen_s, settle_s, timeout_s);
    table.poll(Clock::now(), on_change);
    if (table.size() == 0) {
      std::cerr << "apo status: no service answered on domain " << participant.domain_id()
                << " within " << one_decimal(listened_s)
                << " s (none running, or another domain: --domain N or $APO_DOMAIN_ID)\n";
      return 1;
    }
    if (json) {
      const auto now = Clock::now();
      for (const Entry* e : table.sorted()) {
        std::cout << msg::to_text(entry_json(*e, now)) << "\n";
      }
      std::cout.flush();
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

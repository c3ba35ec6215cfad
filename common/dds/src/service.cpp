#include "apo/dds/service.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <climits>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "apo/common/sd_notify.hpp"
#include "apo/dds/topics.hpp"

namespace apo::dds {
namespace {

constexpr auto kHeartbeatPeriod = std::chrono::milliseconds(250);
// A heartbeat reports DEGRADED while the last error is younger than this.
constexpr std::uint64_t kDegradedWindowNs = 10'000'000'000ULL;

std::string host_name() {
  char buffer[HOST_NAME_MAX + 1] = {};
  if (gethostname(buffer, sizeof(buffer) - 1) != 0) {
    return "unknown";
  }
  return buffer;
}

void print_usage(const ServiceInfo& info, std::ostream& out) {
  out << "usage: apo-" << info.name << (info.implementation.empty() ? "" : "-")
      << info.implementation << " [--domain N] [--profile FILE] [--config FILE]\n"
      << "  " << info.summary << "\n"
      << "  --domain N      DDS domain id (default $APO_DOMAIN_ID or 0)\n"
      << "  --profile FILE  Fast DDS XML profile (default $APO_FASTDDS_PROFILE or the\n"
      << "                  compiled-in loopback profile)\n"
      << "  --config FILE   the service's JSON parameters (default: built-in defaults)\n";
}

}  // namespace

StopOnSignals::StopOnSignals() {
  sigemptyset(&set_);
  sigaddset(&set_, SIGINT);
  sigaddset(&set_, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set_, nullptr);
}

StopOnSignals::~StopOnSignals() {
  if (thread_.joinable()) {
    done_ = true;
    pthread_kill(thread_.native_handle(), SIGTERM);
    thread_.join();
  }
}

void StopOnSignals::start(Loop& loop) {
  thread_ = std::thread([this, &loop] {
    int signal = 0;
    sigwait(&set_, &signal);
    if (!done_) {
      std::cerr << "[info] " << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ": stopping\n";
      loop.stop();
    }
  });
}

StatusReporter::StatusReporter(Participant& participant, const ServiceInfo& info,
                               std::chrono::milliseconds period, Loop& loop)
    : participant_(participant),
      info_(info),
      writer_(participant, kStatus),
      host_(host_name()),
      pid_(static_cast<int>(getpid())),
      start_(std::chrono::steady_clock::now()) {
  loop.every(period, [this] {
    const Health::Snapshot s = participant_.health().snapshot();
    const bool recent_error =
        s.last_error_stamp_ns != 0 && now_ns() - s.last_error_stamp_ns < kDegradedWindowNs;
    publish(recent_error ? msg::SERVICE_DEGRADED : msg::SERVICE_RUNNING);
  });
}

void StatusReporter::publish(msg::ServiceState state) {
  const Health::Snapshot s = participant_.health().snapshot();
  msg::ServiceStatus m;
  m.service(info_.name);
  m.host(host_);
  m.pid(pid_);
  m.header().stamp_ns(now_ns());
  m.header().sequence_number(++sequence_);
  m.implementation(info_.implementation);
  m.state(state);
  m.uptime_ns(static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::steady_clock::now() - start_)
                                             .count()));
  m.received(s.received);
  m.published(s.published);
  m.dropped_invalid(s.dropped_invalid);
  m.last_error(s.last_error.substr(0, msg::Limits::kMaxTextLength));
  m.last_error_stamp_ns(s.last_error_stamp_ns);
  writer_.write(m);
}

ServiceArgs parse_service_args(int argc, const char* const* argv) {
  ServiceArgs args;
  args.dds = dds_options_from_environment();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        throw std::invalid_argument(arg + " needs a value");
      }
      return argv[++i];
    };
    if (arg == "--domain") {
      args.dds.domain_id = parse_domain_id(value(), "--domain");
    } else if (arg == "--profile") {
      args.dds.profile_file = value();
    } else if (arg == "--config") {
      args.config_file = value();
    } else if (arg == "-h" || arg == "--help") {
      args.help = true;
    } else {
      throw std::invalid_argument("unknown argument '" + arg + "'");
    }
  }
  return args;
}

nlohmann::json load_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  }
  std::stringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": invalid JSON at byte " + std::to_string(e.byte) + ": " +
                             e.what());
  }
}

int service_main(int argc, char** argv, const ServiceInfo& info, const NodeFactory& make_node) {
  ServiceArgs args;
  try {
    args = parse_service_args(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "apo-" << info.name << ": " << e.what() << "\n";
    print_usage(info, std::cerr);
    return 2;
  }
  if (args.help) {
    print_usage(info, std::cout);
    return 0;
  }
  StopOnSignals signals;  // before any thread exists, so all inherit the blocked mask
  try {
    nlohmann::json config = nlohmann::json::object();
    std::string config_source = "(defaults)";
    if (args.config_file) {
      config = load_config_file(*args.config_file);
      config_source = *args.config_file;
    }
    Participant participant(info.name, args.dds);
    Loop loop(&participant.health());
    StatusReporter status(participant, info, kHeartbeatPeriod, loop);
    ServiceContext context(info, participant, loop, std::move(config), config_source);
    std::unique_ptr<Node> node = make_node(context);
    if (const auto interval = watchdog_interval()) {
      loop.every(*interval / 2, [] { notify_watchdog(); });
    }
    signals.start(loop);
    status.publish(msg::SERVICE_RUNNING);
    notify_ready();
    notify_status("running on domain " + std::to_string(participant.domain_id()));
    std::cerr << "[info] " << info.name << " running on domain " << participant.domain_id() << "\n";
    loop.run();
    notify_stopping();
    status.publish(msg::SERVICE_STOPPING);
    node.reset();
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "apo-" << info.name << ": error: " << e.what() << "\n";
    return 1;
  }
}

void report_recovery(const PersistentLedger& ledger, Health& health, std::string_view stage,
                     std::string_view done) {
  if (!ledger.load_error().empty()) {
    std::cerr << "[warn] " << stage << ": " << ledger.load_error() << "; starting fresh\n";
    health.record_error(ledger.load_error());
  } else if (ledger.ledger().size() > 0) {
    std::cerr << "[info] " << stage << ": " << ledger.ledger().size() << " segments " << done
              << " before the restart (" << ledger.file()->path().string() << "); they are not "
              << done << " or published again unless their inputs change\n";
  }
}

}  // namespace apo::dds

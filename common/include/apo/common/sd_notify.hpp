#pragma once

#include <chrono>
#include <optional>
#include <string_view>

// The client side of the systemd readiness protocol (sd_notify(3)), written by hand so that no
// service depends on libsystemd. The same protocol is served by `apo launch`, so a service
// reports readiness identically under systemd and under the launcher.

namespace apo {

/// Sends `state` (one or more newline-separated "KEY=VALUE" assignments, e.g. "READY=1") as one
/// datagram to the AF_UNIX socket named by $NOTIFY_SOCKET. A leading '@' in the address names
/// the abstract namespace. Returns false, doing nothing, when $NOTIFY_SOCKET is unset or empty,
/// and false when the address is invalid or the datagram could not be sent.
bool sd_notify_send(std::string_view state);

/// "READY=1": start-up is complete (participant created, readers and writers live).
bool notify_ready();

/// "STOPPING=1": shutdown has begun.
bool notify_stopping();

/// "STATUS=<text>": a one-line human-readable state. Newlines in `text` become spaces, because
/// a newline would start a new assignment.
bool notify_status(std::string_view text);

/// "WATCHDOG=1": keep-alive ping; send it at least every watchdog_interval() / 2.
bool notify_watchdog();

/// The watchdog timeout the supervisor expects pings within ($WATCHDOG_USEC), or nullopt when
/// no watchdog is armed: WATCHDOG_USEC unset, zero or malformed, or WATCHDOG_PID set to a pid
/// other than this process's.
std::optional<std::chrono::microseconds> watchdog_interval();

}  // namespace apo

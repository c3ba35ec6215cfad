#!/usr/bin/env bash
# No DDS traffic leaves loopback: two APO processes exchange samples inside a network namespace
# whose only non-loopback link (a veth with a default route, like a real uplink) leads to a second
# namespace, where tcpdump counts every UDP packet. With the default profile the count must be 0.
# A control run with Fast DDS's builtin transports must be seen on the link, which proves the
# capture would notice a leak. Needs root, ip netns and tcpdump; exits 77 (skipped) otherwise.
set -euo pipefail

bin=${APO_BIN_DIR:?run through ctest}
if [ "$(id -u)" != 0 ] || ! command -v tcpdump >/dev/null || ! ip netns list >/dev/null 2>&1; then
  echo "skipped: needs root, tcpdump and ip netns"
  exit 77
fi

id=$$
ns_a=apo-lo-a-$id
ns_b=apo-lo-b-$id
va=apova$((id % 100000))
vb=apovb$((id % 100000))
work=$(mktemp -d)
pids=()
domain=$((1 + id % 200))

cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  ip netns del "$ns_a" 2>/dev/null || true
  ip netns del "$ns_b" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

ip netns add "$ns_a"
ip netns add "$ns_b"
ip link add "$va" type veth peer name "$vb"
ip link set "$va" netns "$ns_a"
ip link set "$vb" netns "$ns_b"
ip -n "$ns_a" link set lo up
ip -n "$ns_a" addr add 10.213.0.1/24 dev "$va"
ip -n "$ns_a" link set "$va" up
ip -n "$ns_a" route add default via 10.213.0.2 dev "$va"
ip -n "$ns_b" addr add 10.213.0.2/24 dev "$vb"
ip -n "$ns_b" link set "$vb" up

# Starts tcpdump on the far end; waits until it listens.
start_capture() {
  local file=$1
  ip netns exec "$ns_b" tcpdump -i "$vb" -n -U -w "$file" udp 2>"$file.log" &
  pids+=($!)
  for _ in $(seq 100); do
    grep -q "listening on" "$file.log" 2>/dev/null && return 0
    sleep 0.05
  done
  echo "tcpdump did not start: $(cat "$file.log")"
  exit 1
}
stop_capture() {
  kill "${pids[-1]}" 2>/dev/null || true
  wait "${pids[-1]}" 2>/dev/null || true
  unset 'pids[-1]'
}
packets() { tcpdump -n -r "$1" 2>/dev/null | wc -l; }

sample='{"segment_id":1,"header":{"segment_id":1,"frame_id":"camera"},"kind":"task_started"}'

# 1. The default profile: samples flow, nothing on the link.
start_capture "$work/default.pcap"
ip netns exec "$ns_a" env APO_DOMAIN_ID=$domain "$bin/apo" topic echo apo/segment/event \
  --count 5 --timeout 30 >"$work/echo.out" 2>"$work/echo.err" &
echo_pid=$!
pids+=($echo_pid)
ip netns exec "$ns_a" env APO_DOMAIN_ID=$domain "$bin/apo" topic pub apo/segment/event "$sample" \
  --rate 10 >/dev/null 2>"$work/pub.err" &
pids+=($!)
if ! wait "$echo_pid"; then
  echo "FAIL: the samples did not arrive inside the namespace"
  cat "$work/echo.err" "$work/pub.err"
  exit 1
fi
kill "${pids[-1]}"; wait "${pids[-1]}" 2>/dev/null || true; unset 'pids[-1]'; unset 'pids[-1]'
sleep 1  # let any late discovery announcement reach the capture
stop_capture
received=$(wc -l <"$work/echo.out")
leaked=$(packets "$work/default.pcap")
echo "default profile: $received samples received inside the namespace, $leaked UDP packets on the link"

# 2. Control: Fast DDS's builtin transports multicast discovery on every interface.
cat >"$work/builtin.xml" <<'XML'
<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="builtin" is_default_profile="true"><rtps/></participant>
</profiles>
XML
start_capture "$work/builtin.pcap"
ip netns exec "$ns_a" env APO_DOMAIN_ID=$domain APO_ALLOW_BUILTIN_TRANSPORTS=1 \
  "$bin/apo" topic list --profile "$work/builtin.xml" --wait 2 >/dev/null 2>&1 || true
sleep 0.5
stop_capture
control=$(packets "$work/builtin.pcap")
echo "control (builtin transports): $control UDP packets on the link"

[ "$received" -ge 5 ] || { echo "FAIL: expected 5 samples, got $received"; exit 1; }
[ "$control" -gt 0 ] || { echo "FAIL: the capture saw nothing even from the builtin transports"; exit 1; }
[ "$leaked" -eq 0 ] || { echo "FAIL: $leaked packets left loopback"; tcpdump -n -r "$work/default.pcap" | head; exit 1; }
echo "PASS"

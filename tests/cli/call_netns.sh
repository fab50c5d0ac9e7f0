#!/bin/bash
# A call across a real link: two network namespaces joined by a veth pair,
# the link shaped by Linux traffic control — tbf at 4800 bit/s each way, and
# netem for delay and loss where the kernel has it; where it does not, the
# delay and loss come from parke-relay running in the receiver's namespace.
# The receiver must show one frame per sent frame, most of them decoded.
# Skips (exit 0 with a message) when namespaces cannot be made (not root, no
# ip/tc, a container without CAP_NET_ADMIN).
# usage: call_netns.sh BINDIR   (env PARKE_SOURCE_DIR: the source tree)
set -u
bin=$1
tmp=$(mktemp -d)
id=$$
a=pka$id b=pkb$id
va=pva$id vb=pvb$id
cleanup() {
    [ -n "${rx:-}" ] && kill "$rx" 2>/dev/null
    [ -n "${relay:-}" ] && kill "$relay" 2>/dev/null
    ip netns del "$a" 2>/dev/null
    ip netns del "$b" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
skip() { echo "SKIP: $*"; exit 0; }
fail() { echo "FAIL: $*"; exit 1; }

command -v ip >/dev/null && command -v tc >/dev/null || skip "no ip/tc"
ip netns add "$a" 2>/dev/null || skip "cannot create network namespaces (ip netns add failed)"
ip netns add "$b" 2>/dev/null || skip "cannot create a second namespace"
ip link add "$va" netns "$a" type veth peer name "$vb" netns "$b" 2>/dev/null ||
    skip "cannot create a veth pair"
ip -n "$a" addr add 10.201.0.1/24 dev "$va" && ip -n "$b" addr add 10.201.0.2/24 dev "$vb" ||
    fail "addresses"
ip -n "$a" link set "$va" up && ip -n "$b" link set "$vb" up && ip -n "$a" link set lo up &&
    ip -n "$b" link set lo up || fail "links up"

# the rate: tbf on both ends (burst: one full packet plus headers)
for ns in "$a:$va" "$b:$vb"; do
    ip netns exec "${ns%%:*}" tc qdisc add dev "${ns##*:}" root tbf rate 4800bit burst 1600 \
        latency 4s || skip "tc tbf not available"
done
# delay and loss: netem under tbf where the kernel has it, else parke's relay
port=5000
if ip netns exec "$a" tc qdisc add dev "$va" parent 1:1 handle 10: netem delay 150ms loss 10% \
        2>/dev/null; then
    echo "netem: delay and loss in the kernel"
    target=udp://10.201.0.2:$port
else
    echo "no netem in this kernel: delay and loss from parke-relay in the receiver's namespace"
    ip netns exec "$b" "$bin/parke-relay" --listen udp://10.201.0.2:6000 \
        --to udp://127.0.0.1:$port --channel delay=150ms,loss=10%,seed=7 --idle 4 \
        2>"$tmp/relay" &
    relay=$!
    target=udp://10.201.0.2:6000
fi
ip netns exec "$a" ip route get 10.201.0.2 >/dev/null 2>&1 || fail "no route between the namespaces"

for i in $(seq 0 249); do
    echo "yaw=$(( (i % 40) - 20 )) pitch=$(( (i % 16) - 8 )) AU26=0.$(( i % 10 ))"
done > "$tmp/s.txt"
listen=udp://127.0.0.1:$port
[ -z "${relay:-}" ] && listen=udp://10.201.0.2:$port
ip netns exec "$b" "$bin/parke-call" --listen "$listen" -o "$tmp/rx.y4m" --frames 250 --idle 3 \
    --summary >"$tmp/rx" 2>"$tmp/rxerr" &
rx=$!
sleep 0.5
# the sender knows nothing of the link but its rate: a small keyframe, paced copies
ip netns exec "$a" timeout 60 "$bin/parke-call" --testface --size 128x96 --script "$tmp/s.txt" \
    --connect "$target" --texture-bytes 400 --copy-rate 1200 --summary >"$tmp/tx" 2>"$tmp/txerr" ||
    fail "sender: $(tail -1 "$tmp/txerr")"
wait $rx || fail "receiver: $(tr '\r' '\n' < "$tmp/rxerr" | tail -2)"
rx=
[ -n "${relay:-}" ] && { wait $relay; relay=; cat "$tmp/relay"; }
tr '\r' '\n' < "$tmp/rxerr" | tail -4
cat "$tmp/rx"
value() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" "$tmp/rx" | head -n 1; }
[ "$(value frames_shown)" = 250 ] || fail "$(value frames_shown) frames shown, not 250"
[ "$(value decoded)" -gt 100 ] || fail "only $(value decoded) frames decoded"
kbps=$(sed -n 's/.* kbps=\([^ ]*\).*/\1/p' "$tmp/tx")
echo "call_netns: passed (sender $kbps kbit/s through a 4.8 kbit/s tbf link)"

#!/bin/bash
# parke-call: a call in one process (one output frame per sent frame, also
# at 10 % loss), the two ends as processes over UDP and TCP on loopback with
# loss, reordering and duplication, the same through parke-relay, a flood of
# garbage datagrams at the receiver, a sender that disappears, usage errors.
# usage: call.sh BINDIR   (env PARKE_SOURCE_DIR: the source tree)
set -u
bin=$1
src=${PARKE_SOURCE_DIR:-$(dirname "$0")/../..}
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
call=$bin/parke-call

# frames in a 4:2:0 y4m file, from its size and header
y4m_frames() {
    local hdr w h size
    hdr=$(head -c 200 "$1" | head -n 1)
    w=$(sed -n 's/.* W\([0-9]*\).*/\1/p' <<<"$hdr")
    h=$(sed -n 's/.* H\([0-9]*\).*/\1/p' <<<"$hdr")
    size=$(stat -c %s "$1")
    echo $(( (size - ${#hdr} - 1) / (6 + w * h + 2 * ((w + 1) / 2) * ((h + 1) / 2)) ))
}
# value KEY FILE: from the summary line
value() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" "$2" | head -n 1; }

# a 4 s script
for i in $(seq 0 99); do
    echo "yaw=$(( (i % 20) - 10 )) pitch=$(( (i % 8) - 4 )) AU26=0.$(( i % 10 ))"
done > "$tmp/s.txt"
face="--testface --size 128x96 --script $tmp/s.txt"
# 8 s for the relay at 10 % loss: a lost setup fragment can cost 2-3 s of a call
cat "$tmp/s.txt" "$tmp/s.txt" > "$tmp/s8.txt"

"$call" --help | grep -q -- '--channel' || fail "--help"
"$call" 2>/dev/null; [ $? = 2 ] || fail "no arguments: not exit 2"
"$call" $face --listen udp://127.0.0.1:1 -o x.y4m 2>/dev/null; [ $? = 2 ] || fail "source with --listen"
"$call" $face --channel loss=200% -o "$tmp/x.y4m" 2>/dev/null; [ $? = 1 ] || fail "bad channel accepted"
"$call" $face --channel colour=red -o "$tmp/x.y4m" 2>"$tmp/err"; grep -q 'bad setting' "$tmp/err" || fail "bad channel key: no reason"
"$call" --listen udp://999.0.0.1:5 -o "$tmp/x.y4m" 2>/dev/null; [ $? = 1 ] || fail "bad address"

# in one process
for loss in 0 10%; do
    "$call" $face --channel "rate=4800,delay=150ms,loss=$loss,seed=2" -o "$tmp/in.y4m" --summary \
        >"$tmp/sum" 2>"$tmp/err" || fail "in-process call at loss $loss: $(tail -1 "$tmp/err")"
    [ "$(y4m_frames "$tmp/in.y4m")" = 100 ] || fail "loss $loss: $(y4m_frames "$tmp/in.y4m") frames, not 100"
    grep -q 'time to first frame' "$tmp/err" || fail "no summary on stderr"
    [ "$(value decoded "$tmp/sum")" -gt 0 ] || fail "loss $loss: nothing decoded"
done
[ "$(value concealed "$tmp/sum")" -gt 0 ] || fail "10 % loss: nothing concealed?"
"$call" $face --channel rate=9600 -o "$tmp/p%03d.png" --quiet || fail "PNG output"
[ -f "$tmp/p099.png" ] && [ ! -f "$tmp/p100.png" ] || fail "PNG output: not 100 pictures"

# two processes on loopback
port=$(( 42000 + RANDOM % 10000 ))
for proto in udp tcp; do
    port=$((port + 1))
    "$call" --listen $proto://127.0.0.1:$port -o "$tmp/rx.y4m" --frames 100 --idle 2 --summary \
        >"$tmp/rx" 2>"$tmp/rxerr" &
    rx=$!; pids+=($rx)
    sleep 0.3
    "$call" $face --connect $proto://127.0.0.1:$port \
        --channel rate=9600,delay=80ms,jitter=40ms,reorder,loss=5%,dup=5%,seed=3 --quiet ||
        fail "$proto sender"
    wait $rx || fail "$proto receiver: $(tail -1 "$tmp/rxerr")"
    [ "$(y4m_frames "$tmp/rx.y4m")" = 100 ] || fail "$proto: $(y4m_frames "$tmp/rx.y4m") frames, not 100"
    [ "$(value decoded "$tmp/rx")" -gt 20 ] || fail "$proto: $(value decoded "$tmp/rx") decoded"
done

# through the relay, with a flood of garbage at the receiver's port
port=$((port + 1)); rport=$((port + 1))
"$call" --listen udp://127.0.0.1:$port -o "$tmp/rx.y4m" --frames 200 --idle 2 --summary \
    >"$tmp/rx" 2>"$tmp/rxerr" &
rx=$!; pids+=($rx)
"$bin/parke-relay" --listen udp://127.0.0.1:$rport --to udp://127.0.0.1:$port \
    --channel rate=9600,delay=100ms,loss=10%,seed=5 --idle 3 2>"$tmp/relay" &
relay=$!; pids+=($relay)
sleep 0.3
( for i in $(seq 1 200); do head -c $(( (i * 37) % 1400 + 1 )) /dev/urandom; done \
    > /dev/udp/127.0.0.1/$port ) 2>/dev/null &
"$call" --testface --size 128x96 --script "$tmp/s8.txt" --connect udp://127.0.0.1:$rport --texture-bytes 500 --copy-rate 2400 --quiet ||
    fail "sender through the relay"
wait $rx || fail "receiver behind the relay: $(tail -1 "$tmp/rxerr")"
wait $relay
grep -q 'forward' "$tmp/relay" || fail "relay statistics"
[ "$(y4m_frames "$tmp/rx.y4m")" = 200 ] || fail "relay: $(y4m_frames "$tmp/rx.y4m") frames"
# (at 10 % loss a lost setup fragment costs seconds: 49 and 54 of 200 decoded in two runs here)
[ "$(value decoded "$tmp/rx")" -gt 40 ] || fail "relay: $(value decoded "$tmp/rx") decoded"
[ "$(value recoveries "$tmp/rx")" -ge 1 ] || fail "relay: no recovery through the back path"

# the sender disappears in the middle: the receiver ends by itself
port=$((port + 2))
"$call" --listen udp://127.0.0.1:$port -o "$tmp/rx.y4m" --idle 1 --quiet 2>"$tmp/rxerr" &
rx=$!; pids+=($rx)
sleep 0.3
"$call" $face --connect udp://127.0.0.1:$port 2>"$tmp/txerr" &
tx=$!; pids+=($tx)
for i in $(seq 1 100); do     # until it has sent a second's worth of frames
    tr '\r' '\n' < "$tmp/txerr" | grep -q 'sent [1-9][0-9]* frames' && break
    sleep 0.1
done
sleep 1; kill -9 $tx 2>/dev/null; wait $tx 2>/dev/null
wait $rx; rc=$?
[ $rc = 0 ] || fail "receiver after the sender vanished: exit $rc: $(tail -1 "$tmp/rxerr")"
[ "$(y4m_frames "$tmp/rx.y4m")" -gt 0 ] || fail "receiver after the sender vanished: no frames"

# a receiver that gets nothing gives up
"$call" --listen udp://127.0.0.1:$((port + 1)) -o "$tmp/none.y4m" --wait 0.5 2>/dev/null
[ $? = 1 ] || fail "a receiver without a sender: not exit 1"
[ ! -e "$tmp/none.y4m" ] || fail "a receiver without a sender left an output"

[ $fails = 0 ] && echo "call: all passed"
exit $((fails > 0))

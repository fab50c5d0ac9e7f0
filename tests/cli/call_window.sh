#!/bin/bash
# parke-call --window: with SDL2 built in, the window opens (SDL's dummy
# video driver: no display needed) and shows one picture per received frame;
# built without SDL2, --window fails at once with a reason.
# usage: call_window.sh BINDIR
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
call=$bin/parke-call

for i in $(seq 0 49); do echo "yaw=$(( (i % 20) - 10 )) AU26=0.$(( i % 10 ))"; done > "$tmp/s.txt"
face="--testface --size 128x96 --script $tmp/s.txt"

SDL_VIDEODRIVER=dummy timeout 120 "$call" $face --window --channel rate=9600,delay=50ms \
    -o "$tmp/r.y4m" --summary >"$tmp/out" 2>"$tmp/err"
rc=$?
if grep -q 'built without SDL2' "$tmp/err"; then
    [ $rc = 2 ] || fail "without SDL2: exit $rc, not 2"
    [ ! -e "$tmp/r.y4m" ] || fail "without SDL2: an output file was written"
    echo "parke-call has no window support here (built without SDL2): checked its error"
else
    [ $rc = 0 ] || { fail "--window call: exit $rc"; cat "$tmp/err"; }
    shown=$(sed -n 's/.*window: \([0-9]*\) frames shown.*/\1/p' "$tmp/err")
    decoded=$(sed -n 's/.* decoded=\([0-9]*\).*/\1/p' "$tmp/out")
    [ -n "$shown" ] && [ "$shown" -gt 0 ] || fail "the window showed no frames"
    [ "$shown" = "$decoded" ] || fail "window showed $shown frames, receiver had $decoded"
    # --window alone (no -o) is a complete call too
    SDL_VIDEODRIVER=dummy timeout 120 "$call" $face --window 2>"$tmp/err2" || fail "--window without -o"
    grep -q 'window: 50 frames shown' "$tmp/err2" || fail "--window without -o: not 50 frames"
fi
SDL_VIDEODRIVER=dummy "$call" $face --window --connect udp://127.0.0.1:9 2>/dev/null
[ $? = 2 ] || fail "--window with --connect accepted"
[ $fails = 0 ] && echo "call_window: all passed"
exit $fails

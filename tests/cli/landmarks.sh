#!/bin/bash
# parke-landmarks: error exits (one line, non-zero, no crash) and the outputs.
# usage: landmarks.sh BINDIR   (env PARKE_SHARED_DATA: the shared clips/photos)
set -u
bin=$1/parke-landmarks
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
model=/usr/share/dlib/shape_predictor_68_face_landmarks.dat
lbp=/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml

fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# expect RC ARGS...: the exit status is RC; on failure stderr is one line
expect() {
    local want=$1; shift
    "$bin" "$@" >"$tmp/out" 2>"$tmp/err"
    local rc=$?
    [ "$rc" = "$want" ] || fail "'$*': exit $rc, want $want ($(cat "$tmp/err"))"
    if [ "$want" != 0 ] && [ "$(wc -l <"$tmp/err")" -lt 1 ]; then
        fail "'$*': no message on stderr"
    fi
    [ "$rc" -lt 128 ] || fail "'$*': killed by a signal"
}

expect 0 --help
grep -q -- '--pts' "$tmp/out" || fail "--help does not document --pts"
expect 1
expect 1 --bogus x.png
expect 1 --box 1,2 x.png
expect 1 --min-face -3 x.png

if [ ! -r "$model" ] || [ ! -r "$lbp" ]; then
    echo "skipped the model tests: install the Debian packages libdlib-data and opencv-data"
    exit $((fails > 0))
fi

printf 'P5\n1 1\n255\n\200' >"$tmp/one.pgm"
printf 'P5\n0 0\n255\n' >"$tmp/zero.pgm"
head -c 4000 "$model" >"$tmp/trunc.dat"
head -c 3000 "$lbp" >"$tmp/trunc.xml"
expect 1 "$tmp/missing.png"
expect 1 "$tmp/zero.pgm"
expect 2 "$tmp/one.pgm"
grep -q "no face" "$tmp/err" || fail "1x1: no 'no face' message"
expect 1 --landmark-model "$tmp/trunc.dat" "$tmp/one.pgm"
grep -q "offset" "$tmp/err" || fail "truncated model: no byte offset in '$(cat "$tmp/err")'"
[ "$(wc -l <"$tmp/err")" = 1 ] || fail "truncated model: more than one line"
expect 1 --landmark-model "$tmp/none.dat" "$tmp/one.pgm"
expect 1 --cascade "$tmp/trunc.xml" "$tmp/one.pgm"
expect 0 --box 0,0,0.5,0.5 --json "$tmp/one.pgm"

data=${PARKE_SHARED_DATA:-}
if [ -z "$data" ] || [ ! -r "$data/images/astronaut.png" ]; then
    echo "skipped the photo tests: ../shared/data not found"
    exit $((fails > 0))
fi
expect 0 --json --pts --overlay "$tmp/astro.png" "$data/images/astronaut.png"
python3 - "$tmp/out" <<'PY' || fail "astronaut --json"
import json, sys
d = json.loads(open(sys.argv[1]).readline())
f = d["faces"][0]
assert d["width"] == 512 and d["face_count"] == 1 and len(f["points"]) == 68
x, y, w, h = f["box"]
assert abs(x - 188) <= 2 and abs(y - 86) <= 2 and abs(w - 73) <= 2, f["box"]
l, t, r, b = f["fit_box"]
assert abs(l - 175) < 3 and abs(t - 71) < 3 and abs(r - 274) < 3, f["fit_box"]
PY
[ -s "$tmp/astro.png" ] || fail "no overlay"
[ "$(head -3 "$tmp/astro.pts" | tr '\n' ' ')" = "version: 1 n_points: 68 { " ] || fail "pts header"
[ "$(wc -l <"$tmp/astro.pts")" = 72 ] || fail "pts length"
if command -v ffmpeg >/dev/null; then
    ffmpeg -loglevel error -i "$data/video/grid_bbaf2n.mpg" -frames:v 3 -f yuv4mpegpipe - |
        "$bin" --json --track --filter - >"$tmp/y4m" 2>"$tmp/err" || fail "y4m on stdin: $(cat "$tmp/err")"
    [ "$(grep -c '"points"' "$tmp/y4m")" = 3 ] || fail "y4m on stdin: want 3 frames with a face"
fi
exit $((fails > 0))

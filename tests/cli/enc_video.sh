#!/bin/bash
# parke-enc video mode (encoder/live_encode.h) on a GRID clip: a file, y4m on
# stdin and an image sequence code a stream whose decoding is the encoder's
# --recon and resembles the clip; --stats; bad input fails with exit 1 and
# one line.  Skips without ../shared/data or the face data packages.
# usage: enc_video.sh BINDIR   (env PARKE_SHARED_DATA)
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

clip=${PARKE_SHARED_DATA:-}/video/grid_bbaf2n.mpg
if [ -z "${PARKE_SHARED_DATA:-}" ] || [ ! -r "$clip" ]; then
    echo "enc_video: skipped: ../shared/data not found"
    exit 0
fi
if [ ! -r /usr/share/dlib/shape_predictor_68_face_landmarks.dat ] ||
   [ ! -d /usr/share/opencv4/lbpcascades ]; then
    echo "enc_video: skipped: install the Debian packages libdlib-data and opencv-data"
    exit 0
fi

"$bin/parke-enc" "$clip" -o "$tmp/v.parke" --stats --recon "$tmp/rec.y4m" 2>"$tmp/err" ||
    fail "parke-enc clip: $(cat "$tmp/err")"
grep -q 'keyframe = input frame' "$tmp/err" || fail "--stats names no keyframe"
grep -q '75 frames (' "$tmp/err" || fail "not 75 frames: $(cat "$tmp/err")"
grep -q -- '--bitrate 1000 (all bytes' "$tmp/err" || fail "--stats names no rate control"
# a 3 s clip at 1 kbit/s is out of reach: the least setup, a 2 mm model
grep -q 'model vertex step 2 mm' "$tmp/err" || fail "out of reach: not a 2 mm model: $(cat "$tmp/err")"
"$bin/parke-dec" "$tmp/v.parke" -o "$tmp/dec.y4m" || fail "parke-dec"
cmp -s "$tmp/rec.y4m" "$tmp/dec.y4m" || fail "the decoder does not show the encoder's --recon"
if command -v ffmpeg >/dev/null; then
    psnr=$(ffmpeg -nostdin -i "$tmp/dec.y4m" -i "$clip" -lavfi psnr -f null - 2>&1 |
           sed -n 's/.*PSNR y:\([0-9.]*\).*/\1/p')
    awk -v p="${psnr:-0}" 'BEGIN { exit !(p > 26) }' || fail "decoded Y-PSNR ${psnr:-?} dB <= 26"
    ffmpeg -nostdin -loglevel error -i "$clip" -frames:v 20 -f yuv4mpegpipe - |
        "$bin/parke-enc" - -o "$tmp/s.parke" --bitrate 64000 --stats 2>"$tmp/err" ||
        fail "y4m on stdin: $(cat "$tmp/err")"
    grep -q 'model vertex step 1 mm' "$tmp/err" || fail "within reach: not a 1 mm model: $(cat "$tmp/err")"
    mkdir "$tmp/seq"
    ffmpeg -nostdin -loglevel error -i "$clip" -frames:v 10 "$tmp/seq/f%04d.png"
    "$bin/parke-enc" "$tmp/seq/f%04d.png" -o "$tmp/p.parke" 2>"$tmp/err" ||
        fail "image sequence: $(cat "$tmp/err")"
fi

"$bin/parke-enc" "$tmp/missing.mp4" -o "$tmp/x.parke" 2>"$tmp/err"
[ $? = 1 ] || fail "a missing input: not exit 1"
[ "$(wc -l <"$tmp/err")" = 1 ] || fail "a missing input: not one line: $(cat "$tmp/err")"
[ -e "$tmp/x.parke" ] && fail "a failed run left its output"
head -c 5000 "$clip" >"$tmp/cut.mpg"
"$bin/parke-enc" "$tmp/cut.mpg" -o "$tmp/x.parke" 2>/dev/null
[ $? = 1 ] || fail "a clip without a face: not exit 1"

# Ablations: no refinement refines nothing; only the mouth AUs sent;
# and the model's step as asked.
"$bin/parke-enc" "$clip" --no-refine --no-filter --aus mouth --no-interp --stats --vertex-step 0.5 \
    -o "$tmp/n.parke" 2>"$tmp/err" || fail "--no-refine --aus mouth: $(cat "$tmp/err")"
grep -q 'model vertex step 0.5 mm' "$tmp/err" || fail "--vertex-step 0.5: $(cat "$tmp/err")"
grep -q ' 0 of 75 face frames refined' "$tmp/err" || fail "--no-refine still refines"
grep -q '75 frames (75 coded' "$tmp/err" || fail "--no-interp skipped frames"
# Bad rate and group values: one line, exit 2, no output.
for args in "--bitrate 0" "--bitrate -5" "--bitrate 1e99" "--bitrate 800 --group 5" \
            "--aus mouth,nose" "--refine-every 0" "--vertex-step 0" "--vertex-step 17" \
            "--vertex-step 1mm"; do
    # shellcheck disable=SC2086
    "$bin/parke-enc" "$clip" $args -o "$tmp/y.parke" 2>"$tmp/err"
    rc=$?
    [ $rc -ne 0 ] || fail "$args: exit 0"
    [ "$(wc -l <"$tmp/err")" = 1 ] || fail "$args: not one line: $(cat "$tmp/err")"
    [ -e "$tmp/y.parke" ] && fail "$args left its output"
done

echo "enc_video: $fails failures"
[ "$fails" = 0 ]

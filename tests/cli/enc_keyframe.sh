#!/bin/bash
# Keyframes during the stream and frames without a face (docs/live-encoder.md
# "Keyframes"): two GRID speakers back to back give exactly 2 keyframes, one
# decoded frame per input frame, the encoder's --recon across the change, and
# a second half within 3 dB Y-PSNR of coding that speaker alone; a clip whose
# first 10 frames are black decodes to as many frames as it has; a clip with
# no face at all fails with one line and no output.  Skips without
# ../shared/data, the face data packages or ffmpeg.
# usage: enc_keyframe.sh BINDIR   (env PARKE_SHARED_DATA)
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

a=${PARKE_SHARED_DATA:-}/video/grid_bbaf2n.mpg
b=${PARKE_SHARED_DATA:-}/video/grid_lrwp9a.mpg
if [ -z "${PARKE_SHARED_DATA:-}" ] || [ ! -r "$a" ] || [ ! -r "$b" ]; then
    echo "enc_keyframe: skipped: ../shared/data not found"
    exit 0
fi
if [ ! -r /usr/share/dlib/shape_predictor_68_face_landmarks.dat ] ||
   [ ! -d /usr/share/opencv4/lbpcascades ]; then
    echo "enc_keyframe: skipped: install the Debian packages libdlib-data and opencv-data"
    exit 0
fi
if ! command -v ffmpeg >/dev/null; then
    echo "enc_keyframe: skipped: no ffmpeg to build the clips"
    exit 0
fi

# Manual writer settings: the same coding for the joined clip and the clip alone
# (no refinement: it is not what is tested here, and it is the slow part under ASan).
opts="--group 10 --absolute-interval 50 --no-refine"
frames() { "$bin/parke-dec" "$1" --md5 | grep -c '^frame'; }
# Y-PSNR of decoded frames FIRST.. against a clip
psnr() {
    ffmpeg -nostdin -i "$1" -i "$2" -lavfi \
        "[0:v]trim=start_frame=$3,setpts=PTS-STARTPTS[d];[d][1:v]psnr" -f null - 2>&1 |
        sed -n 's/.*PSNR y:\([0-9.]*\).*/\1/p'
}

ffmpeg -nostdin -loglevel error -i "$a" -i "$b" -filter_complex "[0:v][1:v]concat=n=2:v=1[v]" \
    -map "[v]" -f yuv4mpegpipe "$tmp/two.y4m"
# shellcheck disable=SC2086
"$bin/parke-enc" "$tmp/two.y4m" $opts --stats --recon "$tmp/rec.y4m" -o "$tmp/two.parke" \
    2>"$tmp/err" || fail "parke-enc two speakers: $(cat "$tmp/err")"
grep -q '2 keyframes sent' "$tmp/err" || fail "two speakers: not 2 keyframes: $(grep keyframes "$tmp/err")"
n=$(frames "$tmp/two.parke")
[ "$n" = 150 ] || fail "two speakers: $n decoded frames, not 150"
"$bin/parke-dec" "$tmp/two.parke" -o "$tmp/dec.y4m" || fail "parke-dec two speakers"
cmp -s "$tmp/rec.y4m" "$tmp/dec.y4m" || fail "--recon differs from parke-dec across the keyframe change"
# shellcheck disable=SC2086
"$bin/parke-enc" "$b" $opts -o "$tmp/alone.parke" 2>"$tmp/err" || fail "parke-enc alone: $(cat "$tmp/err")"
"$bin/parke-dec" "$tmp/alone.parke" -o "$tmp/alone.y4m" || fail "parke-dec alone"
p2=$(psnr "$tmp/dec.y4m" "$b" 75)
p1=$(psnr "$tmp/alone.y4m" "$b" 0)
echo "enc_keyframe: second speaker Y-PSNR ${p2:-?} dB after the change, ${p1:-?} dB alone"
awk -v a="${p2:-0}" -v b="${p1:-99}" 'BEGIN { exit !(a > b - 3 && a > 20) }' ||
    fail "second speaker Y-PSNR ${p2:-?} dB, alone ${p1:-?} dB"

# The first 10 frames black: as many decoded frames as input frames.
ffmpeg -nostdin -loglevel error -f lavfi -i "color=black:s=360x288:r=25:d=0.4" -i "$a" \
    -filter_complex "[0:v]format=yuv420p[k];[k][1:v]concat=n=2:v=1[v]" -map "[v]" \
    -f yuv4mpegpipe "$tmp/black.y4m"
"$bin/parke-enc" "$tmp/black.y4m" --no-refine --stats --recon "$tmp/brec.y4m" -o "$tmp/black.parke" \
    2>"$tmp/err" || fail "parke-enc black start: $(cat "$tmp/err")"
grep -q '10 frames before the first face' "$tmp/err" || fail "black start: not 10 frames before the face"
n=$(frames "$tmp/black.parke")
[ "$n" = 85 ] || fail "black start: $n decoded frames, not 85"
"$bin/parke-dec" "$tmp/black.parke" -o "$tmp/bdec.y4m" || fail "parke-dec black start"
cmp -s "$tmp/brec.y4m" "$tmp/bdec.y4m" || fail "black start: --recon differs from parke-dec"

# No face at all: exit 1, one line, no output.
ffmpeg -nostdin -loglevel error -f lavfi -i "color=gray:s=360x288:r=25:d=1" -pix_fmt yuv420p \
    -f yuv4mpegpipe "$tmp/none.y4m"
"$bin/parke-enc" "$tmp/none.y4m" -o "$tmp/none.parke" 2>"$tmp/err"
[ $? = 1 ] || fail "no face: not exit 1"
[ "$(wc -l <"$tmp/err")" = 1 ] && grep -q 'no face in 25 frames' "$tmp/err" ||
    fail "no face: not one line naming it: $(cat "$tmp/err")"
[ -e "$tmp/none.parke" ] && fail "no face: an output was left"

echo "enc_keyframe: $fails failures"
[ "$fails" = 0 ]

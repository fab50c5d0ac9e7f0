#!/bin/bash
# parke-enc --camera (encoder/camera.h through media.h): a device that does
# not exist and one that is not a capture device fail with one line and a
# non-zero exit, without leaving an output file; with a /dev/video* present,
# two seconds of capture code a stream parke-dec decodes (skipped with a
# message when there is no camera, as on the build machines).
# usage: camera.sh BINDIR
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

if [ ! -r /usr/share/dlib/shape_predictor_68_face_landmarks.dat ] ||
   [ ! -d /usr/share/opencv4/lbpcascades ]; then
    echo "camera: skipped: install the Debian packages libdlib-data and opencv-data"
    exit 0
fi

bad() {   # DEVICE WHAT: fails, exit != 0, one line naming the device
    "$bin/parke-enc" --camera "$1" -o "$tmp/c.parke" 2>"$tmp/err"
    rc=$?
    [ $rc -ne 0 ] || fail "--camera $1 exits 0"
    [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "--camera $1: not one line: $(cat "$tmp/err")"
    grep -q "$1: $2" "$tmp/err" || fail "--camera $1: says '$(cat "$tmp/err")', not '$2'"
    [ ! -e "$tmp/c.parke" ] || fail "--camera $1 left an output file"
}
[ -e /dev/video99 ] || bad /dev/video99 "no such device"
bad /dev/null "not a video capture device"
bad "$tmp" "not a video capture device"

cams=(/dev/video*)
if [ ! -e "${cams[0]}" ]; then
    echo "camera: capture test skipped: no /dev/video* on this machine"
else
    timeout -s INT 2 "$bin/parke-enc" --camera "${cams[0]}" --size 320x240 -o "$tmp/cam.parke" \
        2>"$tmp/err"
    rc=$?
    if [ $rc -eq 0 ]; then
        "$bin/parke-dec" "$tmp/cam.parke" -o "$tmp/cam.y4m" || fail "parke-dec of the capture"
    elif grep -q "no face" "$tmp/err"; then
        echo "camera: ${cams[0]} captured, but no face in front of it"
    else
        fail "capture from ${cams[0]}: $(cat "$tmp/err")"
    fi
fi

[ $fails -eq 0 ] && echo "camera: all passed"
[ $fails -eq 0 ]

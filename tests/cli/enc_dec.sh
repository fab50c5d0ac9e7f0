#!/bin/bash
# parke-enc and parke-dec together on the test face: the encoder's --recon is
# exactly what the decoder shows; outputs (y4m file, stdout, PNG pattern),
# --md5 / --verify, usage errors.
# usage: enc_dec.sh BINDIR   (env PARKE_SOURCE_DIR: the source tree)
set -u
bin=$1
src=${PARKE_SOURCE_DIR:-$(dirname "$0")/../..}
script=$src/tests/conformance/face_lost.txt
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

"$bin/parke-enc" --help | grep -q -- '--texture-bytes' || fail "parke-enc --help"
"$bin/parke-dec" --help | grep -q -- '--verify' || fail "parke-dec --help"
"$bin/parke-enc" --testface 2>/dev/null; [ $? = 2 ] || fail "parke-enc without --script/-o: not exit 2"
"$bin/parke-dec" 2>/dev/null; [ $? = 2 ] || fail "parke-dec without input: not exit 2"
"$bin/parke-dec" x.parke -o out.bmp 2>/dev/null; [ $? = 2 ] || fail "parke-dec -o out.bmp: not exit 2"
"$bin/parke-enc" --testface --script "$script" --group 65 -o "$tmp/x.parke" 2>/dev/null
[ $? = 2 ] || fail "--group 65 accepted"

for tex in av1 png; do
    "$bin/parke-enc" --testface --size 128x96 --texture $tex --script "$script" --group 5 \
        --code-every 2 -o "$tmp/s.parke" --recon "$tmp/recon.y4m" --stats 2>"$tmp/err" ||
        fail "parke-enc --texture $tex: $(cat "$tmp/err")"
    grep -q 'bits/frame' "$tmp/err" || fail "--stats prints no bits/frame"
    "$bin/parke-dec" "$tmp/s.parke" -o "$tmp/dec.y4m" || fail "parke-dec ($tex)"
    cmp -s "$tmp/recon.y4m" "$tmp/dec.y4m" || fail "$tex: the decoder does not show the encoder's --recon"
    "$bin/parke-dec" "$tmp/s.parke" -o - | cmp -s - "$tmp/dec.y4m" || fail "$tex: -o - differs from the file"
done

frames=$(grep -c . <(grep -v '^#' "$script"))
"$bin/parke-dec" "$tmp/s.parke" --md5 >"$tmp/ref.md5" || fail "--md5"
[ "$(grep -c '^frame, ' "$tmp/ref.md5")" = "$frames" ] || fail "--md5: not one line per script frame ($frames)"
"$bin/parke-dec" "$tmp/s.parke" --verify "$tmp/ref.md5" 2>/dev/null || fail "--verify of its own md5"
sed '7s/, [0-9a-f]*$/, 00000000000000000000000000000000/' "$tmp/ref.md5" >"$tmp/bad.md5"
"$bin/parke-dec" "$tmp/s.parke" --verify "$tmp/bad.md5" 2>"$tmp/err" && fail "--verify accepts a wrong MD5"
grep -q 'frame 6: MD5' "$tmp/err" || fail "--verify does not name the frame: $(cat "$tmp/err")"
head -5 "$tmp/ref.md5" >"$tmp/short.md5"
"$bin/parke-dec" "$tmp/s.parke" --verify "$tmp/short.md5" 2>/dev/null && fail "--verify accepts a short reference"

# pipes: parke-enc -o - | parke-dec - (stdin), same frames as from the file
"$bin/parke-enc" --testface --size 128x96 --texture png --script "$script" --group 5 --code-every 2 \
    -o - 2>/dev/null | "$bin/parke-dec" - --md5 | cmp -s - "$tmp/ref.md5" || fail "parke-enc -o - | parke-dec -"

mkdir "$tmp/png"
"$bin/parke-dec" "$tmp/s.parke" -o "$tmp/png/f%03d.png" || fail "PNG pattern output"
[ "$(ls "$tmp/png" | wc -l)" = "$frames" ] || fail "PNG pattern: not one file per frame"
[ -s "$tmp/png/f000.png" ] || fail "PNG pattern: no f000.png"

# Photo mode on a real photo (skipped without ../shared/data).
img=${PARKE_SHARED_DATA:-}/images
if [ -f "$img/takeo.ppm" ]; then
    head -6 "$script" >"$tmp/short.txt"
    "$bin/parke-enc" --photo "$img/takeo.ppm" --landmarks "$img/takeo.pts" --script "$tmp/short.txt" \
        -o "$tmp/photo.parke" --recon "$tmp/photo_r.y4m" 2>"$tmp/err" || fail "photo mode: $(cat "$tmp/err")"
    "$bin/parke-dec" "$tmp/photo.parke" -o "$tmp/photo_d.y4m" && cmp -s "$tmp/photo_r.y4m" "$tmp/photo_d.y4m" ||
        fail "photo mode: the decoder does not show the encoder's --recon"
    "$bin/parke-enc" --photo "$img/takeo.ppm" --landmarks "$tmp/short.txt" --script "$tmp/short.txt" \
        -o "$tmp/bad.parke" 2>/dev/null && fail "photo mode accepts a script as landmarks"
    [ -e "$tmp/bad.parke" ] && fail "photo mode left an output after failing"
else
    echo "enc_dec: no shared data, photo mode skipped"
fi

echo "enc_dec: $fails failures"
[ "$fails" = 0 ]

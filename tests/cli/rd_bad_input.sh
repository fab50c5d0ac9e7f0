#!/bin/bash
# parke-rd on bad input: a clip that does not open, a rate that makes no
# sense, a codec that is unknown: one message each, the rest of the
# experiment still runs and its CSV, table and plots are written.
# usage: rd_bad_input.sh BINDIR   (env PARKE_SHARED_DATA: the shared clips)
set -u
bin=$1
data=${PARKE_SHARED_DATA:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rd=$bin/parke-rd

"$rd" --help | grep -q -- '--no-refine' || fail "parke-rd --help does not list the ablations"
"$rd" 2>/dev/null; [ $? = 2 ] || fail "no arguments: not exit 2"
"$rd" x.mp4 --rates abc,-1,0 -o "$tmp/o" 2>"$tmp/err"; [ $? = 2 ] || fail "no usable rate: not exit 2"
grep -q "rate 'abc' makes no sense" "$tmp/err" || fail "no message for rate abc"
grep -q "no usable rate" "$tmp/err" || fail "no message for 'no usable rate'"
"$rd" x.mp4 --rates 1k --sheet-rows 13 -o "$tmp/o" 2>"$tmp/err"; [ $? = 2 ] || fail "--sheet-rows 13: not exit 2"
grep -q -- "--sheet-rows: expected 0..12, got '13'" "$tmp/err" || fail "no message for --sheet-rows 13"
"$rd" "$tmp/none.mp4" --rates 8k --codecs av1 -o "$tmp/o2" --quiet 2>"$tmp/err"
[ $? = 1 ] || fail "only a missing clip: not exit 1"
grep -q "none.mp4.*skipped" "$tmp/err" || fail "no message for the missing clip"
echo "not a video" > "$tmp/junk.mp4"

clip=$data/video/grid_bbaf2n.mpg
if [ -z "$data" ] || [ ! -r "$clip" ]; then
    echo "skipped the runs on a clip: ../shared/data not found"
    exit $((fails > 0))
fi
"$rd" "$tmp/none.mp4" "$tmp/junk.mp4" "$clip" --frames 12 --rates 20k,1x,30000 \
    --codecs av1,mpeg9,x264 -o "$tmp/out" --quiet 2>"$tmp/err" ||
    fail "mixed good and bad input: exit $? ($(cat "$tmp/err"))"
grep -q "none.mp4.*skipped" "$tmp/err" || fail "no message for the missing clip"
grep -q "junk.mp4.*skipped" "$tmp/err" || fail "no message for the clip that is not a video"
grep -q "rate '1x' makes no sense" "$tmp/err" || fail "no message for rate 1x"
grep -q "unknown codec 'mpeg9'" "$tmp/err" || fail "no message for codec mpeg9"
rows=$(tail -n +2 "$tmp/out/rd.csv" | wc -l)
[ "$rows" = 4 ] || fail "rd.csv has $rows rows, want 4 (grid x av1,x264 x 20k,30k)"
grep -q '^grid_bbaf2n,av1,20000,' "$tmp/out/rd.csv" || fail "no av1 20k row"
grep -q '^grid_bbaf2n,x264,30000,.*,12,' "$tmp/out/rd.csv" || fail "no x264 30k row of 12 frames"
grep -q '| grid_bbaf2n | x264 | 30.00 |' "$tmp/out/rd.md" || fail "rd.md has no x264 row"
# a limit past the clip's end (mpg: no frame count in the file): the clip's
# 75 frames are counted (they were taken as 500: the setup repaid over 20 s,
# the contact sheet's rows past the end, so no sheet)
"$rd" "$clip" --frames 500 --rates 1000 --codecs parke --sheet-rows 2 -o "$tmp/long" --quiet 2>"$tmp/err" ||
    fail "--frames 500 on a 75-frame clip: exit $? ($(cat "$tmp/err"))"
[ -s "$tmp/long/grid_bbaf2n-sheet.png" ] ||
    fail "--frames 500 on a 75-frame clip: no contact sheet ($(cat "$tmp/err"))"
# x264's second pass refuses a target under its estimated minimum: the row is
# there, not reached, with the rate it reached and why
"$rd" "$clip" --frames 12 --rates 2k --codecs x264 --best -o "$tmp/best" --quiet 2>"$tmp/err" ||
    fail "x264 --best at 2 kbit/s: exit $? ($(cat "$tmp/err"))"
grep -q '^grid_bbaf2n,x264,2000,[0-9.]*,0,12,.*target not reached: lowest reached [0-9.]* kbit/s (libx264 refuses the target: opened at' \
    "$tmp/best/rd.csv" || fail "x264 --best at 2 kbit/s: no row saying so: $(cat "$tmp/best/rd.csv")"
for p in psnr ssim strip sheet; do
    f=$tmp/out/grid_bbaf2n-$p.png
    [ "$(head -c 4 "$f" 2>/dev/null | tail -c 3)" = PNG ] || fail "$f is not a PNG"
done
# the contact sheet: 6 rows (frames) of 124 px under a 46 px header; a column
# for the frame numbers (64 px), the source, av1 and x264 (124 px each)
size=$(od -An -tu1 -j16 -N8 "$tmp/out/grid_bbaf2n-sheet.png" | awk '{ print $3 * 256 + $4 "x" $7 * 256 + $8 }')
[ "$size" = 436x790 ] || fail "contact sheet is $size, want 436x790"
left=$(ls -A "$tmp/out" | grep -v -e '^grid_bbaf2n-\(psnr\|ssim\|strip\|sheet\)\.png$' -e '^rd\.\(csv\|md\)$')
[ -z "$left" ] || fail "parke-rd left behind in its folder: $left"
exit $((fails > 0))

#!/bin/bash
# parke-rd --ablate: each parke variant is a row of its own (codec
# parke-VARIANT) in rd.csv, rd.md and ablation.md, measured like parke; an
# unknown variant is a one-line usage error; no-patch runs parke-enc
# --no-patch.
# The clip is parke's own test face talking (parke-render), so no shared data
# is needed.
# usage: rd_ablate.sh BINDIR   (env PARKE_SOURCE_DIR: the source tree)
set -u
bin=$1
src=${PARKE_SOURCE_DIR:-$(dirname "$0")/../..}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rd=$bin/parke-rd

# usage errors: before anything runs, one line, exit 2
"$rd" x.y4m --rates 1k -o "$tmp/u" --ablate no-refine,no-foo 2>"$tmp/err"
[ $? = 2 ] || fail "unknown variant: not exit 2"
[ "$(wc -l < "$tmp/err")" = 1 ] || fail "unknown variant: not one line: $(cat "$tmp/err")"
grep -q "unknown variant 'no-foo'" "$tmp/err" || fail "unknown variant: message: $(cat "$tmp/err")"
"$rd" x.y4m --rates 1k -o "$tmp/u" --ablate 'no-refine+' 2>"$tmp/err"
[ $? = 2 ] || fail "empty switch in a variant: not exit 2"
"$rd" x.y4m --rates 1k -o "$tmp/u" --ablate refine-every=0 2>"$tmp/err"
[ $? = 2 ] || fail "refine-every=0: not exit 2"
"$rd" x.y4m --rates 1k -o "$tmp/u" --aus mouth --ablate no-eyes 2>"$tmp/err"
[ $? = 2 ] || fail "--aus with an AU variant: not exit 2"
grep -q "exclude each other" "$tmp/err" || fail "--aus with an AU variant: message"
[ ! -e "$tmp/u" ] || fail "a usage error created the output folder"

# a talking test face, 20 frames
"$bin/parke-render" --testface --script "$src/tests/conformance/talk.txt" -o "$tmp/face.y4m" \
    2>/dev/null || { fail "parke-render --testface"; exit 1; }
"$rd" "$tmp/face.y4m" --frames 20 --rates 1k --codecs parke \
    --ablate no-aus,no-refine+no-mouth,no-interp,no-patch -o "$tmp/out" --quiet 2>"$tmp/err" ||
    fail "ablation run: exit $? ($(cat "$tmp/err"))"
csv=$tmp/out/rd.csv
rows=$(tail -n +2 "$csv" | wc -l)
[ "$rows" = 5 ] || fail "rd.csv has $rows rows, want 5 (parke and 4 variants): $(cat "$csv")"
for c in parke parke-no-aus parke-no-refine+no-mouth parke-no-patch; do
    grep -q "^face,$c,1000,.*,20," "$csv" || fail "no $c row at 1000 bit/s of 20 frames"
    grep -q "| face | $c | 1.00 |" "$tmp/out/rd.md" || fail "rd.md has no $c row"
done
# no-interp codes every frame under the same rate control: a row at the target
grep -q '^face,parke-no-interp,1000,.*,20,' "$csv" || fail "no parke-no-interp row at 1000 bit/s"
# writer switches turn the rate control off: one row at parke's own rate
"$rd" "$tmp/face.y4m" --frames 20 --rates 1k,2k --codecs parke --ablate no-eyes \
    --parke-arg=--group --parke-arg=5 -o "$tmp/own" --quiet 2>"$tmp/err" ||
    fail "--parke-arg=--group run: exit $? ($(cat "$tmp/err"))"
grep -q '^face,parke,0,.*--group turns the rate control off' "$tmp/own/rd.csv" &&
    grep -q '^face,parke-no-eyes,0,' "$tmp/own/rd.csv" &&
    [ "$(tail -n +2 "$tmp/own/rd.csv" | wc -l)" = 2 ] ||
    fail "--group: not one row per codec at its own rate: $(cat "$tmp/own/rd.csv")"
# the switches reach parke-enc: without AUs the talking face is drawn differently
psnr() { awk -F, -v c="$1" '$2 == c { print $8 }' "$csv"; }
[ -n "$(psnr parke)" ] && [ "$(psnr parke)" != "$(psnr parke-no-aus)" ] ||
    fail "parke-no-aus has the Y-PSNR of parke ($(psnr parke)): --aus none did not arrive"
ab=$tmp/out/ablation.md
grep -q '^| face | parke | 1.00 | [0-9.]* | ' "$ab" || fail "ablation.md has no parke row"
grep -q '^| face | parke-no-aus | 1.00 | [0-9.]* ([-+][0-9.]*) | [0-9.]* ([-+][0-9.]*) |' "$ab" ||
    fail "ablation.md: no parke-no-aus row with differences: $(cat "$ab")"
grep -q '^| face | parke-no-interp | 1.00 | ' "$ab" || fail "ablation.md has no parke-no-interp row"
grep -q '^| face | parke-no-eyes | - | ' "$tmp/own/ablation.md" ||
    fail "ablation.md: no row at parke's own rate for --group: $(cat "$tmp/own/ablation.md")"
f=$tmp/out/face-psnr.png
[ "$(head -c 4 "$f" 2>/dev/null | tail -c 3)" = PNG ] || fail "$f is not a PNG"
exit $((fails > 0))

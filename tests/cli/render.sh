#!/usr/bin/env bash
# parke-render: works on the test face and on a real photo; bad input gets a
# one-line error, a non-zero exit and no output file.
set -u
bin=$1
r=$bin/parke-render
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
data=${PARKE_SHARED_DATA:-}
fails=0

ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }

# expect_error NAME NEEDLE ARGS...: exit 1, one stderr line containing NEEDLE, no output file
expect_error() {
  local name=$1 needle=$2; shift 2
  rm -f "$tmp/out.png" "$tmp/out.y4m"
  "$r" "$@" 2>"$tmp/err" >/dev/null
  local rc=$?
  if [ $rc -eq 0 ]; then bad "$name: exit 0"; return; fi
  if [ "$(grep -c . "$tmp/err")" -ne 1 ]; then bad "$name: stderr is not one line:"; cat "$tmp/err"; return; fi
  if ! grep -q -- "$needle" "$tmp/err"; then bad "$name: '$(cat "$tmp/err")' lacks '$needle'"; return; fi
  if ls "$tmp"/out.* >/dev/null 2>&1; then bad "$name: left an output file"; return; fi
  ok "$name ($(cat "$tmp/err"))"
}

# Good runs on the test face: one PNG, a y4m of the right frame count, the inputs saved.
"$r" --testface --save-photo "$tmp/face.png" --save-landmarks "$tmp/face.pts" --yaw 20 --au AU26=0.5 \
    -o "$tmp/view.png" 2>/dev/null && [ -s "$tmp/view.png" ] && ok "testface view" || bad "testface view"
printf 'yaw=0\nyaw=10 AU12L=1\nAU45R=1\n' > "$tmp/s.txt"
"$r" --testface --script "$tmp/s.txt" -o "$tmp/anim.y4m" 2>/dev/null
frames=$(grep -c FRAME "$tmp/anim.y4m" 2>/dev/null || echo 0)
[ "$frames" = 3 ] && ok "script gives 3 frames" || bad "script gives $frames frames, not 3"
head -c 40 "$tmp/anim.y4m" | grep -q '^YUV4MPEG2 W360 H288 F25:1' && ok "y4m header" || bad "y4m header"
"$r" "$tmp/face.png" --landmarks "$tmp/face.pts" --script "$tmp/s.txt" -o - 2>/dev/null | head -c 9 | grep -q YUV4MPEG2 \
    && ok "saved photo + landmarks render to stdout" || bad "saved photo + landmarks to stdout"

# Bad command lines and files.
expect_error "missing photo" "No such file" /nonexistent.png --landmarks "$tmp/face.pts" -o "$tmp/out.png"
expect_error "missing landmarks" "nonexistent.pts" "$tmp/face.png" --landmarks /nonexistent.pts -o "$tmp/out.png"
expect_error "no -o" "need -o" "$tmp/face.png" --landmarks "$tmp/face.pts"
expect_error "unknown AU" "unknown key 'AU99'" --testface --au AU99=1 -o "$tmp/out.png"
expect_error "angle out of range" "yaw=200 is outside" --testface --yaw 200 -o "$tmp/out.png"
printf 'yaw=0\nyaw=nan\n' > "$tmp/nan.txt"
expect_error "NaN in a script" "nan.txt:2:" --testface --script "$tmp/nan.txt" -o "$tmp/out.y4m"
printf 'yaw=1e400\n' > "$tmp/huge.txt"
expect_error "huge number in a script" "huge.txt:1:" --testface --script "$tmp/huge.txt" -o "$tmp/out.y4m"
head -n 20 "$tmp/face.pts" > "$tmp/short.pts"; echo "}" >> "$tmp/short.pts"
expect_error "truncated landmarks" "short.pts:" "$tmp/face.png" --landmarks "$tmp/short.pts" -o "$tmp/out.png"
sed 's/n_points: 68/n_points: 5/' "$tmp/face.pts" > "$tmp/five.pts"
expect_error "wrong point count" "wrong point count" "$tmp/face.png" --landmarks "$tmp/five.pts" -o "$tmp/out.png"
{ echo "version: 1"; echo "n_points: 68"; echo "{"; for i in $(seq 68); do echo "$((100 + i)) 150"; done; echo "}"; } > "$tmp/line.pts"
expect_error "landmarks on one line" "does not fit" "$tmp/face.png" --landmarks "$tmp/line.pts" -o "$tmp/out.png"
echo "not a picture" > "$tmp/junk.png"
expect_error "unreadable photo" "junk.png" "$tmp/junk.png" --landmarks "$tmp/face.pts" -o "$tmp/out.png"
python3 - "$tmp/one.png" <<'PY'
import struct, sys, zlib
def chunk(t, b): return struct.pack('>I', len(b)) + t + b + struct.pack('>I', zlib.crc32(t + b) & 0xffffffff)
png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', 1, 1, 8, 0, 0, 0, 0)) \
      + chunk(b'IDAT', zlib.compress(b'\x00\x80')) + chunk(b'IEND', b'')
open(sys.argv[1], 'wb').write(png)
PY
expect_error "1x1 photo" "outside the 1x1 photo" "$tmp/one.png" --landmarks "$tmp/face.pts" -o "$tmp/out.png"
# a PNG whose header claims 20000x20000: refused before anything is decoded
python3 - "$tmp/one.png" "$tmp/huge.png" <<'PY'
import struct, sys, zlib
d = bytearray(open(sys.argv[1], 'rb').read())
d[16:24] = struct.pack('>II', 20000, 20000)
d[29:33] = struct.pack('>I', zlib.crc32(bytes(d[12:29])) & 0xffffffff)
open(sys.argv[2], 'wb').write(d)
PY
expect_error "20000x20000 photo" "past the limit of 64 Mpixel" "$tmp/huge.png" --landmarks "$tmp/face.pts" -o "$tmp/out.png"
expect_error "unwritable output" "out.png" --testface -o /nonexistent/dir/out.png

# A real photo, when the shared data is there.
if [ -n "$data" ] && [ -f "$data/images/takeo.ppm" ]; then
  "$r" "$data/images/takeo.ppm" --landmarks "$data/images/takeo.pts" --yaw 15 -o "$tmp/takeo.png" 2>/dev/null \
    && [ -s "$tmp/takeo.png" ] && ok "takeo at yaw 15" || bad "takeo at yaw 15"
else
  echo "skip: ../shared/data absent (takeo)"
fi

echo "$fails failed"
[ $fails -eq 0 ]

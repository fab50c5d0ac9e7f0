#!/usr/bin/env bash
# make bench: run every benchmark program and collect their Markdown tables
# into docs/results.md.  Each bench-NAME program prints one section.
set -uo pipefail
build=${1:-build}
cd "$(dirname "$0")/../.."
out=docs/results.md
tmp=$out.partial
{
  echo "# parke benchmark results"
  echo
  echo "Written by \`make bench\` at commit $(git rev-parse --short HEAD 2>/dev/null || echo '?')" \
       "($(date -u +%Y-%m-%d), $(nproc) cores, $(uname -m)," \
       "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'))."
  echo "Times are wall-clock on one thread; the clips and photos are ../shared/data."
} > "$tmp"
status=0
for b in "$build"/bin/bench-*; do
  [ -x "$b" ] || continue
  echo "running $(basename "$b") ..." >&2
  echo >> "$tmp"
  if ! "$b" >> "$tmp"; then
    echo "(benchmark $(basename "$b") failed)" >> "$tmp"
    status=1
  fi
done
# The optical-flow oracle (tests/bench/oracle-flow.py: Debian's python3-numpy and
# python3-opencv, which `make bench` installs) on fgnet_franck's first 60 s.
oracle() {
  local clip=../shared/data/video/fgnet_franck.webm dir
  [ -f "$clip" ] || { echo "($clip missing: oracle-flow skipped)"; return 0; }
  /usr/bin/python3 -c 'import cv2, numpy' 2>/dev/null ||
    { echo "(python3-opencv or python3-numpy missing: oracle-flow skipped)"; return 0; }
  dir=$(mktemp -d) || return 1
  ffmpeg -nostdin -loglevel error -i "$clip" -t 60 -pix_fmt yuv420p -f yuv4mpegpipe "$dir/src.y4m" &&
    "$build"/bin/parke-enc "$dir/src.y4m" -o "$dir/o.parke" --recon "$dir/dec.y4m" --stats 2> "$dir/stats" &&
    key=$(sed -n 's/.*keyframe = input frame \([0-9]*\).*/\1/p' "$dir/stats" | head -1) &&
    [ -n "$key" ] && /usr/bin/python3 tests/bench/oracle-flow.py "$dir/src.y4m" "$dir/dec.y4m" "$key" --name fgnet_franck
  local rc=$?
  rm -rf "$dir"
  return $rc
}
echo "running oracle-flow ..." >&2
echo >> "$tmp"
if ! oracle >> "$tmp"; then
  echo "(oracle-flow failed)" >> "$tmp"
  status=1
fi
mv "$tmp" "$out"
echo "wrote $out" >&2
exit $status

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
mv "$tmp" "$out"
echo "wrote $out" >&2
exit $status

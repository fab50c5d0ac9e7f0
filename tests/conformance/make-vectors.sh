#!/bin/bash
# Regenerate the conformance vectors NAME.parke and their references NAME.md5
# from the committed scripts NAME.txt (docs/conformance.md describes each).
#
#   tests/conformance/make-vectors.sh [BIN_DIR]      (default: build/bin)
#
# The vectors are made only from parke's own test face (parke-enc --testface),
# never from ../shared/data.  References change only on purpose: commit new
# .md5 files with the reason in the commit message.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../../build/bin}
enc=$bin/parke-enc
dec=$bin/parke-dec
max_bytes=$((200 * 1024))

# name | parke-enc options (besides --testface --script NAME.txt)
vectors=(
  "talk|--size 160x128 --group 10 --absolute-interval 50"
  "png_texture|--size 96x80 --texture png --group 5"
  "pred2|--size 128x96 --pred2 both --group 25 --absolute-interval 0"
  "skipped|--size 128x96 --group 8 --code-every 3"
  "skipped_hold|--size 128x96 --group 6 --code-every 4 --skip-last"
  "all_aus|--size 128x96 --group 16 --texture-bytes 3000"
  "extreme_pose|--size 128x96 --group 4 --absolute-interval 0"
  "face_lost|--size 128x96 --group 5"
  "resync|--size 128x96 --group 1 --absolute-interval 7"
  "perspective|--size 128x96 --focal 300 --group 10"
  "repeat_setup|--size 96x80 --group 5 --repeat-setup 15 --reserved-messages"
  "crop|--size 128x96 --crop 80x80+24+8 --group 10"
  "jumpy|--size 96x80 --group 64 --absolute-interval 0"
  "long_group|--size 96x80 --group 64 --absolute-interval 0 --crf 50"
  "new_keyframe|--size 128x96 --group 8"
  "mouth_patch|--size 160x128 --group 10 --patch"
  "body|--size 160x128 --group 10"
  "neck|--size 160x128 --group 10"
  "wide_lids|--size 128x96 --group 6"
  "shade|--size 128x96 --group 8 --code-every 3"
  "knots|--size 160x128 --group 10 --code-every 2"
)

for v in "${vectors[@]}"; do
  name=${v%%|*}
  opts=${v#*|}
  # shellcheck disable=SC2086
  "$enc" --testface $opts --script "$here/$name.txt" -o "$here/$name.parke" 2>/dev/null
  "$dec" "$here/$name.parke" --md5 --strict > "$here/$name.md5.tmp"
  mv "$here/$name.md5.tmp" "$here/$name.md5"
  size=$(stat -c %s "$here/$name.parke")
  frames=$(grep -c '^frame' "$here/$name.md5")
  if [ "$size" -gt "$max_bytes" ]; then
    echo "make-vectors: $name.parke is $size bytes, more than $max_bytes" >&2
    exit 1
  fi
  printf '%-14s %7d bytes %4d frames\n' "$name" "$size" "$frames"
done

#!/usr/bin/env bash
# make demo: novel views of one photograph on the built-in head model, then a
# talking-head clip coded and decoded, with its bitrate and quality.  Photo
# and clip come from ../shared/data when it is there (the landmarks found by
# parke-landmarks), otherwise from the test face parke draws itself.
set -euo pipefail
bin=${1:-build/bin}
top=$(cd "$(dirname "$0")/.." && pwd)
data=${PARKE_SHARED_DATA:-$top/../shared/data}
out=$top/build/demo
mkdir -p "$out"

if [ -f "$data/images/astronaut.png" ]; then
  photo=$data/images/astronaut.png
  echo "demo: finding the face and its 68 landmarks in $photo"
  "$bin/parke-landmarks" --pts --overlay "$out/landmarks.png" "$photo" >/dev/null
  input=("$photo" --landmarks "$out/landmarks.pts")
else
  echo "demo: $data is absent; using the test face parke draws itself"
  rm -f "$out/landmarks.png" "$out/landmarks.pts"
  input=(--testface)
fi

"$bin/parke-render" "${input[@]}" --save-photo "$out/photo.png" \
    --script "$top/samples/demo-script.txt" -o "$out/novel-views.y4m"
"$bin/parke-render" "${input[@]}" --sheet -o "$out/contact-sheet.png"

# The main job: a talking-head clip through the codec and back.
if [ -f "$data/video/grid_bbaf2n.mpg" ]; then
  clip=$data/video/grid_bbaf2n.mpg
  echo "demo: coding $clip"
  "$bin/parke-enc" "$clip" --stats -o "$out/call.parke" 2> "$out/enc.log" || { cat "$out/enc.log"; exit 1; }
  "$bin/parke-dec" "$out/call.parke" -o "$out/call.y4m"
  bytes=$(stat -c %s "$out/call.parke")
  frames=$(grep -c FRAME "$out/call.y4m")
  metrics=$(ffmpeg -hide_banner -nostats -i "$out/call.y4m" -i "$clip" \
      -lavfi "[0][1]psnr;[0][1]ssim" -f null - 2>&1)
  psnr=$(grep -oE 'PSNR y:[0-9.]+' <<< "$metrics" | cut -d: -f2)
  ssim=$(grep -oE 'SSIM Y:[0-9.]+' <<< "$metrics" | cut -d: -f2)
  quality="Y-PSNR $psnr dB, SSIM(Y) $ssim (ffmpeg's psnr and ssim filters)"
  echo "demo: $frames frames, $bytes bytes in all ($(awk "BEGIN{printf \"%.2f\", $bytes*8/($frames/25)/1000}") kbit/s with the keyframe); $quality"
  grep -E 'bits/frame' "$out/enc.log" | sed 's/^/demo: /'
else
  "$bin/parke-enc" --testface --script "$top/samples/demo-script.txt" --stats -o "$out/call.parke" 2> "$out/enc.log"
  "$bin/parke-dec" "$out/call.parke" -o "$out/call.y4m"
  echo "demo: test face, $(stat -c %s "$out/call.parke") bytes for 150 frames"
  grep -E 'bits/frame' "$out/enc.log" | sed 's/^/demo: /'
fi

echo
echo "demo: wrote"
echo "  $out/novel-views.y4m    6 s animation (play: ffplay $out/novel-views.y4m)"
echo "  $out/contact-sheet.png  the photo and 9 views: yaw 0, -15, 15, -30, 30 / jaw open, smile, eyes closed, nod"
[ -f "$out/landmarks.png" ] && echo "  $out/landmarks.png      the landmarks found on the photo"
echo "  $out/call.parke         the coded clip; $out/call.y4m what the receiver shows"
exit 0

#!/usr/bin/env bash
# make demo: novel views of one photograph on the built-in head model.
# A photo from ../shared/data when it is there (its landmarks found by
# parke-landmarks), otherwise the test face parke draws itself.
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
  input=(--testface)
fi

"$bin/parke-render" "${input[@]}" --save-photo "$out/photo.png" \
    --script "$top/samples/demo-script.txt" -o "$out/novel-views.y4m"
"$bin/parke-render" "${input[@]}" --sheet -o "$out/contact-sheet.png"

echo
echo "demo: wrote"
echo "  $out/novel-views.y4m    6 s animation (play: ffplay $out/novel-views.y4m)"
echo "  $out/contact-sheet.png  the photo and 9 views: yaw 0, -15, 15, -30, 30 / jaw open, smile, eyes closed, nod"
[ -f "$out/landmarks.png" ] && echo "  $out/landmarks.png      the landmarks found on the photo"
exit 0

#!/usr/bin/env bash
# make demo: the main job on the built-in heart.
#   1. the model summary;
#   2. the proxy cache and a resample grid (built when missing or stale);
#   3. every GPU mode and the CPU reference at 512² with the seed's three bands over a faint
#      context layer (three-band-context), the long axis up and the apex down;
#   4. a table of times and errors against the reference, with the paths of the images.
set -euo pipefail
build=${1:-build}
bin="$build/tools"
out=out/demo
size=${XIRAY_DEMO_SIZE:-512}
grid=${XIRAY_DEMO_GRID:-256}
model=builtin:heart
field=radial_strain
tf=three-band-context
orbit=30,20,0
up=-1,0,0  # the heart's long axis is x, apex at +x: apex down
mkdir -p "$out"

echo "== $model =="
"$bin/xiray-inspect" "$model"

cache="$out/heart.proxy.h5"
# Stale: unreadable, for other geometry, written by an older cache version (still readable,
# but without what newer precomputes store, e.g. version 2's coordinate baselines), or older
# than the precompute tool (whose defaults may have changed: 4 s for the heart).
if [ ! -f "$cache" ] || [ "$cache" -ot "$bin/xiray-precompute" ] ||
   ! "$bin/xiray-inspect" "$cache" --model "$model" >/dev/null 2>&1 ||
   "$bin/xiray-inspect" "$cache" | grep -q "^format .*older than this build"; then
  echo "== precompute: proxy cache $cache =="
  "$bin/xiray-precompute" "$model" --out "$cache"
fi
gridfile="$out/heart.grid$grid.h5"
# Stale too when older than the precompute tool: a new build may define the built-in fields
# differently, and the resample mode refuses a grid of other field values (field_hash), so
# the demo builds it again rather than stop there.
if [ ! -f "$gridfile" ] || [ "$gridfile" -ot "$bin/xiray-precompute" ]; then
  echo "== precompute: ${grid}³ resample grid $gridfile =="
  "$bin/xiray-precompute" "$model" --resample "$grid" --field "$field" --resample-out "$gridfile"
fi

render() {  # mode, extra options...
  local mode=$1
  shift
  "$bin/xiray-render" "$model" --mode "$mode" --field "$field" --tf "$tf" --size "${size}x${size}" \
    --orbit "$orbit" --up="$up" --out "$out/heart_$mode.png" --float "$out/heart_$mode.pfm" "$@" |
    tee "$out/heart_$mode.txt"
}

echo "== render ${size}² =="
render reference
render direct
render proxy --cache "$cache"
render resample --grid "$gridfile"

echo
echo "== heart ${size}², $field, $tf: times and errors against the reference =="
printf '%-10s %10s   %-10s %-10s %-10s %s\n' mode "time (s)" RMSE "PSNR (dB)" "max err" "pixels > 1/255"
for mode in reference direct proxy resample; do
  # "MODE WxH: 12.3 s, ..." -> 12.3
  seconds=$(sed -n 's/^[a-z]* [0-9]*x[0-9]*: \([0-9.]*\) s.*/\1/p' "$out/heart_$mode.txt" | tail -n 1)
  if [ "$mode" = reference ]; then
    printf '%-10s %10s   %s\n' "$mode" "$seconds" "(the gold standard)"
    continue
  fi
  # "RMSE a, PSNR b dB, max |A-B| c, d% of pixels above ..."
  line=$("$bin/xiray-render" --compare "$out/heart_$mode.pfm" "$out/heart_reference.pfm" \
    --out "$out/heart_${mode}_diff.png" | tail -n 1)
  read -r rmse psnr maxerr fraction < <(echo "$line" |
    sed -n 's/^RMSE \([^,]*\), PSNR \([^ ]*\) dB, max |A-B| \([^,]*\), \([^ ]*\) of pixels.*/\1 \2 \3 \4/p')
  printf '%-10s %10s   %-10s %-10s %-10s %s\n' "$mode" "$seconds" "$rmse" "$psnr" "$maxerr" "$fraction"
done
echo
echo "images: $out/heart_{reference,direct,proxy,resample}.png, heatmaps $out/heart_*_diff.png"

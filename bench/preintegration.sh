#!/usr/bin/env bash
# Pre-integrated against sampled classification (docs/design.md §6; issue #16): the built-in
# heart's radial strain with the seed's three narrow bands, rendered by the reference at the
# default step with each classification, and the converged reference (the step halved until the
# image changes by an RMSE below 1e-4). Writes the images and the difference heatmaps to
# docs/images/preintegration_*.png and prints one markdown table row per image: its RMSE, its
# largest error and the share of pixels off by more than 1/255 against the converged reference
# (heatmaps scaled to 0.1).
#
#   bash bench/preintegration.sh [BUILD [SIZE [MODEL [FIELD [TF]]]]]
#     BUILD: build folder (default build); SIZE: image side (default 512); MODEL, FIELD, TF:
#     default builtin:heart, radial_strain, three-band. Float images go to out/bench/preintegration/.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
size=${2:-512}
model=${3:-builtin:heart}
field=${4:-radial_strain}
tf=${5:-three-band}
render="$build/tools/xiray-render"
if [ ! -x "$render" ]; then
  echo "preintegration.sh: $render not found; build first (make build)" >&2
  exit 2
fi
out=out/bench/preintegration
mkdir -p "$out" docs/images
common=(--mode reference --field "$field" --tf "$tf" --size "${size}x$size")
"$render" "$model" "${common[@]}" --converged --out docs/images/preintegration_converged.png \
  --float "$out/converged.pfm" | tail -1 >&2
for method in preintegrated sampled; do
  "$render" "$model" "${common[@]}" --integration "$method" \
    --out "docs/images/preintegration_$method.png" --float "$out/$method.pfm" | tail -1 >&2
done
echo "| $model $field $tf ${size}², reference at the default step, against the converged reference | RMSE | max error | pixels > 1/255 |"
echo "|---|---:|---:|---:|"
for method in preintegrated sampled; do
  "$render" --compare "$out/$method.pfm" "$out/converged.pfm" --json --scale 0.1 \
    --out "docs/images/preintegration_${method}_diff.png" --threshold 0.0039215686 |
    python3 -c 'import json, sys
d = json.load(sys.stdin)
print("| %s | %.3g | %.3g | %.2f %% |" % (sys.argv[1], d["rmse"], d["maxAbsError"], 100 * d["fractionAboveThreshold"]))' "$method"
done

#!/usr/bin/env bash
# Agreement of the GPU modes with the reference (issue #16 item 3): every model in tests/data and
# the built-in heart and tongue, every field (a scalar field; a vector's first component and its
# magnitude; ξ3 and det J for all), at 256² with the default orbit camera and cool-warm (and the
# seed's three bands on the heart's radial and circumferential strain). For each: the direct
# mode (float) and the proxy mode (a default xiray-precompute cache) against the reference,
# both pre-integrated (the default): RMSE, largest error, pixels off by more than 0.05. Prints
# a markdown table to stdout; images and caches go to out/bench/agreement/.
#
#   bash bench/agreement.sh [BUILD [SIZE [MODES]]]
#     BUILD: build folder (default build); SIZE: image side (default 256); MODES: default
#     "direct proxy".
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
size=${2:-256}
modes=${3:-direct proxy}
render="$build/tools/xiray-render"
pre="$build/tools/xiray-precompute"
inspect="$build/tools/xiray-inspect"
for tool in "$render" "$pre" "$inspect"; do
  if [ ! -x "$tool" ]; then
    echo "agreement.sh: $tool not found; build first (make build)" >&2
    exit 2
  fi
done
out=out/bench/agreement
mkdir -p "$out"
models=(builtin:heart builtin:tongue tests/data/ex/cap_lv_16 tests/data/ex/prolate_heart_bicubic_linear_60
        tests/data/ex/figure8_tricubic_hermite_7 tests/data/ex/cube_tricubic_lagrange_1
        tests/data/ex/two_cubes_hermite/twohermitecubes_noscalefactors.exfile
        tests/data/ex/nerve_box_ex3_general_maps tests/data/ex/cylinder_texture_ex2_versions
        tests/data/vtu/shell_cubed_sphere_o2_lagrange.vtu tests/data/vtu/shell_cubed_sphere_o3_lagrange.vtu)
# XIRAY_AGREEMENT_MODELS="builtin:heart …" measures only those (space-separated).
if [ -n "${XIRAY_AGREEMENT_MODELS:-}" ]; then read -ra models <<< "$XIRAY_AGREEMENT_MODELS"; fi
echo "| model | field | transfer function | mode | RMSE | max error | pixels > 0.05 |"
echo "|---|---|---|---|---:|---:|---:|"
for model in "${models[@]}"; do
  name=$(basename "$model" | tr ':' '_')
  fields=$("$inspect" "$model" --json | python3 -c 'import json, sys
for f in json.load(sys.stdin)["fields"]:
    if f["components"] == 1:
        print(f["name"])
    else:
        print(f["name"] + "[0]")
        print(f["name"] + ":magnitude")
print("xi3")
print("detJ")')
  cache="$out/$name.h5"
  if [[ " $modes " == *" proxy "* && ! -f "$cache" ]]; then
    "$pre" "$model" -o "$cache" > "$out/$name.precompute.log" 2>&1 ||
      { echo "agreement.sh: precompute of $model failed (see $out/$name.precompute.log)" >&2; exit 1; }
  fi
  while read -r field; do
    tfs=cool-warm
    [ "$model" = builtin:heart ] && [[ "$field" == radial_strain || "$field" == circumferential_strain ]] &&
      tfs="cool-warm three-band"
    for tf in $tfs; do
      tag="${name}_$(echo "$field" | tr -c 'A-Za-z0-9_\n' '_')_$tf"
      common=(--field "$field" --tf "$tf" --size "${size}x$size")
      "$render" "$model" --mode reference "${common[@]}" --float "$out/$tag.reference.pfm" > /dev/null
      for mode in $modes; do
        extra=()
        [ "$mode" = proxy ] && extra=(--cache "$cache")
        "$render" "$model" --mode "$mode" "${common[@]}" "${extra[@]}" --float "$out/$tag.$mode.pfm" > /dev/null
        "$render" --compare "$out/$tag.$mode.pfm" "$out/$tag.reference.pfm" --json --threshold 0.05 |
          python3 -c 'import json, sys
d = json.load(sys.stdin)
n = round(d["fractionAboveThreshold"] * d["width"] * d["height"])
print("| %s | %s | %s | %s | %.2g | %.3f | %d |" % (*sys.argv[1:5], d["rmse"], d["maxAbsError"], n))' \
          "$model" "$field" "$tf" "$mode"
      done
    done
  done <<< "$fields"
done

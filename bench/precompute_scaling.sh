#!/usr/bin/env bash
# Precompute cost and proxy accuracy on real models and exact refinements of them (issue #16
# item 4): for each model a default xiray-precompute (all cores), its wall time, tracing and
# clustering seconds, peak memory and cluster errors; then xiray-inspect --validate on
# cap_lv_16 and figure8 under the default and the strict (max) clustering, and with 7×7 face
# points. The refined models are made by xiray-convert --refine (exact: core/refine.h).
# Prints a markdown table to stdout; models and caches go to out/bench/precompute/.
#
#   bash bench/precompute_scaling.sh [BUILD]     (BUILD: the build folder, default build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
pre="$build/tools/xiray-precompute"
inspect="$build/tools/xiray-inspect"
convert="$build/tools/xiray-convert"
for tool in "$pre" "$inspect" "$convert"; do
  if [ ! -x "$tool" ]; then
    echo "precompute_scaling.sh: $tool not found; build first (make build)" >&2
    exit 2
  fi
done
out=out/bench/precompute
mkdir -p "$out"
cap=tests/data/ex/cap_lv_16
prolate=tests/data/ex/prolate_heart_bicubic_linear_60
shell=tests/data/vtu/shell_cubed_sphere_o3_lagrange.vtu
"$convert" "$cap" "$out/cap_lv_128.exf" --refine 2 > /dev/null
"$convert" "$prolate" "$out/prolate_heart_120.exf" --refine 1,1,2 > /dev/null
# The same 120 elements raised to tricubic (exact): the size and order of the tricubic
# hearts users bring.
"$convert" "$prolate" "$out/prolate_heart_120_tricubic.exf" --refine 1,1,2 --elevate > /dev/null
"$convert" "$shell" "$out/shell_o3_384.vtu" --refine 1,1,2 --binary > /dev/null
# Order-3 Lagrange hexahedra of a heart's shape: the prolate heart refined 2×2×2 and
# interpolated in world space at the Lagrange nodes (xiray-convert reports how close).
"$convert" "$prolate" "$out/prolate_heart_480_o3.vtu" --refine 2 --order 3 --binary > /dev/null
models=("$cap" "$out/cap_lv_128.exf" "$prolate" "$out/prolate_heart_120.exf"
        "$out/prolate_heart_120_tricubic.exf" builtin:tongue:5 "$shell" "$out/shell_o3_384.vtu" "$out/prolate_heart_480_o3.vtu")

field() { sed -n "s/^$1 *//p" "$2" | head -1; }
echo "Machine: $(nproc) cores; $(date -u +%Y-%m-%d). Default options (k = 5, C = 8, M = 32, tolerance 1e-3, automatic K, rms criterion)."
echo
echo "| model | elements | basis | non-affine | wall s | tracing s | clustering s | peak memory | K | cluster error max / rms |"
echo "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"
for model in "${models[@]}"; do
  name=$(basename "$model" | sed 's/\.[a-z]*$//' | tr ':' '_')
  log="$out/$name.log"
  start=$(date +%s.%N)
  "$pre" "$model" -o "$out/$name.h5" -q > "$log"
  wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  elements=$(field model "$log" | sed 's/.*(\([0-9]*\) elements.*/\1/')
  affine=$(field affine "$log" | sed 's/ elements//')
  basis=$("$inspect" "$model" | sed -n 's/^basis *//p' | sed 's/ *×.*//')
  read -r trace _ _ clustering _ < <(field seconds "$log")
  peak=$(field "peak memory" "$log" | sed 's/ (.*//')
  k=$(field K "$log" | sed 's/ (.*//')
  errors=$(field "cluster error" "$log" | sed 's/ (max, ξ), / \/ /; s/ (rms).*//')
  printf '| %s | %s | %s | %s | %.1f | %s | %s | %s | %s | %s |\n' "$name" "$elements" "$basis" \
    "$((elements - affine))" "$wall" "$trace" "$clustering" "$peak" "$k" "$errors"
done

echo
echo "Proxy accuracy (\`xiray-inspect CACHE --model MODEL --validate 2000\`: 2,000 random segments per element, blend lookup, ξ error against Newton at every station):"
echo
echo "| model | precompute options | wall s | blend ξ error max | p99 | segments within 1e-3 | fallback |"
echo "|---|---|---:|---:|---:|---:|---:|"
figure8=tests/data/ex/figure8_tricubic_hermite_7
for model in "$cap" "$figure8"; do
  name=$(basename "$model")
  for options in "" "--cluster-criterion max --max-fit-error 1e-3" "--face-points 7 --cluster-criterion max --max-fit-error 1e-3"; do
    cache="$out/validate_${name}_$(echo "$options" | tr -dc 'a-z0-9').h5"
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$pre" "$model" -o "$cache" -q $options > /dev/null
    wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
    v=$("$inspect" "$cache" --model "$model" --validate 2000)
    blend=$(echo "$v" | grep -E '^ +blend ')
    max=$(echo "$blend" | sed 's/.*ξ error max \([^ ]*\) .*/\1/')
    fallback=$(echo "$blend" | sed 's/.*fallback \([^,]*\),.*/\1/')
    p99=$(echo "$v" | grep -A1 -E '^ +blend ' | tail -1 | sed 's/.*p99 \([^;]*\);.*/\1/')
    within=$(echo "$v" | grep -A1 -E '^ +blend ' | tail -1 | sed 's/.*; \(.*\) of segments within 1e-3/\1/')
    printf '| %s | %s | %.1f | %s | %s | %s | %s |\n' "$name" "${options:-defaults}" "$wall" "$max" "$p99" "$within" "$fallback"
  done
done

#!/usr/bin/env bash
# The proxy table's accuracy against its baseline (docs/proxy-rays.md): for one model, precompute
# with the ξ-chord/affine coordinate baselines only, with the polynomial baseline of degree 3 and
# 5, with the defaults (the polynomial and the 10³ spline tried, the better kept), and with the
# defaults at a tenth of the tolerance (so that proxies are stored on top of the baseline), then
# validate each cache by Newton (xiray-inspect --validate). Prints one markdown table row per
# run to stdout.
#
#   bash bench/proxy_baselines.sh [BUILD [MODEL [PAIRS]]]
#     BUILD: build folder (default build); MODEL: default builtin:heart; PAIRS: validation pairs
#     per element (default 2000). Caches go to out/bench/baselines/.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
model=${2:-builtin:heart}
pairs=${3:-2000}
pre="$build/tools/xiray-precompute"
inspect="$build/tools/xiray-inspect"
for tool in "$pre" "$inspect"; do
  if [ ! -x "$tool" ]; then
    echo "proxy_baselines.sh: $tool not found; build first (make build)" >&2
    exit 2
  fi
done
out=out/bench/baselines
mkdir -p "$out"
name=$(basename "$model" | tr ':' '_')

echo "| $model | precompute s | cache | affine elements | blend fallback | ξ error mean | p50 | p99 | max | nearest max |"
echo "|---|---|---|---|---|---|---|---|---|---|"
run() {
  local label=$1
  shift
  local cache="$out/$name.$label.h5" log="$out/$name.$label.txt"
  "$pre" "$model" --out "$cache" -q "$@" >"$log.pre" 2>&1
  "$inspect" "$cache" --model "$model" --validate "$pairs" -q >"$log" 2>&1
  awk -v label="$label" -v args="$*" '
    FNR == NR {
      if ($1 == "cache") size = $3 " " $4
      if ($1 == "seconds") seconds = $2 + $5
      if ($1 == "affine") affine = $2
      next
    }
    $1 == "blend" { mode = "blend"; fallback = $5 " " $6; max = $10; mean = $12 }
    $1 == "nearest" { mode = "nearest"; nmax = $10 }
    $1 == "per-segment" && mode == "blend" { p50 = $6; p99 = $10 }
    END {
      gsub(/[(),]/, "", size); gsub(/,/, "", fallback); gsub(/,/, "", mean); gsub(/;/, "", p99)
      printf "| %s (%s) | %.1f | %s | %s | %s | %s | %s | %s | %s | %s |\n",
        label, args, seconds, size, affine, fallback, mean, p50, p99, max, nmax
    }' "$log.pre" "$log"
}
run none --baseline-degree 0 --baseline-spline 0
run polynomial3 --baseline-degree 3 --baseline-spline 0
run polynomial5 --baseline-degree 5 --baseline-spline 0
run default --baseline-degree 5 --baseline-spline 10
run default-proxies --baseline-degree 5 --baseline-spline 10 --tolerance 1e-4

#!/usr/bin/env bash
# The proxy mode's targets (issue #15), measured in one run: xiray-bench --interleave (per
# image size the warm-up frames of every mode, then the timed frames round-robin, direct,
# proxy, resample, direct, …; medians) on builtin:heart (512² and 1024², reference, direct,
# proxy, resample 256³), builtin:tongue and tests/data/ex/cap_lv_16 (512², reference, direct,
# proxy), then one markdown table, figure | measured | target | met, printed to stdout and
# written to out/bench/targets.md (bench/run_benchmarks.sh appends it to docs/benchmarks.md).
#
#   bash bench/proxy_targets.sh [BUILD]      (BUILD: the build folder, default build)
#   XIRAY_TARGETS_REPEAT=5 bash bench/proxy_targets.sh    (timed frames per cell, default 3)
#   XIRAY_TARGETS_FRESH_CACHE=1 bash bench/proxy_targets.sh   (precompute the proxy caches
#                                                            again instead of reusing them)
#   XIRAY_TARGETS_REPORT_ONLY=1 bash bench/proxy_targets.sh   (no runs: only rebuild the table
#                                                            from the results in out/bench/targets/)
#
# Exit status: 0 when every tool ran (whether the targets are met or not: the table says),
# non-zero when a tool failed. Raw results: out/bench/targets/<model>/ (xiray-bench's
# report.md, results.json, images). Proxy caches: the newest of out/bench/targets/<model>.h5
# and out/bench/<model>/proxy_cache.h5 (run_benchmarks.sh's, built with the same settings) is
# reused; when neither exists, it is precomputed into the first (about 75 s for the heart).
# Resample grids are shared with run_benchmarks.sh in out/bench/grids.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bench="$build/tools/xiray-bench"
repeat=${XIRAY_TARGETS_REPEAT:-3}
out=out/bench/targets
grids=out/bench/grids
cap=tests/data/ex/cap_lv_16
if [ ! -x "$bench" ]; then
  echo "proxy_targets.sh: $bench not found; build first (make build, or cmake --build $build --target xiray-bench)" >&2
  exit 2
fi
if ! [[ "$repeat" =~ ^[0-9]+$ ]] || [ "$repeat" -lt 3 ]; then
  echo "proxy_targets.sh: XIRAY_TARGETS_REPEAT must be 3 or more, found '$repeat'" >&2
  exit 2
fi
mkdir -p "$out" "$grids"
start=$(date +%s)
load_start=$(cut -d' ' -f1-3 /proc/loadavg)
if [ "${XIRAY_TARGETS_REPORT_ONLY:-0}" != 1 ]; then
echo "proxy_targets.sh: $(nproc) cores, load average (1, 5, 15 min) at the start: $load_start" >&2

# The proxy cache for NAME: the newest existing candidate, else a new file (xiray-bench
# precomputes into --cache when the file does not exist).
cache_for() {
  local name=$1 own="$out/$1.h5" other="out/bench/$1/proxy_cache.h5"
  if [ "${XIRAY_TARGETS_FRESH_CACHE:-0}" = 1 ]; then
    rm -f "$own"
    echo "$own"
    return
  fi
  local newest
  newest=$(ls -t "$own" "$other" 2>/dev/null | head -n 1 || true)
  echo "${newest:-$own}"
}

# One xiray-bench run; a failure stops the script with the tool's exit status.
bench_run() {
  local name=$1
  shift
  local cache
  cache=$(cache_for "$name")
  if [ -e "$cache" ]; then
    echo "== $name (proxy cache $cache, reused) ==" >&2
  else
    echo "== $name (proxy cache $cache, precomputed now) ==" >&2
  fi
  local status=0
  "$bench" "$@" --interleave --warmup 1 --repeat "$repeat" --cache "$cache" \
    --grid-dir "$grids" --out "$out/$name" || status=$?
  if [ "$status" != 0 ]; then
    echo "proxy_targets.sh: xiray-bench failed on $name (exit $status); see the messages above" >&2
    exit "$status"
  fi
}

# The seed's Figure 8 and 10 setting (as run_benchmarks.sh): radial strain, three-band,
# 5×5 face points, clusters auto.
bench_run heart builtin:heart --field radial_strain --tf three-band --orbit 30,20,0 \
  --sizes 512,1024 --modes reference,direct,proxy,resample --resample-n 256 \
  --title "builtin:heart (proxy targets)"
# The tongue and cap_lv_16 with run_benchmarks.sh's fields, transfer functions and precompute
# settings (so that its caches can be reused).
bench_run tongue builtin:tongue --field fibre_longitudinal.z --tf cool-warm --orbit 30,20,0 \
  --sizes 512 --modes reference,direct,proxy --face-points 3 --clusters none \
  --title "builtin:tongue (proxy targets)"
bench_run cap_lv_16 "$cap" --field xi3 --tf cool-warm --orbit 30,20,0 --up=-1,0,0 \
  --sizes 512 --modes reference,direct,proxy --clusters none \
  --title "cap_lv_16 (proxy targets)"

  seconds=$(( $(date +%s) - start ))
  load_end=$(cut -d' ' -f1-3 /proc/loadavg)
  echo "proxy_targets.sh: load average at the end: $load_end" >&2
  echo "$seconds" > "$out/seconds.txt"
  printf '%s\n%s\n' "$load_start" "$load_end" > "$out/load.txt"
fi
seconds=$(cat "$out/seconds.txt")
load_start=$(sed -n 1p "$out/load.txt")
load_end=$(sed -n 2p "$out/load.txt")

tmp=$(mktemp "$out.md.tmp-XXXXXX")
trap 'rm -f "$tmp"' EXIT
python3 - "$out" "$load_start" "$load_end" "$seconds" "$(nproc)" "$repeat" > "$tmp" <<'EOF'
import json
import math
import os
import sys
import time

out, load_start, load_end, seconds, cores, repeat = sys.argv[1:7]
seconds = int(seconds)
results = {}
for name in ("heart", "tongue", "cap_lv_16"):
    with open(os.path.join(out, name, "results.json")) as f:
        results[name] = json.load(f)
labels = {"heart": "heart", "tongue": "tongue", "cap_lv_16": "cap_lv_16"}


def cell(name, column, size):
    for c in results[name]["cells"]:
        if c["column"] == column and c["width"] == size:
            return c
    raise SystemExit(f"proxy_targets.sh: {name}/results.json has no {column} cell at {size}²")


def t(c):
    return c["wallMedianSeconds"]


def sec(v):
    return f"{v:.3g} s"


def spread(c):
    w = c["wallSeconds"]
    return f"{min(w):.3g}–{max(w):.3g} s"


rows = []  # (figure, measured, target, met)


def row(figure, measured, target, met):
    rows.append((figure, measured, target, "yes" if met else "no"))


for size, goal in ((512, 5.0), (1024, 8.0)):
    d, p = cell("heart", "direct", size), cell("heart", "proxy", size)
    ratio = t(d) / t(p)
    row(f"heart: direct ÷ proxy frame time, {size}²",
        f"{ratio:.3g} (direct {sec(t(d))}, proxy {sec(t(p))})", f"≥ {goal:g}", ratio >= goal)
p, r = cell("heart", "proxy", 512), cell("heart", "resample256", 512)
ratio = t(p) / t(r)
row("heart: proxy ÷ resample 256³ frame time, 512²",
    f"{ratio:.3g} (proxy {sec(t(p))}, resample {sec(t(r))})", "≤ 3", ratio <= 3.0)
row("heart: proxy frame time, 512² (median; range of the timed frames)",
    f"{t(p):.3g} s ({spread(p)})", "≤ 1.5 s", t(p) <= 1.5)
for name in ("heart", "tongue", "cap_lv_16"):
    for mode in ("direct", "proxy"):
        e = cell(name, mode, 512)["error"]
        n = e["pixelsAbove0.1"]
        row(f"{labels[name]}: {mode} pixels with error > 0.1 against the reference, 512²",
            f"{n} of {e['pixels']}", "0", n == 0)
threshold = results["heart"]["threshold"]
for name in ("heart", "tongue", "cap_lv_16"):
    e = cell(name, "proxy", 512)["error"]
    rmse = e["rmse"]
    row(f"{labels[name]}: proxy RMSE against the reference, 512²",
        f"{rmse:.3g} ({rmse * 255:.2f}/255)", "≤ 1/255 (0.00392)", rmse <= 1.0 / 255.0)
    frac = e["fractionAboveThreshold"]
    row(f"{labels[name]}: proxy pixels with error > 1/255, 512²",
        f"{100 * frac:.3f} % ({e['pixelsAboveThreshold']} px)", "≤ 0.1 %", frac <= 0.001)

heart = results["heart"]
met = sum(1 for r in rows if r[3] == "yes")
print("## Proxy-mode targets (issue #15)\n")
print(f"Generated by `bench/proxy_targets.sh` on {time.strftime('%Y-%m-%d', time.gmtime())} in "
      f"{seconds // 60} min {seconds % 60} s: xiray-bench --interleave, 1 warm-up frame and the "
      f"median of {repeat} timed frames per cell, the modes' frames round-robin at each size "
      "(the reference once per size, before them). "
      f"Vulkan device {heart.get('device', 'none')}; CPU {heart['cpu']} ({cores} cores). "
      f"Load average (1, 5, 15 min) at the start and at the end: {load_start} / {load_end}; "
      f"above {cores}, other work competed for the cores. Errors: the largest channel "
      "difference per pixel against the CPU reference (float images, before PNG rounding). "
      f"Raw results in `{out}/`.\n")
print("| figure | measured | target | met |")
print("|---|---|---|---|")
for figure, measured, target, ok in rows:
    print(f"| {figure} | {measured} | {target} | {ok} |")
print(f"\n{met} of {len(rows)} targets met.\n")
print("Frame times (median of the timed frames, seconds, wall clock):\n")
print("| model | size | reference (CPU, 1 frame) | direct | proxy | resample 256³ |")
print("|---|---|---:|---:|---:|---:|")
for name in ("heart", "tongue", "cap_lv_16"):
    for size in results[name]["sizes"]:
        def get(column):
            for c in results[name]["cells"]:
                if c["column"] == column and c["width"] == size:
                    return f"{t(c):.3g}"
            return "–"
        print(f"| {labels[name]} | {size}² | {get('reference')} | {get('direct')} | "
              f"{get('proxy')} | {get('resample256')} |")
EOF
mv "$tmp" "$out.md"
trap - EXIT
cat "$out.md"
echo "proxy_targets.sh: wrote $out.md in ${seconds} s" >&2

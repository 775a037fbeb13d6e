#!/usr/bin/env bash
# Wall time of the closed-loop step on a noisy shared machine: runs the criterion `step` bench
# RUNS times (default 5) and prints each run's median per benchmark and the median of those.
# Usage: bash benches/wall.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
out=$(mktemp)
for r in $(seq "$runs"); do
  cargo bench -q -p ddwmr-benches --bench step -- --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
  for f in target/criterion/closed_loop_step*/new/estimates.json; do
    name=$(echo "$f" | cut -d/ -f3)
    python3 -c "import json,sys; print(sys.argv[1], json.load(open(sys.argv[2]))['median']['point_estimate'])" "$name" "$f"
  done >>"$out"
done
python3 - "$out" <<'PY'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    name, ns = line.split()
    runs.setdefault(name, []).append(float(ns))
for name, v in sorted(runs.items()):
    each = " ".join(f"{x:.1f}" for x in v)
    print(f"{name:<36} median of {len(v)} run medians {statistics.median(v):6.1f} ns  (runs: {each})")
PY
rm -f "$out"

#!/usr/bin/env bash
# Instructions per step under callgrind (repeatable, unaffected by machine load).
# Usage: bash benches/icount.sh [STEPS] [HARDWARE]   (default 20000 ideal; HARDWARE: ideal, stage
# (the prototype's power stage), sensors (its measurement chain) or all). `task` is the switched
# closed loop as the firmware runs it: ControlTask (reference robot, watchdog) over PlantIo.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-20000}
hardware=${2:-ideal}
cargo build --release -q -p ddwmr-benches --bin icount
bin=target/release/icount
for what in switched average plant task; do
  fn=measured_step
  case "$what" in plant) fn=measured_plant_step ;; task) fn=measured_task_step ;; esac
  out=$(mktemp)
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect="*${fn}*" \
    "$bin" "$what" "$steps" "$hardware" >/dev/null 2>&1
  ir=$(grep -E '^(summary|totals):' "$out" | head -1 | awk '{print $2}')
  rm -f "$out"
  awk -v w="$what" -v ir="$ir" -v n="$steps" 'BEGIN { printf "%-9s %8.1f instructions/step (%d steps)\n", w, ir / n, n }'
done

#!/usr/bin/env bash
# Mutation testing of the core's physics with cargo-mutants (27.x): every mutant of the files
# given (default: the control laws, the plant, the pose, the trajectory and the metrics) must
# make some Rust test of ddwmr-core fail. Not part of .ci/run (hours for the whole set); run it on
# the files a change touches before submitting. Summary of the last full run: docs/mutants.md.
#
# Usage: bash scripts/mutants.sh [FILE...] [-- CARGO-MUTANTS-OPTION...]
#   bash scripts/mutants.sh crates/ddwmr-core/src/control/average.rs
#   bash scripts/mutants.sh crates/ddwmr-core/src/plant/mod.rs -- --shard 1/4
#   bash scripts/mutants.sh -- --list          (what would run, without running it)
# FILE may be a glob (quote it) relative to the repository root, as for `cargo mutants --file`.
#
# Two passes, each with its own output directory under target/mutants (ignored by git; set
# DDWMR_MUTANTS_OUT to put it elsewhere; a --shard k/n run gets its own, `…/shard-k-of-n`):
#   physics/mutants.out: the physics tests, i.e. the core's unit tests and the integration tests
#      that check values (hand values, independent references, closed-loop bounds, events). The
#      golden record hashes and the runtime/executor tests are left out of this pass: a hash
#      catches any change of the results, so a mutant only it catches is one the physics tests
#      would let through;
#   all/mutants.out: the mutants the first pass missed or timed out on, against every test of
#      the crate (`cargo test -p ddwmr-core --lib --tests`). What this pass misses, the whole
#      suite misses; what it catches was caught only by the hashes or the runtime tests.
# Each holds caught.txt, missed.txt, timeout.txt, unviable.txt (one mutant a line) and outcomes.json;
# the script prints the counts. DDWMR_MUTANTS_PASSES=1 runs the first pass only.
#
# Cost: one incremental build of the core and its test binaries per mutant (the `test` profile:
# opt-level 3, incremental) plus the tests until the first failure; doc tests are not run.
# About 8 s a mutant on two busy cores; --shard k/n splits a run across machines or sessions.
#
# Install once: cargo install cargo-mutants --locked --version '^27'
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo mutants --version >/dev/null 2>&1; then
  echo "scripts/mutants.sh: cargo-mutants is missing: cargo install cargo-mutants --locked --version '^27'" >&2
  exit 2
fi
version=$(cargo mutants --version | awk '{print $2}')
case "$version" in
  27.*) ;;
  *) echo "scripts/mutants.sh: cargo-mutants $version found, 27.x expected (results may differ)" >&2 ;;
esac

core=crates/ddwmr-core/src
files=()
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --) shift; extra=("$@"); break ;;
    -*) echo "scripts/mutants.sh: options go after --: $1" >&2; exit 2 ;;
    *) files+=("$1"); shift ;;
  esac
done
if [ ${#files[@]} -eq 0 ]; then
  files=("$core/control/*.rs" "$core/plant/*.rs" "$core/pose.rs" "$core/trajectory.rs" "$core/metrics.rs")
fi
file_args=()
for f in "${files[@]}"; do
  file_args+=(--file "$f")
done

out=${DDWMR_MUTANTS_OUT:-target/mutants}
list_only=0
next_is_shard=0
for a in ${extra[@]+"${extra[@]}"}; do
  if [ "$next_is_shard" -eq 1 ]; then
    out="$out/shard-${a%/*}-of-${a#*/}"
    next_is_shard=0
  fi
  case "$a" in
    --list | --list-files) list_only=1 ;;
    --shard) next_is_shard=1 ;;
    --shard=*) s=${a#--shard=}; out="$out/shard-${s%/*}-of-${s#*/}" ;;
  esac
done
mkdir -p "$out"
common=(
  --package ddwmr-core
  "${file_args[@]}"
  # A mutant that makes a loop endless (the root finder's bisection, say) is cut off: three
  # times the unmutated suite's time, at least 60 s; a build may take 10 minutes (the first one
  # compiles the dependencies).
  --timeout-multiplier 3
  --minimum-test-timeout 60
  --build-timeout 600
  # One mutant at a time: each build already uses every core.
  --jobs 1
  # The scratch copy starts from this tree's target/ (built dependencies), not from nothing.
  --copy-target true
  --colors never
)

# Pass 1: the physics tests.
# Every integration test of the core but these: the golden record hashes, and the runtime's
# (executor, pacing, watchdog, allocation) which check no physics and cost the most to build.
not_physics=" golden runtime control_task alloc_free "
physics=(--lib)
for t in crates/ddwmr-core/tests/*.rs; do
  t=$(basename "$t" .rs)
  case "$not_physics" in *" $t "*) ;; *) physics+=(--test "$t") ;; esac
done
status=0
cargo mutants "${common[@]}" --output "$out/physics" ${extra[@]+"${extra[@]}"} -- "${physics[@]}" || status=$?
if [ "$list_only" -eq 1 ]; then
  exit "$status"
fi

count() { if [ -f "$1" ]; then wc -l <"$1" | tr -d ' '; else echo 0; fi; }
summary() {
  local o="$1/mutants.out"
  echo "scripts/mutants.sh: $o: caught $(count "$o/caught.txt"), missed $(count "$o/missed.txt")," \
    "timeout $(count "$o/timeout.txt"), unviable $(count "$o/unviable.txt")"
}
summary "$out/physics"

# Pass 2: what pass 1 did not catch, against every test of the crate. cargo-mutants exit codes:
# 0 nothing missed, 2 some missed, 3 some timed out; anything else is an error.
rm -rf "$out/all"
if [ "${DDWMR_MUTANTS_PASSES:-2}" != 1 ] && { [ "$status" -eq 2 ] || [ "$status" -eq 3 ]; }; then
  # Each mutant by its exact name (file:line:col: description), regex-escaped and anchored.
  select=()
  while IFS= read -r name; do
    select+=(--re "^$(printf '%s' "$name" | sed 's/[][\\.*+?(){}|^$]/\\&/g')\$")
  done < <(cat "$out/physics/mutants.out/missed.txt" "$out/physics/mutants.out/timeout.txt" 2>/dev/null)
  status=0
  # The shard option (if any) is not repeated: the selection already is the shard's.
  rest=()
  skip=0
  for a in ${extra[@]+"${extra[@]}"}; do
    if [ "$skip" -eq 1 ]; then skip=0; continue; fi
    case "$a" in
      --shard) skip=1 ;;
      --shard=*) ;;
      *) rest+=("$a") ;;
    esac
  done
  cargo mutants "${common[@]}" --output "$out/all" "${select[@]}" ${rest[@]+"${rest[@]}"} -- --lib --tests \
    || status=$?
  summary "$out/all"
fi
exit "$status"

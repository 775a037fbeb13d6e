#!/usr/bin/env bash
# Mutation testing of the core's physics with cargo-mutants (27.x): every mutant of the files
# given (default: the control laws, the plant, the pose, the trajectory and the metrics) must
# make some Rust test of ddwmr-core fail. Not part of .ci/run (hours for the whole set); run it on
# the files a change touches before submitting. Figures of the last run: docs/mutants.md.
#
# Usage: bash scripts/mutants.sh [FILE...] [-- CARGO-MUTANTS-OPTION...]
#   bash scripts/mutants.sh crates/ddwmr-core/src/control/average.rs
#   bash scripts/mutants.sh 'crates/ddwmr-core/src/plant/*.rs' -- --shard 1/4
#   bash scripts/mutants.sh -- --list          (what would run, without running it)
# FILE may be a glob (quote it) relative to the repository root, as for `cargo mutants --file`.
#
# The mutants are built and tested in a private copy of the working tree (uncommitted changes
# included), target/mutants/tree, kept between runs so that each build is incremental; the tree
# itself is never modified. Four passes, each on what the one before did not catch, each with
# its own output directory (under target/mutants, ignored by git; DDWMR_MUTANTS_OUT puts it
# elsewhere; a --shard k/n run gets its own, `…/shard-k-of-n`):
#   unit/mutants.out     the core's unit tests (`--lib`): a build of one test binary, so cheap;
#   quick/mutants.out    the integration tests that check values and take under a second each
#                        (hand values, independent references, the plant against RK4, events'
#                        plumbing, validation): every file in crates/ddwmr-core/tests but the
#                        closed-loop ones below, the golden record hashes and the runtime's tests;
#   physics/mutants.out  the closed-loop tests (closed_loop, scenario_events, sensors). A hash
#                        catches any change of the results, so a mutant that only the last pass
#                        catches is one the physics tests would let through;
#   all/mutants.out      every test of the crate (`cargo test -p ddwmr-core --lib --tests`).
#                        What this pass misses, the whole suite misses; what it catches was
#                        caught only by the hashes or the runtime tests.
# Each holds caught.txt, missed.txt, timeout.txt, unviable.txt (one mutant a line),
# survivors.txt (what goes on) and outcomes.json; the script prints the counts of each pass.
# DDWMR_MUTANTS_JOBS (default 2) sets the jobs of the unit pass and of a later pass given 40 or
# more mutants; DDWMR_MUTANTS_RESUME=1 keeps a finished unit pass. With it,
# DDWMR_MUTANTS_AGAIN=REGEX first tests the unit pass's survivors whose names match REGEX (grep -E)
# again with the unit tests as they are now (after adding one for them), in unit-again/, and goes
# on with what is left.
#
# Cost: an incremental build of the core and the pass's test binaries per mutant (the `test`
# profile: opt-level 3, incremental; 1 for the unit pass) plus the tests; doc tests are not run.
# On two cores (2026-12-23): about 4 s a mutant in the unit pass (two jobs), 6–10 s in the quick
# pass and 15–25 s in the closed-loop one; the whole set is about three hours (docs/mutants.md).
# --shard k/n splits a run across machines or sessions. A run stopped during an in-place build
# can leave the copy's incremental cache inconsistent (the next baseline then fails to link, and
# the script stops saying so): rm -rf target/mutants/tree/target.
#
# Install once: cargo install cargo-mutants --locked --version '^27'
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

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
case "$out" in /*) ;; *) out="$root/$out" ;; esac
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

# The private copy: every tracked or untracked, not ignored file. Only files whose content
# differs are copied, and with a new modification time, so cargo rebuilds exactly what changed
# (a copy keeping an older time than the last build of a mutant would pass for built already).
# Files gone from the working tree go from the copy too.
tree="$root/target/mutants/tree"
mkdir -p "$tree"
wanted=$(mktemp)
trap 'rm -f "$wanted"' EXIT
git ls-files -z --cached --others --exclude-standard | while IFS= read -r -d '' f; do
  # Files only (a submodule's entry is a directory; deleted files are still listed as cached).
  if [ -f "$f" ] || [ -L "$f" ]; then
    printf '%s\n' "$f" >>"$wanted"
    if [ -L "$f" ]; then
      same=$([ "$(readlink "$f")" = "$(readlink "$tree/$f" 2>/dev/null)" ] && echo 1 || echo 0)
    else
      same=$(cmp -s "$f" "$tree/$f" && echo 1 || echo 0)
    fi
    if [ "$same" = 0 ]; then
      mkdir -p "$tree/$(dirname "$f")"
      rm -f "$tree/$f"
      cp -P "$f" "$tree/$f"
    fi
  fi
done
(cd "$tree" && find . -path ./target -prune -o \( -type f -o -type l \) -print | sed 's|^\./||') | sort \
  | comm -23 - <(sort "$wanted") | while IFS= read -r f; do rm -f "$tree/$f"; done

common=(
  # In place in the private copy, one mutant at a time (the unit pass instead runs two jobs,
  # see below; the later passes have few mutants, for which one incremental build beats two
  # copies' first builds).
  --dir "$tree"
  --in-place
  --package ddwmr-core
  "${file_args[@]}"
  # A mutant that makes a loop endless (the root finder's bisection, say) is cut off: three
  # times the unmutated pass's time, at least 60 s; a build may take 10 minutes (the first one
  # compiles the dependencies).
  --timeout-multiplier 3
  --minimum-test-timeout 60
  --build-timeout 600
  --colors never
)

count() { if [ -f "$1" ]; then wc -l <"$1" | tr -d ' '; else echo 0; fi; }
summary() {
  local o="$out/$1/mutants.out"
  echo "scripts/mutants.sh: $1 pass ($o): caught $(count "$o/caught.txt"), missed $(count "$o/missed.txt")," \
    "timeout $(count "$o/timeout.txt"), unviable $(count "$o/unviable.txt")"
}

# Every integration test of the core but these: the golden record hashes, and the runtime's
# (executor, pacing, watchdog, allocation), which check no physics and cost the most to build.
# The physics tests run in two passes, the quick ones first (under a second each), then the
# closed-loop ones that simulate whole scenarios, on what the quick ones let through.
not_physics=" golden runtime control_task alloc_free "
slow=" closed_loop scenario_events sensors "
quick=()
physics=()
for t in crates/ddwmr-core/tests/*.rs; do
  t=$(basename "$t" .rs)
  case "$not_physics" in *" $t "*) continue ;; esac
  case "$slow" in
    *" $t "*) physics+=(--test "$t") ;;
    *) quick+=(--test "$t") ;;
  esac
done

# The shard and the name filters are given to the first pass only: the later ones select its
# survivors by name (a filter given again would bring back what an earlier pass caught).
rest=()
skip=0
for a in ${extra[@]+"${extra[@]}"}; do
  if [ "$skip" -eq 1 ]; then skip=0; continue; fi
  case "$a" in
    --shard | --re | -F | --exclude-re | -E) skip=1 ;;
    --shard=* | --re=* | --exclude-re=*) ;;
    *) rest+=("$a") ;;
  esac
done

# The unit pass builds at opt-level 1: about three times faster to compile than the test
# profile's 3, and the unit tests still take seconds. (Rust does not reorder float operations at
# any level, so the results are the same bits.)
# No debug information in any pass (a quarter off each build; a failing test's message is all
# a pass needs).
export CARGO_PROFILE_TEST_DEBUG=0
status=0
# It runs two mutants at a time, each in its own copy (cargo-mutants makes them under the system's
# temporary directory; the first build in each compiles the dependencies): the builds of one
# mutant leave a core idle part of the time, so two jobs test about 1.6 times as many mutants an
# hour on two cores as one in place (measured 2026-12-23: 2.9 s against 4.7 s a mutant).
# DDWMR_MUTANTS_JOBS=1 builds in place in the private copy instead, incrementally between runs.
jobs=${DDWMR_MUTANTS_JOBS:-2}
unit=("${common[@]}")
if [ "$jobs" -gt 1 ]; then
  unit=()
  for a in "${common[@]}"; do
    [ "$a" = --in-place ] || unit+=("$a")
  done
  unit+=(--jobs "$jobs")
fi
# DDWMR_MUTANTS_RESUME=1 keeps a finished unit pass of the same files (same output directory) and
# goes on with the later passes: for a run stopped after the long first pass.
if [ "${DDWMR_MUTANTS_RESUME:-0}" = 1 ] && [ -f "$out/unit/mutants.out/outcomes.json" ] \
  && [ "$list_only" -eq 0 ]; then
  echo "scripts/mutants.sh: resuming after the unit pass in $out/unit"
  status=0
  [ "$(cat "$out/unit/mutants.out/missed.txt" "$out/unit/mutants.out/timeout.txt" 2>/dev/null | wc -l)" -gt 0 ] && status=2
else
  CARGO_PROFILE_TEST_OPT_LEVEL=1 cargo mutants "${unit[@]}" --output "$out/unit" ${extra[@]+"${extra[@]}"} -- --lib \
    || status=$?
fi
if [ "$list_only" -eq 1 ]; then
  exit "$status"
fi
summary unit

# cargo-mutants exit codes: 0 nothing missed, 2 some missed, 3 some timed out; anything else
# (4: the unmutated tree failed to build or pass its tests) means the pass tested nothing.
failed() { # pass status
  case "$2" in
    0 | 2 | 3) return 1 ;;
  esac
  echo "scripts/mutants.sh: the $1 pass failed (cargo-mutants exit $2): see $out/$1/mutants.out/debug.log" >&2
  return 0
}
if failed unit "$status"; then
  exit "$status"
fi

# What a pass leaves for the next: its missed and timed-out mutants among those it was given.
# (cargo-mutants 27.1 applies neither --re nor --exclude-re to the mutants that delete a field
# from a struct expression with `..base`: every later pass runs those again whatever it is given,
# so its lists are cut down to what it was given.)
survivors() { # pass given-list-or-empty
  local o="$out/$1/mutants.out"
  cat "$o/missed.txt" "$o/timeout.txt" 2>/dev/null | sort -u >"$o/survivors.txt"
  if [ -n "$2" ]; then
    sort -u "$2" | comm -12 - "$o/survivors.txt" >"$o/survivors.tmp"
    mv "$o/survivors.tmp" "$o/survivors.txt"
  fi
}
survivors unit ""

# The survivors by their exact names (file:line:col: description), regex-escaped and anchored.
select_from() { # list
  select=()
  while IFS= read -r name; do
    select+=(--re "^$(printf '%s' "$name" | sed 's/[][\\.*+?(){}|^$]/\\&/g')\$")
  done <"$1"
}

previous=unit
again=${DDWMR_MUTANTS_AGAIN:-}
if [ -n "$again" ] && [ "${DDWMR_MUTANTS_RESUME:-0}" = 1 ]; then
  rm -rf "${out:?}/unit-again"
  mkdir -p "$out/unit-again"
  grep -E -e "$again" "$out/unit/mutants.out/survivors.txt" >"$out/given-unit-again.txt" || true
  if [ "$(count "$out/given-unit-again.txt")" -gt 0 ]; then
    select_from "$out/given-unit-again.txt"
    status=0
    CARGO_PROFILE_TEST_OPT_LEVEL=1 cargo mutants "${common[@]}" --output "$out/unit-again" "${select[@]}" \
      ${rest[@]+"${rest[@]}"} -- --lib || status=$?
    if failed unit-again "$status"; then
      exit "$status"
    fi
    survivors unit-again "$out/given-unit-again.txt"
    summary unit-again
    # What goes on: the unit pass's survivors that were not tested again, and those that survived.
    { grep -v -x -F -f "$out/given-unit-again.txt" "$out/unit/mutants.out/survivors.txt" || true; } \
      | cat - "$out/unit-again/mutants.out/survivors.txt" | sort -u >"$out/unit-again/mutants.out/survivors.all"
    mv "$out/unit-again/mutants.out/survivors.all" "$out/unit-again/mutants.out/survivors.txt"
    [ "$(count "$out/unit-again/mutants.out/survivors.txt")" -gt 0 ] && status=2
    echo "scripts/mutants.sh: unit-again pass: $(count "$out/unit-again/mutants.out/survivors.txt") go on"
    previous=unit-again
  fi
fi
for pass in quick physics all; do
  rm -rf "${out:?}/$pass"
  if [ "$status" -ne 2 ] && [ "$status" -ne 3 ]; then
    break
  fi
  given="$out/$previous/mutants.out/survivors.txt"
  n_given=$(count "$given")
  if [ "$n_given" -eq 0 ]; then
    break
  fi
  select_from "$given"
  case "$pass" in
    quick) tests=("${quick[@]}") ;;
    physics) tests=("${physics[@]}") ;;
    *) tests=(--lib --tests) ;;
  esac
  # Many survivors: two jobs, as in the unit pass (each copy's first build at opt-level 3 costs
  # a few minutes, which a few dozen mutants repay); few: one, in place and incremental.
  args=("${common[@]}")
  if [ "$jobs" -gt 1 ] && [ "$n_given" -ge 40 ]; then
    args=("${unit[@]}")
  fi
  cp "$given" "$out/given-$pass.txt"
  status=0
  cargo mutants "${args[@]}" --output "$out/$pass" "${select[@]}" ${rest[@]+"${rest[@]}"} -- "${tests[@]}" \
    || status=$?
  if failed "$pass" "$status"; then
    exit "$status"
  fi
  survivors "$pass" "$out/given-$pass.txt"
  summary "$pass"
  echo "scripts/mutants.sh: $pass pass: $(count "$out/$pass/mutants.out/survivors.txt") of the $n_given given survive"
  previous=$pass
done
# Nothing left of what the passes were given: done, whatever the extra mutants above did.
if { [ "$status" -eq 2 ] || [ "$status" -eq 3 ]; } && [ "$(count "$out/$previous/mutants.out/survivors.txt")" -eq 0 ]; then
  status=0
fi
exit "$status"

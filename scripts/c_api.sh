#!/usr/bin/env bash
# The C API from C: builds libddwmr_ffi.a (the nostd profile: release that aborts, no std) with
# its panic handler calling an undefined function, links the C closed-loop test against it with
# gcc and --gc-sections (so the link itself fails if any panic path survived), and runs it on
# every golden run of
# tests/golden/record_hashes.json: each must end on the Rust Simulation's hash (runs_f32: the
# single-precision controller, on the f32 ControlTask's hash).
# Usage: bash scripts/c_api.sh   (called by .ci/run)
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v gcc >/dev/null; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends gcc libc6-dev >/dev/null
fi
cargo build -q -p ddwmr-ffi --profile nostd --features panic-free-proof
out=target/c-api
mkdir -p "$out"
gcc -std=c11 -O2 -Wall -Wextra -Werror -pedantic -Icrates/ddwmr-ffi/include \
  crates/ddwmr-ffi/tests/c/closed_loop.c target/nostd/libddwmr_ffi.a -Wl,--gc-sections -lm \
  -o "$out/closed_loop"
runs=$(python3 - <<'PY'
import json
doc = json.load(open("tests/golden/record_hashes.json"))
for r in doc["runs"]:
    print(r["scenario"], r["controller"], r["ticks"], r["hash"])
for r in doc["runs_f32"]:
    print(r["scenario"], r["controller"] + ":f32", r["ticks"], r["hash"])
# The prototype sensors' runs (the C plant has the ideal power stage): raw samples decoded by
# ddwmr_controller_step_raw.
for r in json.load(open("tests/golden/prototype_hashes.json"))["runs"]:
    if r["hardware"] == "sensors":
        print(f"prototype:{r['seed']}", r["controller"], r["ticks"], r["hash"])
PY
)
# shellcheck disable=SC2086  # one word per argument
"$out/closed_loop" $runs

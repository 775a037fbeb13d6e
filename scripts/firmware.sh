#!/usr/bin/env bash
# Firmware check: builds the closed loop for Cortex-M4F, M7 and M33 (firmware/), runs each under
# QEMU with the controller in the SysTick interrupt, and checks and prints
#   (a) the record-stream hashes of the paper's six runs against tests/golden/record_hashes.json
#       (M4F, M33: 2 s of each; M7: 3.5 s, past the load/supply step at 3 s), and of the
#       nominal run with the prototype hardware (sensors and power stage, 2 s) against
#       tests/golden/prototype_hashes.json — any mismatch fails;
#   (b) instructions per tick: controller, plant, closed loop; and new();
#   (c) flash and RAM (arm-none-eabi-size);
#   (d) the stack high-water mark (painted stack);
# and the same for the single-precision controller (f32 controller and reference robot, f64
# plant) on the M4F and M33: its record hashes against the golden file's runs_f32 (load-steps,
# 3.5 s, past the load step), its instructions per tick, and a disassembly of its step that must
# reach no software double-precision routine (__aeabi_d*, scripts/soft_double_calls.py);
# plus: the panic-free link proof (and its negative control), that a configuration error and a
# panic end QEMU with a non-zero exit code, and that the C API's archive builds for the M4F.
#
# Usage: bash scripts/firmware.sh        (called by .ci/run; installs what it needs)
#   DDWMR_FW_TOOLCHAIN=debian  use Debian's rustc-web/cargo-web 1.96 + build-std instead of
#                              rustup's precompiled Cortex-M targets (slower: core is rebuilt
#                              for each of the three builds)
#   DDWMR_FW_TICKS=N           ticks per run on the M4F and M33 (default 100000 = 2 s)
#   DDWMR_FW_TICKS_M7=N        ticks per run on the M7 (default 175000 = 3.5 s)
#   DDWMR_FW_TICKS_F32=N       ticks of the f32 runs on the M4F and M33 (default 175000)
# Every N must have golden entries. QEMU spends ~20 µs of host time per timer interrupt, so the
# windows are what keeps this under 5 minutes on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
elapsed() { echo "$(( $(date +%s) - start )) s"; }

fw_ticks=${DDWMR_FW_TICKS:-100000}
m7_ticks=${DDWMR_FW_TICKS_M7:-175000}
f32_ticks=${DDWMR_FW_TICKS_F32:-175000}
f32_scenario=load-steps
out=firmware/target/report
timeout_s=600

# ---- tools ---------------------------------------------------------------------------------
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
apt_install() {
  $sudo apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "$@" >/dev/null
}
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v arm-none-eabi-ld >/dev/null || missing+=(binutils-arm-none-eabi)
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"

targets=(thumbv7em-none-eabihf thumbv8m.main-none-eabihf)
build_std=()
use_debian=false
if [ "${DDWMR_FW_TOOLCHAIN:-rustup}" = debian ] || ! command -v rustup >/dev/null; then
  use_debian=true
elif ! { rustup target add "${targets[@]}" >/dev/null 2>&1 || rustup target add "${targets[@]}"; }; then
  # rustup's targets come from static.rust-lang.org; without it, Debian's packages do the job.
  echo "firmware: rustup could not add ${targets[*]}; falling back to Debian's toolchain" >&2
  use_debian=true
fi
if $use_debian; then
  # Debian: rustc-web, cargo-web and rust-web-src come from one source package (1.96 in the
  # security suite; the 1.85 in bookworm main is too old for nalgebra 0.35).
  command -v /usr/bin/cargo >/dev/null && [ -d /usr/lib/rustlib/src/rust/library ] \
    || apt_install rustc-web cargo-web rust-web-src
  export PATH=/usr/bin:/bin RUSTC_BOOTSTRAP=1
  build_std=(-Zbuild-std=core,compiler_builtins -Zbuild-std-features=compiler-builtins-mem)
fi
echo "firmware: $(cargo --version), $(qemu-system-arm --version | head -1) [$(elapsed)]"

# ---- build ---------------------------------------------------------------------------------
mkdir -p "$out"
cd firmware
# M4F and M33 in one cargo run (one job graph over both cores); the M7 build needs other
# codegen flags (its double-precision FPU), hence its own target directory, in parallel.
cargo build -q --release --target thumbv7em-none-eabihf --target thumbv8m.main-none-eabihf \
  --bin ddwmr-firmware "${build_std[@]}" >"target/report/build-m4f-m33.log" 2>&1 &
m4_build=$!
CARGO_TARGET_DIR=target/m7 RUSTFLAGS="-C link-arg=-Tlink.x -C target-cpu=cortex-m7" \
  cargo build -q --release --target thumbv7em-none-eabihf --bin ddwmr-firmware "${build_std[@]}" \
  >"target/report/build-m7.log" 2>&1 &
m7_build=$!
wait $m4_build || { cat target/report/build-m4f-m33.log; exit 1; }
wait $m7_build || { cat target/report/build-m7.log; exit 1; }
echo "firmware: built for M4F, M7, M33 [$(elapsed)]"

elf_m4f=target/thumbv7em-none-eabihf/release/ddwmr-firmware
elf_m33=target/thumbv8m.main-none-eabihf/release/ddwmr-firmware
elf_m7=target/m7/thumbv7em-none-eabihf/release/ddwmr-firmware

qemu() { # name machine cpu elf [semihosting args...]
  local name=$1 machine=$2 cpu=$3 elf=$4
  shift 4
  local args="arg=ddwmr-firmware"
  for a in "$@"; do args="$args,arg=$a"; done
  local t0=$SECONDS
  set +e
  timeout "$timeout_s" qemu-system-arm -machine "$machine" -cpu "$cpu" -nographic \
    -semihosting-config "enable=on,target=native,$args" -icount shift=0,sleep=off \
    -kernel "$elf" >"target/report/$name.log" 2>&1
  echo $? >"target/report/$name.rc"
  set -e
  echo $((SECONDS - t0)) >"target/report/$name.secs"
}

# A check that fails below exits at once: the QEMU runs still going are stopped with it (each
# job is a subshell running timeout, which passes the signal on to QEMU), not left to their
# timeout.
stop_runs() {
  local p
  for p in $(jobs -p); do
    pkill -TERM -P "$p" 2>/dev/null || true
    kill "$p" 2>/dev/null || true
  done
}
trap stop_runs EXIT

# The three cores at once (QEMU runs one core per process), the M4F and M33 in both precisions;
# the link proof meanwhile.
qemu m4f mps2-an386 cortex-m4 "$elf_m4f" "ticks=$fw_ticks" &
q1=$!
qemu m33 mps2-an505 cortex-m33 "$elf_m33" "ticks=$fw_ticks" &
q2=$!
qemu m7 mps2-an500 cortex-m7 "$elf_m7" "ticks=$m7_ticks" &
q3=$!
qemu m4f-f32 mps2-an386 cortex-m4 "$elf_m4f" f32 "scenario=$f32_scenario" "ticks=$f32_ticks" &
q4=$!
qemu m33-f32 mps2-an505 cortex-m33 "$elf_m33" f32 "scenario=$f32_scenario" "ticks=$f32_ticks" &
q5=$!

# ---- the single-precision step computes no double --------------------------------------------
# Every call the controller's step can reach, followed in the disassembly: no __aeabi_d* (or
# conversion into double) may remain. The f64 step and the f32 board task are shown for contrast
# (the board task's only double work is the seam's rounding of the f64 measurement and widening
# of the command).
roots=(ddwmr_controller_step_f32 ddwmr_controller_step_f64 ddwmr_board_task_step_f32 ddwmr_board_task_step_f64)
for core in m4f m33; do
  elf_var=elf_$core
  if ! python3 ../scripts/soft_double_calls.py "${!elf_var}" "${roots[@]}" \
    --require-zero ddwmr_controller_step_f32 >"target/report/$core.soft-double" 2>&1; then
    cat "target/report/$core.soft-double"
    echo "FAIL: $core: the f32 controller's step calls software double precision"
    exit 1
  fi
  sed "s/^/firmware: $core: /" "target/report/$core.soft-double"
done

# ---- panic-free link proof -----------------------------------------------------------------
if ! cargo build -q --release --target thumbv7em-none-eabihf --bin panic_free "${build_std[@]}" \
  >target/report/panic-free.log 2>&1; then
  cat target/report/panic-free.log
  echo "FAIL: the panic-free link proof failed: a panic path survived optimisation (see above)"
  exit 1
fi
if cargo build -q --release --target thumbv7em-none-eabihf --bin panic_free --features negative-control \
  "${build_std[@]}" >target/report/panic-free-negative.log 2>&1 \
  || ! grep -q ddwmr_panic_path_survived_optimisation target/report/panic-free-negative.log; then
  cat target/report/panic-free-negative.log
  echo "FAIL: the panic-free proof's negative control linked: the proof cannot detect a panic path"
  exit 1
fi
echo "firmware: panic-free link proof holds (and its negative control fails to link) [$(elapsed)]"

# The C API's archive for a Cortex-M4F (what a C firmware links; the workspace's nostd profile,
# release that aborts: no_std cannot unwind).
if ! (cd .. && cargo build -q -p ddwmr-ffi --profile nostd --target thumbv7em-none-eabihf "${build_std[@]}") \
  >target/report/ffi-thumbv7em.log 2>&1; then
  cat target/report/ffi-thumbv7em.log
  echo "FAIL: the C API does not build for thumbv7em-none-eabihf"
  exit 1
fi
echo "firmware: the C API archive builds for thumbv7em-none-eabihf [$(elapsed)]"

# ---- error exits ---------------------------------------------------------------------------
qemu m4f-config-error mps2-an386 cortex-m4 "$elf_m4f" config-error
qemu m4f-panic mps2-an386 cortex-m4 "$elf_m4f" panic

wait $q1 $q2 $q3 $q4 $q5
echo "firmware: QEMU runs finished [$(elapsed)]"
for core in m4f m7 m33; do
  elf_var=elf_$core
  arm-none-eabi-size "${!elf_var}" | tail -1 >"target/report/$core.size"
done
# One ELF per core holds both precisions.
cp target/report/m4f.size target/report/m4f-f32.size
cp target/report/m33.size target/report/m33-f32.size
cd ..

python3 - "$out" "$fw_ticks" "$m7_ticks" "$f32_ticks" "$f32_scenario" <<'PY'
"""Checks the QEMU logs against the golden hashes and prints the figures."""
import json
import re
import sys
from pathlib import Path

out, fw_ticks, m7_ticks, f32_ticks = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
f32_scenario_name = sys.argv[5]
doc = json.loads(Path("tests/golden/record_hashes.json").read_text())
golden = {(r["scenario"], r["controller"], r["ticks"]): r["hash"] for r in doc["runs"]}
golden_f32 = {(r["scenario"], r["controller"], r["ticks"]): r["hash"] for r in doc["runs_f32"]}
# The prototype hardware's runs (sensors through the measurement chain and the power stage).
golden_proto = {(r["hardware"], r["scenario"], r["controller"], r["ticks"]): r["hash"]
                for r in json.loads(Path("tests/golden/prototype_hashes.json").read_text())["runs"]}
# log name -> (label, machine, ticks, golden table, runs expected)
cores = {"m4f": ("Cortex-M4F", "mps2-an386", fw_ticks, golden, 6),
         "m7": ("Cortex-M7", "mps2-an500", m7_ticks, golden, 6),
         "m33": ("Cortex-M33", "mps2-an505", fw_ticks, golden, 6),
         "m4f-f32": ("Cortex-M4F", "mps2-an386", f32_ticks, golden_f32, 2),
         "m33-f32": ("Cortex-M33", "mps2-an505", f32_ticks, golden_f32, 2)}
errors = []


def fields(line):
    return dict(kv.split("=", 1) for kv in line.split() if "=" in kv)


for name, want in (("m4f-config-error", "configuration error: rate_hz = 0"), ("m4f-panic", "panic")):
    rc = int((out / f"{name}.rc").read_text())
    log = (out / f"{name}.log").read_text()
    if rc == 0 or want not in log:
        errors.append(f"{name}: expected a non-zero exit and '{want}', got exit {rc}: {log.strip()}")
    else:
        print(f"firmware: {name}: exit {rc}, '{log.strip().splitlines()[-1]}'")

rows = {}
for core, (label, machine, ticks, table, expected) in cores.items():
    rc = int((out / f"{core}.rc").read_text())
    log = (out / f"{core}.log").read_text()
    lines = log.splitlines()
    secs = (out / f"{core}.secs").read_text().strip()
    print(f"firmware: {core}: QEMU ran {secs} s (exit {rc})")
    if rc != 0 or "done" not in lines:
        errors.append(f"{core}: QEMU exit {rc} (124 = timeout); log:\n{log}")
        continue
    seen = 0
    for l in lines:
        if l.startswith("hash "):
            _, sc, ctrl, rate, n, h = l.split()
            key = (sc, ctrl, int(n))
            if float(rate) != 50_000 or key not in table:
                errors.append(f"{core}: no golden hash for {l}")
            elif table[key] != h:
                errors.append(f"{core}: {sc}/{ctrl} over {n} ticks: {h} != golden {table[key]}")
            else:
                seen += 1
            print(f"firmware: {core:<7} {sc:<13} {ctrl:<9} {n:>7} {h} "
                  f"{'ok' if table.get(key) == h else 'MISMATCH'}")
    if seen != expected:
        errors.append(f"{core}: {seen} of {expected} runs matched the golden hashes")
    if table is golden:  # the double-precision builds also run the prototype hardware
        proto = 0
        for l in lines:
            if l.startswith("hash-prototype "):
                _, hw, sc, ctrl, rate, n, h = l.split()
                want = golden_proto.get((hw, sc, ctrl, int(n)))
                ok = want == h and float(rate) == 50_000
                proto += ok
                if not ok:
                    errors.append(f"{core}: prototype {hw} {sc}/{ctrl} over {n} ticks: {h} != golden {want}")
                print(f"firmware: {core:<7} prototype-{hw:<3} {sc:<7} {ctrl:<9} {n:>7} {h} "
                      f"{'ok' if ok else 'MISMATCH'}")
        if proto != 2:
            errors.append(f"{core}: {proto} of 2 prototype runs matched tests/golden/prototype_hashes.json")
    runs = {(l.split()[1], l.split()[2]): fields(l) for l in lines if l.startswith("run ")}
    lev = {l.split()[1]: fields(l) for l in lines if l.startswith("levels ")}
    board = {l.split()[1]: fields(l) for l in lines if l.startswith("board ")}
    head = fields(next(l for l in lines if l.startswith("ddwmr-firmware ")))
    stack = fields(next(l for l in lines if l.startswith("stack ")))
    sizes = fields(next(l for l in lines if l.startswith("sizes ")))
    text, data, bss = (int(x) for x in (out / f"{core}.size").read_text().split()[:3])
    worst = {c: max(int(f["loop_max"]) for (_, cc), f in runs.items() if cc == c) for c in ("switched", "average")}
    scen = "nominal" if ("nominal", "switched") in runs else next(iter(runs))[0]
    nom_s, nom_a = runs[(scen, "switched")], runs[(scen, "average")]
    load = runs.get(("load-steps", "switched"), nom_s)
    rows[core] = dict(label=label, machine=machine, ticks=ticks, ipc=head["insns_per_count"],
                      board_s=board["switched"]["task_mean"], board_a=board["average"]["task_mean"],
                      board_s_max=board["switched"]["task_max"], board_a_max=board["average"]["task_max"],
                      new_board=board["switched"]["new_task"], board_size=sizes["board_task"],
                      ctrl_size=sizes["controller"],
                      ctrl_s=lev["switched"]["controller_mean"], ctrl_a=lev["average"]["controller_mean"],
                      ctrl_s_max=lev["switched"]["controller_max"], ctrl_a_max=lev["average"]["controller_max"],
                      plant=lev["switched"]["plant_mean"], plant_max=lev["switched"]["plant_max"],
                      loop_s=nom_s["loop_mean"], loop_a=nom_a["loop_mean"], loop_s_max=worst["switched"],
                      loop_a_max=worst["average"], record=nom_s["record_hash_mean"],
                      new_ctrl=lev["switched"]["new_controller"], new_plant=lev["switched"]["new_plant"],
                      new_task=nom_s["new_control_task"], new_io=nom_s["new_plant_io"],
                      new_io_load=load["new_plant_io"], text=text, data=data, bss=bss,
                      stack=stack["high_water"], isr=stack["isr"], task=sizes["task"])

def line(label, key):
    print(f"| {label} | " + " | ".join(f"{round(float(rows[c][key])):,}" for c in cols) + " |")


if rows:
    cols = [c for c in ("m4f", "m7", "m33") if c in rows]
    print()
    print("| per tick / size | " + " | ".join(f"{rows[c]['label']} ({rows[c]['machine']})" for c in cols) + " |")
    print("|---|" + "---:|" * len(cols))
    line("controller, switched (mean instructions)", "ctrl_s")
    line("controller, switched (worst tick)", "ctrl_s_max")
    line("controller, average (mean)", "ctrl_a")
    line("controller, average (worst tick)", "ctrl_a_max")
    line("plant (mean)", "plant")
    line("plant (worst tick)", "plant_max")
    line("board task: controller + reference + watchdog, switched (mean)", "board_s")
    line("board task, switched (worst tick)", "board_s_max")
    line("board task, average (mean)", "board_a")
    line("board task, average (worst tick)", "board_a_max")
    line("closed loop through the seam, switched (mean)", "loop_s")
    line("closed loop, switched (worst tick)", "loop_s_max")
    line("closed loop, average (mean)", "loop_a")
    line("closed loop, average (worst tick)", "loop_a_max")
    line("record + hash (mean, not part of the loop)", "record")
    line("Controller::new", "new_ctrl")
    line("Plant::new", "new_plant")
    line("ControlTask::new", "new_task")
    line("PlantIo::new (nominal)", "new_io")
    line("PlantIo::new (load-steps: + 1 reserved R)", "new_io_load")
    line(".text (bytes)", "text")
    line(".data (bytes)", "data")
    line(".bss (bytes)", "bss")
    line("stack high-water, whole run (bytes)", "stack")
    line("stack used by the SysTick handler (bytes)", "isr")
    line("size_of ControlTask<PlantIo> (bytes)", "task")
    print()
    print("(instructions counted with SysTick under qemu -icount shift=0: "
          + ", ".join(f"{rows[c]['label']} {rows[c]['ipc']} per count" for c in cols)
          + "; worst ticks and new() to within one count)")

    cols = [c for c in ("m4f-f32", "m33-f32") if c in rows]
    if cols:
        print()
        print("Single precision (f32 controller and reference robot; the simulated plant stays f64):")
        print()
        print("| per tick / size | " + " | ".join(f"{rows[c]['label']} ({rows[c]['machine']})" for c in cols) + " |")
        print("|---|" + "---:|" * len(cols))
        line("controller, switched (mean instructions)", "ctrl_s")
        line("controller, switched (worst tick)", "ctrl_s_max")
        line("controller, average (mean)", "ctrl_a")
        line("controller, average (worst tick)", "ctrl_a_max")
        line("board task: controller + reference + watchdog, switched (mean)", "board_s")
        line("board task, switched (worst tick)", "board_s_max")
        line("board task, average (mean)", "board_a")
        line("board task, average (worst tick)", "board_a_max")
        line(f"closed loop through the seam (f64 plant), switched (mean, {f32_scenario_name})", "loop_s")
        line("closed loop, switched (worst tick)", "loop_s_max")
        line("closed loop, average (mean)", "loop_a")
        line("closed loop, average (worst tick)", "loop_a_max")
        line("record + hash (mean, not part of the loop)", "record")
        line("Controller::<f32>::with_precision", "new_ctrl")
        line("ControlTask::<_, f32>::with_precision (board task)", "new_board")
        line("size_of Controller<f32> (bytes)", "ctrl_size")
        line("size_of ControlTask<board I/O, f32> (bytes)", "board_size")
        line("stack used by the SysTick handler (bytes)", "isr")

if errors:
    print("\n".join(f"FAIL: {e}" for e in errors))
    sys.exit(1)
print("firmware: every core matched the golden hashes")
PY
echo "firmware: done in $(elapsed)"

#!/usr/bin/env bash
# Packaging check (called by .ci/run): builds the wheel with the command users type and the
# sdist; installs the wheel into fresh virtual environments with no cargo on PATH (every CPython
# >= 3.10 found, the abi3 wheel must install on each) and smoke-tests it: import, step(), a Rust
# panic surfacing as PanicException, `ddwmr run nominal --seconds 0.5`; then builds the wheel
# again from the sdist alone, which proves the sdist holds everything the build needs.
# Uses the active environment's maturin and pip. Output: target/package/.
# Usage: bash scripts/package.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=$root/target/package
rm -rf "$out"
mkdir -p "$out"

python -m maturin build --release --out "$out/wheel"
python -m maturin sdist --out "$out/sdist"
wheel=$(ls "$out"/wheel/*.whl)
sdist=$(ls "$out"/sdist/*.tar.gz)
name=$(basename "$wheel")
# One wheel for CPython 3.10 and later (abi3), with the manylinux tag maturin's audit found.
case "$name" in
  ddwmr-*-cp310-abi3-manylinux_*.whl) echo "package.sh: wheel $name" ;;
  *) echo "package.sh: unexpected wheel tags: $name" >&2; exit 1 ;;
esac

# No cargo, rustc or source tree in sight: the wheel alone must work. The venv's own bin/ is
# the whole PATH (its python links to the base interpreter by absolute path).
tools=$out/empty-bin
mkdir -p "$tools"
bare_path=$tools

smoke() { # smoke VENV: the installed package, run from outside the source tree
  local venv=$1
  (
    cd "$out"
    export PATH="$venv/bin:$bare_path"
    unset PYTHONPATH
    export RUST_BACKTRACE=0
    for tool in cargo rustc maturin; do
      if command -v "$tool" >/dev/null; then
        echo "package.sh: $tool is on PATH ($PATH); cannot show the wheel works without it" >&2
        exit 1
      fi
    done
    python - <<'PY'
import ddwmr
import ddwmr._ddwmr as compiled

assert "site-packages" in ddwmr.__file__, ddwmr.__file__
record = ddwmr.Simulation().step()
assert record.tick == 0 and record.fault is False, record
try:
    compiled._panic_for_test("smoke test")
except BaseException as exc:  # noqa: BLE001 - PanicException derives from BaseException
    assert type(exc).__name__ == "PanicException", type(exc)
else:
    raise AssertionError("no PanicException")
print(f"package.sh: import, step() and PanicException ok on {ddwmr.__file__}")
PY
    ddwmr run nominal --seconds 0.5 >/dev/null
    echo "package.sh: ddwmr run nominal --seconds 0.5 ok"
  )
}

found=0
for minor in 10 11 12 13 14 15; do
  py=$(command -v "python3.$minor" || true)
  [ -n "$py" ] && "$py" -c 'import sys; raise SystemExit(sys.version_info < (3, 10))' 2>/dev/null || continue
  venv=$out/venv-3.$minor
  "$py" -m venv "$venv"
  PATH="$venv/bin:$bare_path" "$venv/bin/python" -m pip install --quiet "$wheel"
  smoke "$venv"
  found=$((found + 1))
done
if [ "$found" -eq 0 ]; then
  venv=$out/venv
  python3 -m venv "$venv"
  PATH="$venv/bin:$bare_path" "$venv/bin/python" -m pip install --quiet "$wheel"
  smoke "$venv"
fi

# The sdist alone: pip unpacks it into a temporary folder and builds there.
python -m pip wheel --quiet --no-deps --no-build-isolation --wheel-dir "$out/from-sdist" "$sdist"
rebuilt=$(ls "$out"/from-sdist/*.whl)
case "$(basename "$rebuilt")" in
  ddwmr-*-cp310-abi3-*.whl) echo "package.sh: built $(basename "$rebuilt") from $(basename "$sdist")" ;;
  *) echo "package.sh: unexpected wheel from the sdist: $rebuilt" >&2; exit 1 ;;
esac
venv=$out/venv-sdist
python3 -m venv "$venv"
PATH="$venv/bin:$bare_path" "$venv/bin/python" -m pip install --quiet "$rebuilt"
smoke "$venv"

"""Packaging: one abi3 wheel for CPython >= 3.10, and a Rust panic is a Python exception.

The build commands the README and CONTRIBUTING.md give (`maturin build --release`,
`pip install .`, `maturin develop --release`) all use Cargo's `release` profile, so that profile
must unwind (pyo3 turns an unwinding panic into `PanicException`; with `panic = "abort"` the
interpreter dies). The no_std proof has its own abort profile. `scripts/package.sh` (CI) builds
the wheel with `maturin build --release`, installs it without cargo and checks the same
behaviour from outside the source tree.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import ddwmr._ddwmr as compiled

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_a_rust_panic_is_a_python_exception_not_an_abort() -> None:
    # In a child process: an abort would kill it (SIGABRT), not this test run.
    code = (
        "import ddwmr._ddwmr as c\n"
        "try:\n"
        "    c._panic_for_test('deliberate')\n"
        "except BaseException as e:\n"
        "    print(type(e).__name__, e)\n"
        "print('alive')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, (proc.returncode, proc.stderr)
    assert proc.stdout.splitlines() == ["PanicException deliberate", "alive"]


def test_the_profiles_the_documented_builds_use_unwind() -> None:
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text(encoding="utf-8"))
    profiles = cargo["profile"]
    assert profiles["release"].get("panic", "unwind") == "unwind"
    assert profiles["nostd"] == {"inherits": "release", "panic": "abort"}
    maturin = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["maturin"]
    # A profile here would replace `release` for `pip install .` only; none is set.
    assert "profile" not in maturin
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "cargo build -p ddwmr-nostd-check --profile nostd" in ci
    assert "bash scripts/package.sh" in ci


def test_the_extension_is_built_for_the_stable_abi() -> None:
    binding = tomllib.loads((ROOT / "crates" / "ddwmr-py" / "Cargo.toml").read_text(encoding="utf-8"))
    assert "abi3-py310" in binding["dependencies"]["pyo3"]["features"]
    assert Path(compiled.__file__).name == "_ddwmr.abi3.so"

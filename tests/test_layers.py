"""The core's modules only depend downwards (checked on the source, outside unit tests).

Layers, bottom up: maths, errors, lanes, poses, parameters, trajectory and scenarios; then the
plant and the control code side by side (neither sees the other: controllers get a
`Measurement`); the I/O seam; the measurement chain (`sensors`, on the plant's side: it reads
the plant's state and produces the controller's `Measurement`); the closed loop (`sim`,
`plant_io`) and what reads its records (`metrics`, `hash`, `trace`); the runtime on top.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "crates" / "ddwmr-core" / "src"
USE = re.compile(r"\bcrate::(\w+)")

# module -> modules of the crate it must not use (`names`, the front ends' option names, sits
# above control and plant)
FORBIDDEN: dict[str, set[str]] = {
    "control": {"plant", "plant_io", "io", "sim", "metrics", "hash", "names", "runtime", "sensors"},
    "plant": {"control", "plant_io", "io", "sim", "metrics", "hash", "names", "runtime", "sensors"},
    "io": {"plant", "plant_io", "sim", "metrics", "hash", "runtime", "sensors"},
    "sensors": {"sim", "plant_io", "metrics", "hash", "trace", "names", "runtime"},
    "trajectory": {"control", "plant", "plant_io", "io", "sim", "runtime", "sensors"},
    "scenario": {"control", "plant", "plant_io", "io", "sim", "runtime", "sensors"},
    "params": {"control", "plant", "plant_io", "io", "sim", "trajectory", "scenario", "runtime"},
    "sim": {"runtime"},
    "trace": {"runtime"},
    "plant_io": {"runtime"},
    "metrics": {"runtime"},
    "hash": {"runtime"},
    "names": {"runtime"},
    "error": {"control", "plant", "plant_io", "io", "sim", "names", "runtime", "params", "scenario"},
}


def _module_of(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _code(path: Path) -> str:
    """The file without its unit tests and comments (doc links may point anywhere)."""
    text = path.read_text(encoding="utf-8").split("#[cfg(test)]", 1)[0]
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def _uses(path: Path) -> set[str]:
    return set(USE.findall(_code(path)))


SOURCES = sorted(SRC.rglob("*.rs"))


def test_sources_found() -> None:
    modules = {_module_of(p) for p in SOURCES}
    assert set(FORBIDDEN) <= modules


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(SRC)))
def test_module_points_down(path: Path) -> None:
    module = _module_of(path)
    bad = _uses(path) & FORBIDDEN.get(module, set())
    if module != "runtime" and path.name != "lib.rs":
        bad |= _uses(path) & {"runtime"}  # nothing below the runtime uses it
    assert not bad, f"{path.relative_to(SRC)} ({module}) uses crate::{', crate::'.join(sorted(bad))}"


def test_the_check_sees_a_violation(tmp_path: Path) -> None:
    # A controller file that reaches into the plant must be caught.
    fake = tmp_path / "x.rs"
    fake.write_text("use crate::plant::PlantState; // ok in a comment: crate::runtime\n", encoding="utf-8")
    assert _uses(fake) == {"plant"}

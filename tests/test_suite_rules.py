"""Rules for the suite itself. A test module that skips itself when the compiled package or
an extra (pyarrow, distributed) is missing turns a broken build into a green run; `.ci/run`
installs all of them, so a missing one must fail the import instead."""

from __future__ import annotations

import re
from pathlib import Path

TESTS = Path(__file__).resolve().parent
SKIPPING = re.compile(r"importorskip|skip\([^)]*allow_module_level")


def test_no_module_skips_itself_on_a_missing_import() -> None:
    offenders = [f"{p.relative_to(TESTS)}:{n}" for p in sorted(TESTS.rglob("*.py")) if p.name != Path(__file__).name
                 for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if SKIPPING.search(line)]
    assert offenders == []


def test_the_rule_sees_a_skip() -> None:
    assert SKIPPING.search('x = pytest.importorskip("ddwmr._ddwmr")')
    assert SKIPPING.search('pytest.skip("not built", allow_module_level=True)')
    assert not SKIPPING.search('pytest.skip("the console script is not on PATH")')

"""Every document the repository cites exists: no reference to a file users do not have.

Scans the tracked text files for mentions of ``*.md`` files and for relative markdown links,
and checks that each resolves to a file in the repository; ``docs/model.md §N`` references must
name a section that docs/model.md has.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "docs" / "model.md"
TEXT_SUFFIXES = {".md", ".rs", ".py", ".pyi", ".toml", ".sh", ".txt", ".cfg", ".yml", ".yaml", ""}
# Names that look like documents but are files the program writes, not documents it cites.
# Written by `ddwmr reproduce` / `ddwmr ablation` into their output folders.
GENERATED = {"report.md", "ablation.md"}

# The specification the project was built from is not shipped: cite docs/model.md instead.
SPEC = re.compile(r"\bDESIGN\b")
MD_MENTION = re.compile(r"(?<![\w/.-])((?:[\w.-]+/)*[\w.-]+\.md)\b")
MD_LINK = re.compile(r"\]\(([^)\s]+)\)")
MODEL_SECTION = re.compile(r"docs/model\.md\s+§(\d+(?:\.\d+)?)")
HEADING = re.compile(r"^#{2,4}\s+(\d+(?:\.\d+)?)[.\s]", re.MULTILINE)


def _tracked_files() -> list[Path]:
    try:
        # Tracked and new (not ignored) files: a document added in a working tree counts.
        cmd = ["git", "ls-files", "--cached", "--others", "--exclude-standard"]
        out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
        files = [ROOT / line for line in out.splitlines()]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "target", "__pycache__", ".hypothesis", ".ruff_cache"}
        files = [p for p in ROOT.rglob("*") if p.is_file() and not skip.intersection(p.relative_to(ROOT).parts)]
    this = Path(__file__).resolve()  # its own examples below are not references
    return [p for p in files if p.suffix in TEXT_SUFFIXES and p.is_file() and p.resolve() != this]


def _text_files() -> list[tuple[Path, str]]:
    out = []
    for path in _tracked_files():
        try:
            out.append((path, path.read_text(encoding="utf-8")))
        except UnicodeDecodeError:
            continue
    return out


FILES = _text_files()
NAMES = {p.name for p in _tracked_files()}


def _resolves(source: Path, target: str) -> bool:
    target = target.split("#", 1)[0]
    if not target:
        return True  # an anchor in the same document
    if "/" not in target and target in NAMES:
        return True  # a bare file name (e.g. joined as ROOT / "docs" / name in code)
    return (source.parent / target).exists() or (ROOT / target).exists()


def test_the_scan_sees_the_repository() -> None:
    names = {p.relative_to(ROOT).as_posix() for p, _ in FILES}
    assert {"README.md", "docs/model.md", "crates/ddwmr-core/src/lib.rs", "python/ddwmr/cli.py"} <= names


def test_no_reference_to_the_unshipped_specification() -> None:
    found = [
        f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}"
        for path, text in FILES
        for m in SPEC.finditer(text)
    ]
    assert not found, "cite docs/model.md instead:\n" + "\n".join(found)


def test_every_mentioned_document_exists() -> None:
    missing = [
        f"{path.relative_to(ROOT)}: {name}"
        for path, text in FILES
        for name in MD_MENTION.findall(text)
        if Path(name).name not in GENERATED and not _resolves(path, name)
    ]
    assert not missing, "references to documents not in the repository:\n" + "\n".join(missing)


def test_every_relative_markdown_link_resolves() -> None:
    broken = []
    for path, text in FILES:
        if path.suffix != ".md":
            continue
        for target in MD_LINK.findall(text):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto: ...
                continue
            if not _resolves(path, target):
                broken.append(f"{path.relative_to(ROOT)}: {target}")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_model_sections_cited_exist() -> None:
    sections = set(HEADING.findall(MODEL.read_text(encoding="utf-8")))
    assert {"1", "2", "2.1", "3", "7"} <= sections
    unknown = [
        f"{path.relative_to(ROOT)}: §{ref}"
        for path, text in FILES
        for ref in MODEL_SECTION.findall(text)
        if ref not in sections
    ]
    assert not unknown, "docs/model.md has no such section:\n" + "\n".join(unknown)


@pytest.mark.parametrize(
    ("text", "found"),
    [
        ("see SPEC.md §2", ["SPEC.md"]),
        ("see [the model](docs/model.md#3-the-plant)", ["docs/model.md"]),
        ("the file paper.md next to it", ["paper.md"]),
        ("a path like crates/x/y.rs", []),
    ],
)
def test_mention_pattern(text: str, found: list[str]) -> None:
    # The scan above is only as good as its pattern: it must see plain and linked mentions.
    assert MD_MENTION.findall(text) == found
    assert SPEC.search("(DESIGN §7)") and not SPEC.search("the design model")

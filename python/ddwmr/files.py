"""Output files written whole or not at all, and paths checked before any work.

Every file ``ddwmr`` writes goes to a temporary name in the target's folder (same suffix, so
numpy and matplotlib pick the format from it) and is renamed over the target only when it is
complete: an interrupted or failed run leaves the previous file, or none, never half of one.
:class:`Staging` renames a set of files at the end, after all of them were written.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType

from ddwmr import interrupts

__all__ = ["OutputError", "Staging", "check_writable", "staged"]


class OutputError(ValueError):
    """An output path that cannot be written (checked before anything runs)."""


def _temporary(target: Path) -> Path:
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=f".tmp{target.suffix}")
    os.close(fd)
    return Path(name)


def check_writable(path: str | Path) -> Path:
    """`path` as a Path, once a file can be created next to it (its folder exists and is
    writable, and it is not itself a folder); else :class:`OutputError`."""
    target = Path(path)
    folder = target.parent
    if target.is_dir():
        raise OutputError(f"{target}: is a folder, not a file")
    if not folder.is_dir():
        raise OutputError(f"{target}: the folder {folder} does not exist")
    try:
        _temporary(target).unlink()
    except OSError as exc:
        raise OutputError(f"{target}: cannot write in {folder} ({exc.strerror or exc})") from exc
    return target


@contextlib.contextmanager
def staged(path: str | Path) -> Iterator[Path]:
    """A temporary path next to `path` to write to: renamed to `path` when the block ends
    normally, removed when it raises."""
    with Staging() as stage:
        yield stage.path(path)


class Staging:
    """Temporary paths for several outputs, renamed into place together by :meth:`commit` (or
    on leaving the ``with`` block normally); :meth:`discard` (or an exception) removes them."""

    def __init__(self) -> None:
        self._pending: list[tuple[Path, Path]] = []

    def path(self, target: str | Path) -> Path:
        """Where to write what will become `target`."""
        target = Path(target)
        tmp = _temporary(target)
        self._pending.append((tmp, target))
        return tmp

    def commit(self) -> None:
        interrupts.check()  # a Ctrl-C whose KeyboardInterrupt was swallowed still stops here
        for tmp, target in self._pending:
            os.replace(tmp, target)
        self._pending.clear()

    def discard(self) -> None:
        for tmp, _ in self._pending:
            with contextlib.suppress(OSError):
                tmp.unlink()
        self._pending.clear()

    def __enter__(self) -> Staging:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if kind is None:
            try:
                self.commit()
            finally:
                self.discard()  # whatever a failed rename left
        else:
            self.discard()

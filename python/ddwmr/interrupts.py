"""Ctrl-C that is not lost.

Python turns SIGINT into a KeyboardInterrupt at the next bytecode. Raised where it cannot
propagate (inside an argument conversion of a compiled call, which reports it as "Exception
ignored" and goes on), the exception is gone, and a command would run to its end and write its
outputs. While :func:`watched` is active, SIGINT also leaves a note, and :func:`check` raises
KeyboardInterrupt again where a command is about to commit something (:class:`ddwmr.files.Staging`
checks before it renames any output into place).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

_seen = False


def handler(signum: int, frame: FrameType | None) -> None:
    """The SIGINT handler :func:`watched` installs: notes the signal, then does what Python's
    default handler does (raises KeyboardInterrupt)."""
    global _seen
    _seen = True
    signal.default_int_handler(signum, frame)


def is_python_default(current: object) -> bool:
    """Whether `current` (a SIGINT handler) is Python's default one or :func:`handler`, which
    behaves as it does."""
    return current is signal.default_int_handler or current is handler


@contextlib.contextmanager
def watched() -> Iterator[None]:
    """Within the block, a SIGINT is noted as well as raised. Only where Python's default
    handler is in place and on the main thread; a program's own handler (or SIGINT ignored) is
    left alone, and :func:`check` then never raises."""
    global _seen
    _seen = False
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        _seen = False


def check() -> None:
    """Raises KeyboardInterrupt if a SIGINT arrived within :func:`watched`, even one whose
    exception was swallowed on its way."""
    if _seen:
        raise KeyboardInterrupt

"""Helpers for tests that interrupt a child process."""

from __future__ import annotations

import signal


def default_sigint() -> None:
    """A `preexec_fn` that starts the child with SIGINT at its default, as a terminal would: a
    child of a shell running the suite in the background inherits SIGINT ignored, and Python
    then installs no KeyboardInterrupt handler, so Ctrl-C would not stop it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)

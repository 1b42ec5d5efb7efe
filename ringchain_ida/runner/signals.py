"""Ctrl-C, SIGTERM and SIGHUP during a run: stop, keep the points computed so far, exit 128 + signal.

Python turns SIGINT (Ctrl-C) into ``KeyboardInterrupt``; SIGTERM (``kill``, a batch system's
time limit) and SIGHUP (the terminal closed) would end the process at once and lose every
point.  Inside :func:`handled` they raise :class:`Terminated`, a ``KeyboardInterrupt``, so the
same path runs for all three: the sweep in progress stops, the partial result is written to
``<out>/<name>/partial/`` and the command exits with 128 + the signal number (130 for
SIGINT, 143 for SIGTERM, 129 for SIGHUP).  The signal received is also recorded
(:func:`received`): a solver library that turns the exception raised in one of its callbacks
into a failure flag still gives an interrupted run, not a solver failure.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_NAMES = {"SIGINT": "interrupted (Ctrl-C)", "SIGTERM": "terminated (SIGTERM)", "SIGHUP": "hung up (SIGHUP)"}
_CAUGHT = [getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP arrived; handled like Ctrl-C.  ``signum`` is the signal's number."""

    def __init__(self, signum: int) -> None:
        super().__init__(describe(signum))
        self.signum = signum


class _State:
    received: int | None = None


def received() -> int | None:
    """The number of the first SIGINT / SIGTERM / SIGHUP received inside :func:`handled`, or None."""
    return _State.received


def describe(signum: int | None) -> str:
    """``interrupted (Ctrl-C)``, ``terminated (SIGTERM)``, ...; Ctrl-C's text for None."""
    if signum is None:
        return _NAMES["SIGINT"]
    try:
        name = signal.Signals(signum).name
    except ValueError:
        return f"stopped by signal {signum}"
    return _NAMES.get(name, f"stopped by {name}")


def exit_code(signum: int | None = None) -> int:
    """128 + the signal number (of ``signum``, else of the signal received; SIGINT if none)."""
    signum = signum if signum is not None else received()
    return 128 + int(signum if signum is not None else signal.SIGINT)


def _on_signal(signum: int, frame: FrameType | None) -> None:
    if _State.received is None:
        _State.received = signum
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


@contextmanager
def handled() -> Iterator[None]:
    """Within the block SIGTERM and SIGHUP raise :class:`Terminated`; SIGINT is recorded too.

    The earlier handlers are put back afterwards (only the main thread can set them; elsewhere
    this does nothing).  A SIGINT handler set by someone else (not Python's default) is kept.
    """
    _State.received = None
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old: dict[int, object] = {}
    try:
        for s in _CAUGHT:
            old[s] = signal.signal(s, _on_signal)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            old[signal.SIGINT] = signal.signal(signal.SIGINT, _on_signal)
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)  # type: ignore[arg-type]

"""Progress reporting: a tqdm bar on a terminal, a few plain lines otherwise (CI, logs, pipes), none when quiet.

``make_progress()`` returns a :class:`~ringchain_ida.experiments.base.Progress` callable,
``progress(iterable, total=None, desc="")``.  Plain mode prints at most about 10 lines per
loop to stderr, ``desc: 40/400 (10%) 3.2 s`` (for a loop of unknown length: at 1, 2, 4, 8, ...
items and at the end).  ``make_progress(quiet=True)`` (``--quiet``) prints nothing at all.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable, Iterator
from typing import IO, Any

from ..experiments.base import Progress, no_progress

_FALSE = ("", "0", "false", "no", "off")


def in_ci() -> bool:
    """Is the CI environment variable set (CI=true on GitHub Actions, GitLab, ...)?"""
    return os.environ.get("CI", "").strip().lower() not in _FALSE


def interactive(stream: IO[str] | None = None) -> bool:
    """Does ``stream`` (stderr) go to a terminal, outside CI?"""
    stream = sys.stderr if stream is None else stream
    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):
        tty = False
    return tty and not in_ci()


def _length(items: Iterable, total: int | None) -> int | None:
    if total is not None:
        return int(total)
    try:
        return len(items)  # type: ignore[arg-type]
    except TypeError:
        return None


class PlainProgress:
    """Plain-line progress to ``stream`` (default stderr), about ``lines`` lines per loop."""

    def __init__(self, stream: IO[str] | None = None, lines: int = 10) -> None:
        self.stream, self.lines = stream, max(1, lines)

    def _say(self, text: str) -> None:
        stream = self.stream if self.stream is not None else sys.stderr
        print(text, file=stream, flush=True)

    def __call__(self, items: Iterable, total: int | None = None, desc: str = "") -> Iterator[Any]:
        n = _length(items, total)
        label = f"{desc}: " if desc else ""
        t0 = time.perf_counter()
        done, last = 0, 0
        next_unknown = 1
        for item in items:
            yield item
            done += 1
            if n:
                tick = done * self.lines // n  # which tenth we are in
                if tick > last or done == n:
                    last = tick
                    pct = 100.0 * done / n
                    self._say(f"{label}{done}/{n} ({pct:.0f}%) {time.perf_counter() - t0:.1f} s")
            elif done >= next_unknown:
                next_unknown *= 2
                self._say(f"{label}{done} {time.perf_counter() - t0:.1f} s")
        if not n and done and done != next_unknown // 2:
            self._say(f"{label}{done} done {time.perf_counter() - t0:.1f} s")


class BarProgress:
    """A tqdm bar per loop (nested loops get nested bars that vanish when done)."""

    def __init__(self) -> None:
        self.depth = 0

    def __call__(self, items: Iterable, total: int | None = None, desc: str = "") -> Iterator[Any]:
        from tqdm import tqdm

        self.depth += 1
        try:
            bar = tqdm(
                items,
                total=_length(items, total),
                desc=desc or None,
                file=sys.stderr,
                leave=self.depth == 1,
                position=self.depth - 1,
                dynamic_ncols=True,
            )
            try:
                yield from bar
            finally:
                bar.close()
        finally:
            self.depth -= 1


def make_progress(quiet: bool = False, bars: bool | None = None) -> Progress:
    """A Progress: nothing if ``quiet``; else tqdm bars (``bars`` True) or plain lines (False).

    ``bars=None`` picks bars on a terminal outside CI and plain lines otherwise (logs, pipes).
    """
    if quiet:
        return no_progress
    if bars is None:
        bars = interactive()
    return BarProgress() if bars else PlainProgress()

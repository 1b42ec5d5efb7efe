"""What every experiment returns: named results, tables for CSV, solver statistics."""

from __future__ import annotations

import copy
import weakref
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

_MEMO: weakref.WeakKeyDictionary[Any, dict[Hashable, Any]] = weakref.WeakKeyDictionary()


def memo[T](owner: Any, key: Hashable, compute: Callable[[], T]) -> T:
    """A deterministic sub-study's result, computed once per ``owner`` (the run's ``SteadySolver``) and copied out.

    Panels of one run that need the same exact value (a ``critical_vs`` grid and the fold curve's check
    against it) share one computation; ``key`` must hold everything the result depends on.  The cache dies
    with the owner, so nothing outlives the run.
    """
    store = _MEMO.setdefault(owner, {})
    if key not in store:
        store[key] = compute()
    return copy.deepcopy(store[key])


def remember[T](owner: Any, key: Hashable, value: T) -> T:
    """Store a result computed elsewhere (e.g. by a worker process) under ``key`` for ``memo``."""
    _MEMO.setdefault(owner, {})[key] = copy.deepcopy(value)
    return value


@dataclass
class Table:
    """A CSV table: ``columns`` with ``units`` (one per column) and rows of numbers."""

    name: str
    columns: list[str]
    units: list[str]
    rows: list[list[float]] = field(default_factory=list)

    def add(self, *values: float | None) -> None:
        """One row; None (a value not computed) is stored as NaN."""
        self.rows.append([float("nan") if v is None else float(v) for v in values])

    def extend(self, rows: np.ndarray) -> None:
        """Add many rows at once (an array of shape (n, len(columns)))."""
        self.rows.extend(np.asarray(rows, float).tolist())

    def column(self, name: str) -> np.ndarray:
        """One column by name, as a float array."""
        k = self.columns.index(name)
        return np.array([row[k] for row in self.rows], float)


@dataclass
class ExperimentResult:
    """Named summary ``results`` (JSON-serialisable), ``tables``, ``stats``, and plot data.

    ``partial`` marks a result cut short (Ctrl-C or a solver failure); ``reason`` says why.
    """

    results: dict[str, Any] = field(default_factory=dict)
    tables: list[Table] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)
    plot_data: dict[str, Any] = field(default_factory=dict)
    partial: bool = False
    reason: str | None = None

    def merge(self, other: ExperimentResult, key: str | None = None) -> None:
        """Add another panel's result (its results nested under ``key`` if given)."""
        _deep_update(self.results.setdefault(key, {}) if key else self.results, other.results)
        self.tables.extend(other.tables)
        for k, v in other.stats.items():
            if isinstance(v, (int, float)) and isinstance(self.stats.get(k, 0), (int, float)):
                self.stats[k] = self.stats.get(k, 0) + v
            else:
                self.stats[k] = v
        self.plot_data.update(other.plot_data)
        if other.partial:
            self.partial, self.reason = True, other.reason


def _deep_update(into: dict, new: dict) -> None:
    """Merge nested dicts (two panels may both add profiles); other values are replaced."""
    for k, v in new.items():
        if isinstance(v, dict) and isinstance(into.get(k), dict):
            _deep_update(into[k], v)
        else:
            into[k] = v


class ExperimentAborted(Exception):
    """A run stopped early; ``result`` holds what was computed so far (``partial`` set)."""

    def __init__(self, reason: str, result: ExperimentResult) -> None:
        super().__init__(reason)
        self.reason = reason
        result.partial, result.reason = True, reason
        self.result = result


class Progress(Protocol):
    """A progress reporter: ``progress(iterable, total, desc)`` yields the items."""

    def __call__(self, items: Iterable, total: int | None = None, desc: str = "") -> Iterable: ...


def no_progress(items: Iterable, total: int | None = None, desc: str = "") -> Iterable:
    return items


NULLS = "nulls"
"""The key of the dict {result path: reason} next to results that could not be computed."""


def set_null(results: dict[str, Any], key: str, reason: str) -> None:
    """``results[key] = None`` with its ``reason`` in ``results["nulls"]`` (the one null mechanism).

    ``key`` may be a dotted path below ``results`` (``critical_vs_P.3.upper``): the value there is
    set by the caller; only the reason is recorded under that path.  A quantity that could not be
    computed is never a number: it is null, and its reason says why (``runner.checks.nulls``
    lists them, a check against one fails, ``run`` names each on stderr).
    """
    if "." not in key:
        results[key] = None
    results.setdefault(NULLS, {})[key] = reason

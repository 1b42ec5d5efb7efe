"""Reproduction checks: compare results with the config's ``expect`` entries.

Each ``Expect`` gives a dotted ``quantity`` path into the results (dict keys; list indices
as numbers, ``fold.F.0`` or ``fold.F[0]``; a key that itself contains dots, e.g. ``"0.002"``,
is matched too), a reference ``value`` (a number, or the dotted path of another result) and
an absolute ``tol``.  Status of a row:

``pass``             |measured - expected| <= tol (up to 1e-9 relative rounding slack); with
                     ``relation: greater`` measured > expected + tol, ``less`` measured < expected - tol
``fail``             otherwise (also when measured is not finite)
``known deviation``  would fail, but the entry's ``deviation`` gives the reason; not a failure
``missing``          the quantity (or the reference path) is not in the results, or not a number

A listed deviation that nevertheless passes is reported as ``pass`` with a note.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from .schema import Config

PASS, FAIL, DEVIATION, MISSING = "pass", "fail", "known deviation", "missing"
FAILING = (FAIL, MISSING)


class _Missing(LookupError):
    pass


def _tokens(path: str) -> list[str]:
    return [t for t in re.sub(r"\[(-?\d+)\]", r".\1", path).split(".") if t != ""]


def lookup(results: Any, path: str) -> Any:
    """The value at dotted ``path`` in ``results``; LookupError with a clear message if absent."""
    tokens = _tokens(path)
    if not tokens:
        raise _Missing("empty path")
    node, done = results, []
    i = 0
    while i < len(tokens):
        if isinstance(node, dict):
            for j in range(len(tokens), i, -1):  # longest key first: keys may contain dots
                key = ".".join(tokens[i:j])
                if key in node:
                    node, i = node[key], j
                    done.append(key)
                    break
            else:
                where = ".".join(done) or "the results"
                keys = ", ".join(map(str, list(node)[:12])) + (", ..." if len(node) > 12 else "")
                raise _Missing(f"no key {tokens[i]!r} in {where} (keys: {keys or 'none'})")
        elif isinstance(node, (list, tuple)):
            tok = tokens[i]
            if not re.fullmatch(r"-?\d+", tok):
                raise _Missing(f"{'.'.join(done)} is a list; {tok!r} is not an index")
            k = int(tok)
            if not -len(node) <= k < len(node):
                raise _Missing(f"{'.'.join(done)} has {len(node)} entries, no index {k}")
            node, i = node[k], i + 1
            done.append(tok)
        else:
            raise _Missing(f"{'.'.join(done)} is a {type(node).__name__}, it has no {tokens[i]!r}")
    return node


def _number(x: Any) -> float | None:
    if isinstance(x, bool):
        return float(x)
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, (np.integer, np.floating, np.bool_)) or (isinstance(x, np.ndarray) and x.ndim == 0):
        try:
            return float(x)
        except (TypeError, ValueError):
            return None
    return None


def _as_float(text: str) -> float | None:
    """A numeric string ('1e-3': YAML 1.1 reads exponents without a dot as strings)."""
    try:
        return float(text)
    except ValueError:
        return None


def _resolve(results: dict[str, Any], path: str, what: str) -> tuple[float | None, str | None]:
    try:
        value = lookup(results, path)
    except LookupError as e:
        return None, f"{what} {path!r} not found: {e.args[0]}"
    num = _number(value)
    if num is None:
        return None, f"{what} {path!r} is not a number ({type(value).__name__})"
    return num, None


def evaluate(config: Config, results: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per ``config.expect`` entry (see the module docstring for the statuses)."""
    rows = []
    for e in config.expect:
        row: dict[str, Any] = {
            "quantity": e.quantity, "expected": None, "reference": None, "tol": e.tol, "relation": e.relation,
            "measured": None,
            "difference": None, "status": MISSING, "source": e.source, "tol_reason": e.tol_reason,
            "deviation": e.deviation, "note": None,
        }
        rows.append(row)
        notes = []
        expected: float | None
        if isinstance(e.value, str) and _as_float(e.value) is None:
            row["reference"] = e.value
            expected, note = _resolve(results, e.value, "reference")
            if note:
                notes.append(note)
        else:
            expected = float(e.value) if not isinstance(e.value, str) else _as_float(e.value)
        measured, note = _resolve(results, e.quantity, "quantity")
        if note:
            notes.append(note)
        row["expected"], row["measured"] = expected, measured
        if expected is None or measured is None:
            row["note"] = "; ".join(notes)
            continue
        diff = measured - expected
        row["difference"] = diff
        # Slack of 1e-9 relative: grid values such as 1.6 - 1.595 are one step only up to rounding.
        if e.relation == "greater":
            ok = math.isfinite(diff) and diff > e.tol
        elif e.relation == "less":
            ok = math.isfinite(diff) and -diff > e.tol
        else:
            ok = math.isfinite(diff) and abs(diff) <= e.tol * (1 + 1e-9) + 1e-15 * abs(expected)
        if ok:
            row["status"] = PASS
            if e.deviation:
                row["note"] = "listed as a known deviation, but within tolerance"
        elif e.deviation:
            row["status"] = DEVIATION
            row["note"] = e.deviation
        else:
            row["status"] = FAIL
            if not math.isfinite(diff):
                row["note"] = "not finite"
    return rows


def failed(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows that count as failures (``fail`` or ``missing``)."""
    return [r for r in rows if r["status"] in FAILING]


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.6g}"
    return str(x)


def format_table(rows: list[dict[str, Any]]) -> str:
    """An aligned text table: quantity, expected, tolerance, measured, status (+ notes below)."""
    if not rows:
        return "(no checks)"
    head = ["quantity", "expected", "tolerance", "measured", "status"]
    body = []
    notes = []
    for r in rows:
        expected = _fmt(r["expected"])
        if r.get("reference"):
            expected = f"{r['reference']} = {expected}" if r["expected"] is not None else r["reference"]
        status = r["status"]
        if r.get("note"):
            notes.append(r["note"])
            status += f" [{len(notes)}]"
        rel = {"greater": "> +", "less": "< -"}.get(r.get("relation", "equal"), "±")
        body.append([r["quantity"], expected, f"{rel}{_fmt(r['tol'])}", _fmt(r["measured"]), status])
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    right = {1, 2, 3}

    def line(cells: list[str]) -> str:
        return "  ".join(c.rjust(w) if i in right else c.ljust(w)
                         for i, (c, w) in enumerate(zip(cells, widths, strict=True))).rstrip()

    out = [line(head), line(["-" * w for w in widths]), *map(line, body)]
    out += [f"[{i}] {n}" for i, n in enumerate(notes, 1)]
    counts = {s: sum(r["status"] == s for r in rows) for s in (PASS, FAIL, DEVIATION, MISSING)}
    out.append(", ".join(f"{n} {s}" for s, n in counts.items() if n))
    return "\n".join(out)

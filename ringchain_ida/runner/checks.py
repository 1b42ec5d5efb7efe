"""Compare a run's results with the config's ``expect`` entries.

Each ``Expect`` gives a dotted ``quantity`` path into the results (dict keys; list indices
as numbers, ``fold.F.0`` or ``fold.F[0]``; a key that itself contains dots, e.g. ``"0.002"``,
is matched too), a reference ``value`` (a number, or the dotted path of another result) and
an absolute ``tol`` (or one in a natural unit: ``tol_unit``).  Status of a row:

``pass``             |measured - expected| <= tol (up to 1e-9 relative rounding slack); with
                     ``relation: greater`` measured > expected + tol, ``less`` measured < expected - tol
``fail``             otherwise (also when measured is not finite, and ALWAYS when the quantity or
                     the reference is a null result: its reason, from the results' ``nulls``, is
                     the note; a listed deviation does not excuse a null)
``known deviation``  would fail, but the entry's ``deviation`` gives the reason; not a failure
``not applicable``   the entry's ``applies_at`` parameters differ from the config's model (a paper's
                     number checked at other parameters); reported, not a failure
``missing``          the quantity (or the reference path) is not in the results, or not a number

A listed deviation that nevertheless passes is reported as ``pass`` with a note.

Null results: a quantity that could not be computed is null, and its reason is recorded in a
``nulls`` dict {path below that dict: reason} next to it (``experiments.base.set_null``).
``nulls(results)`` lists every null leaf of a result tree with its reason (or "no reason given").
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..experiments.base import NULLS
from .schema import Config

PASS, FAIL, DEVIATION, MISSING, NOT_APPLICABLE = "pass", "fail", "known deviation", "missing", "not applicable"
FAILING = (FAIL, MISSING)
NO_REASON = "no reason given"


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


def _is_null(x: Any) -> bool:
    return x is None or (isinstance(x, float) and math.isnan(x))


def nulls(results: Any) -> list[tuple[str, str]]:
    """Every null (None or NaN) leaf of ``results`` as (dotted path, reason), in tree order.

    The reason is looked up in the ``nulls`` dicts on the way down (a ``nulls`` dict at path
    ``a`` explains ``a.<its key>``); "no reason given" if none does.  ``nulls`` dicts themselves
    are not results.
    """
    out: list[tuple[str, str]] = []

    def walk(node: Any, path: str, reasons: list[tuple[str, dict]]) -> None:
        if isinstance(node, dict):
            here = node.get(NULLS)
            if isinstance(here, dict):
                reasons = [*reasons, (path, here)]
            for k, v in node.items():
                if k == NULLS:
                    continue
                walk(v, f"{path}.{k}" if path else str(k), reasons)
        elif isinstance(node, (list, tuple)):
            for i, v in enumerate(node):
                walk(v, f"{path}.{i}" if path else str(i), reasons)
        elif _is_null(node):
            out.append((path, _reason(path, reasons)))

    walk(results, "", [])
    return out


def _reason(path: str, reasons: list[tuple[str, dict]]) -> str:
    for prefix, table in reversed(reasons):  # the innermost explanation first
        rel = path[len(prefix) + 1 :] if prefix else path
        if (not prefix or path.startswith(prefix + ".")) and rel in table:
            return str(table[rel])
    return NO_REASON


def null_reason(results: Any, path: str) -> str:
    """Why the result at ``path`` is null (its reason in a ``nulls`` dict above it)."""
    tokens = _tokens(path)
    reasons: list[tuple[str, dict]] = []
    node, done = results, []
    i = 0
    while i < len(tokens) and isinstance(node, (dict, list, tuple)):
        if isinstance(node, dict):
            if isinstance(node.get(NULLS), dict):
                reasons.append((".".join(done), node[NULLS]))
            for j in range(len(tokens), i, -1):
                key = ".".join(tokens[i:j])
                if key in node:
                    node, i = node[key], j
                    done.append(key)
                    break
            else:
                break
        else:
            try:
                node, i = node[int(tokens[i])], i + 1
            except (ValueError, IndexError):
                break
            done.append(tokens[i - 1])
    return _reason(".".join(done), reasons)


class _Null(LookupError):
    pass


def _resolve(results: dict[str, Any], path: str, what: str) -> tuple[float | None, str | None]:
    try:
        value = lookup(results, path)
    except LookupError as e:
        return None, f"{what} {path!r} not found: {e.args[0]}"
    if _is_null(value):
        raise _Null(f"{what} {path!r} is null: {null_reason(results, path)}")
    num = _number(value)
    if num is None:
        return None, f"{what} {path!r} is not a number ({type(value).__name__})"
    return num, None


def _not_applicable(config: Config, e: Any) -> str | None:
    """Why the entry does not apply to this config's model (None if it does)."""
    if not e.applies_at:
        return None
    have = config.model.model_dump()
    differ = []
    for k, v in e.applies_at.items():
        a, _, b = k.partition("/")
        h = have.get(a)
        if b and isinstance(h, (int, float)) and isinstance(have.get(b), (int, float)) and have[b]:
            h = h / have[b]
        if not isinstance(h, (int, float)) or abs(float(h) - float(v)) > 1e-12 * max(abs(float(v)), 1e-300):
            differ.append(
                f"{k} = {h:g} (the reference holds at {k} = {v:g})" if isinstance(h, (int, float)) else f"{k} = {h}"
            )
    return "the reference value holds at other parameters: " + ", ".join(differ) if differ else None


def evaluate(config: Config, results: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per ``config.expect`` entry (see the module docstring for the statuses)."""
    rows = []
    model = None
    for e in config.expect:
        row: dict[str, Any] = {
            "quantity": e.quantity,
            "expected": None,
            "reference": None,
            "tol": e.tol,
            "relation": e.relation,
            "measured": None,
            "difference": None,
            "status": MISSING,
            "source": e.source,
            "tol_reason": e.tol_reason,
            "deviation": e.deviation,
            "note": None,
        }
        rows.append(row)
        if e.tol_unit is not None:
            model = model or config.model.build()
            unit = model.length_scale if e.tol_unit == "length" else model.parameter_scale(e.tol_unit)
            row["tol"] = e.tol * unit
            row["tol_unit"] = e.tol_unit
        tol = row["tol"]
        na = _not_applicable(config, e)
        if na is not None:
            row["status"], row["note"] = NOT_APPLICABLE, na
            try:
                row["measured"] = _resolve(results, e.quantity, "quantity")[0]
            except _Null:
                pass
            continue
        notes = []
        expected: float | None
        try:
            if isinstance(e.value, str) and _as_float(e.value) is None:
                row["reference"] = e.value
                expected, note = _resolve(results, e.value, "reference")
                if note:
                    notes.append(note)
            else:
                expected = float(e.value) if not isinstance(e.value, str) else _as_float(e.value)
            measured, note = _resolve(results, e.quantity, "quantity")
        except _Null as null:
            row["status"], row["note"] = FAIL, str(null.args[0])
            continue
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
            ok = math.isfinite(diff) and diff > tol
        elif e.relation == "less":
            ok = math.isfinite(diff) and -diff > tol
        else:
            ok = math.isfinite(diff) and abs(diff) <= tol * (1 + 1e-9) + 1e-15 * abs(expected)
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
        return "  ".join(
            c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    out = [line(head), line(["-" * w for w in widths]), *map(line, body)]
    out += [f"[{i}] {n}" for i, n in enumerate(notes, 1)]
    counts = {s: sum(r["status"] == s for r in rows) for s in (PASS, FAIL, DEVIATION, NOT_APPLICABLE, MISSING)}
    out.append(", ".join(f"{n} {s}" for s, n in counts.items() if n))
    return "\n".join(out)

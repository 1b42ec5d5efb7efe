"""Compare the results of two sets of summaries (e.g. before and after a refactor), number by number.

    python tools/compare_summaries.py OLD_DIR NEW_DIR [--tol 1e-9]

Every numeric leaf of ``results`` in OLD_DIR/<config>/summary.json is compared with the same
path in NEW_DIR: relative difference |a - b| / max(|a|, |b|, 1e-300) (absolute below 1e-12).
Prints each path that differs by more than ``tol`` or is missing, and a summary line per
config; exit 1 if any number differs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


def leaves(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from leaves(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, obj


def differ(a, b, tol: float) -> float | None:
    """The relative difference if above tol (or a type/None mismatch as inf), else None."""
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None or b is None:
        return None if a == b else math.inf
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) and math.isnan(b):
            return None
        d = abs(a - b)
        if d <= 1e-12:
            return None
        rel = d / max(abs(a), abs(b), 1e-300)
        return rel if rel > tol else None
    return None if a == b else math.inf


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--show", type=int, default=8, help="paths shown per config")
    a = ap.parse_args()
    bad = 0
    for old in sorted(a.old.glob("*/summary.json")):
        name = old.parent.name
        new = a.new / name / "summary.json"
        if not new.exists():
            print(f"{name}: missing in {a.new}")
            bad += 1
            continue
        ro = dict(leaves(json.loads(old.read_text())["results"]))
        rn = dict(leaves(json.loads(new.read_text())["results"]))
        diffs = []
        for k, v in ro.items():
            if k not in rn:
                diffs.append((k, "missing"))
                continue
            d = differ(v, rn[k], a.tol)
            if d is not None:
                diffs.append((k, f"{v!r} -> {rn[k]!r} (rel {d:.1e})"))
        added = sorted(set(rn) - set(ro))
        worst = (
            max(
                (differ(v, rn.get(k), 0.0) or 0.0)
                for k, v in ro.items()
                if k in rn and isinstance(v, (int, float)) and not isinstance(v, bool)
            )
            if ro
            else 0.0
        )
        print(
            f"{name}: {len(ro)} values, {len(diffs)} differ by > {a.tol:g}, {len(added)} added; "
            f"largest relative difference {worst:.1e}"
        )
        for k, msg in diffs[: a.show]:
            print(f"    {k}: {msg}")
        bad += bool(diffs)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

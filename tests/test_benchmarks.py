"""Each benchmark script runs at a tiny size (``--quick``) and prints its tables; no timings are checked."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


def run_quick(name: str) -> str:
    """Run ``benchmarks/<name>.py --quick`` in a fresh interpreter and return its stdout."""
    res = subprocess.run([sys.executable, str(BENCH / f"{name}.py"), "--quick"],
                         capture_output=True, text=True, timeout=120, cwd=BENCH.parent)
    assert res.returncode == 0, res.stderr[-3000:]
    return res.stdout


@pytest.mark.parametrize("name, expect", [
    ("steady_state", ["KINSOL Newton", "floor: band LU+solve", "scipy BDF / Newton", "Euler / Newton",
                      "SUNDIALS (KINSOL, band LU)"]),
    ("scaling", ["Exponent of time vs N", "Peak memory", "ru_maxrss"]),
    ("profile_kernels", ["jacobian_blocks", "local, sparse map", "End to end"]),
])
def test_benchmark_runs_quick(name: str, expect: list[str]) -> None:
    out = run_quick(name)
    assert out.startswith("machine: nproc=")
    for text in expect:
        assert text in out, f"{text!r} missing from the output of {name}.py"

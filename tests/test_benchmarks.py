"""Each benchmark script runs at a tiny size (``--quick``) and prints its tables; no timings are checked."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"


def run_quick(name: str) -> str:
    """Run ``benchmarks/<name>.py --quick`` in a fresh interpreter and return its stdout."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    res = subprocess.run(
        [sys.executable, str(BENCH / f"{name}.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
        env=env,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return res.stdout


@pytest.mark.parametrize(
    "name, expect",
    [
        (
            "steady_state",
            [
                "KINSOL Newton",
                "floor: band LU+solve",
                "Newton / floor",
                "scipy BDF / CVODE relax (sparse)",
                "SUNDIALS (KINSOL, band LU)",
            ],
        ),
        (
            "scaling",
            ["Exponent of time vs N", "Peak memory", "ru_maxrss", "One steady state from the circle", "peak RSS"],
        ),
        ("fig6", ["scipy / package", "Same numbers", "release_phi0"]),
        ("cvode_band", ["sundials4py band analytic, alone", "scipy BDF / this", "max|y - relax y| (alone)"]),
        ("all_configs", ["TOTAL", "critical_vs_P", "load factor"]),
        ("continuation", ["natural / continuation", "continue_model"]),
        ("labels", ["label warm / Newton", "label cold"]),
        ("dask_speedup", ["speed-up on 2 dask workers", "dask rows equal serial rows: True"]),
        ("profile_misses", ["phase of fig6 end to end", "function (largest cumulative)", "warm labels"]),
        ("targets", ["| target", "Newton within 3x the band-LU floor", "label(warm=previous) <= 1 Newton solve"]),
    ],
)
def test_benchmark_runs_quick(name: str, expect: list[str]) -> None:
    out = run_quick(name)
    assert out.startswith("machine: nproc=")
    for text in expect:
        assert text in out, f"{text!r} missing from the output of {name}.py"


def test_scipy_baseline_quick_agrees_with_itself() -> None:
    """The scipy baseline of fig6 runs at N = 64 and finds a fold above the release (hysteresis)."""
    import json

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    res = subprocess.run(
        [sys.executable, str(BENCH / "scipy_baseline.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
        env=env,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    doc = json.loads(res.stdout)
    r = doc["results"]
    assert r["fold_phi0"] > r["release_phi0"] > 0
    assert abs(r["continuation_release_phi0"] - r["release_phi0"]) < 1e-8

"""fig6 end to end against the independent scipy implementation (``scipy_baseline.py``), interleaved.

    python benchmarks/fig6.py [--rounds 3]
    python benchmarks/fig6.py --quick        # N = 64, a few points (test suite; no timing target)

Each round runs, in fresh interpreters and alternately (the order rotates each round):

* ``package``: ``python -m ringchain_ida run configs/fig6.yaml --quiet --out TMP`` (interpreter start,
  imports, numba cache loads, the three panels, the figure and the files);
* ``scipy``: ``python benchmarks/scipy_baseline.py`` (interpreter start, imports, the same panels with
  scipy's solvers and the same numbers of points, no figure).

Wall time of each command and its CPU time (``RUSAGE_CHILDREN``) are recorded; the table shows
the medians and the ratio scipy / package from the same run.  Targets: package <= 2.5 s, and
scipy / package >= 8.  The baseline's numbers are compared with the package's summary (fold,
release, zeros, loop thresholds, continuation cross-checks) to show that both compute the same.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import CALIBRATION_QUIET, Clock, calibrate, fmt_time, machine_line, med, table

ROOT = Path(__file__).resolve().parent.parent


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")


def _timed(cmd: list[str]) -> tuple[float, float, str]:
    """(wall, cpu of the child, stdout) of one command."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode not in (0, 1):  # 1: the run finished with a failed check (reported, not a crash)
        raise RuntimeError(f"{' '.join(cmd)} failed ({res.returncode}):\n{res.stderr[-3000:]}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), res.stdout


def package_cmd(out: Path, quick: bool) -> list[str]:
    cmd = [sys.executable, "-m", "ringchain_ida", "run", str(ROOT / "configs/fig6.yaml"), "--quiet", "--out", str(out)]
    if quick:  # a tiny fig6 as scipy_baseline.py --quick: N = 64, P = 10/N, X from 0.97 R to 0.01 R, few points
        cmd += [
            "--set",
            "units=absolute",  # the X range below is in lengths, as scipy_baseline.py's
            "--set",
            "model.N=64",
            "--set",
            "model.P=0.15625",
            "--set",
            "panels.ab_fixed_x.X_points=5",
            "--set",
            "panels.ab_fixed_x.X_max=0.2459013124786038",
            "--set",
            "panels.ab_fixed_x.X_min=0.0025350650770990086",
            "--set",
            "panels.ab_fixed_x.curves=[1.51]",
            "--set",
            "panels.c_loop.step=0.1",
            "--set",
            "panels.c_loop.stop=1.7",
            "--set",
            "panels.c_loop.back_to=1.5",
            "--set",
            "panels.continuation.ds_max=0.5",
            "--set",
            "panels.continuation.compare_at=[]",
        ]
    return cmd


def measure(rounds: int = 3, quick: bool = False) -> dict:
    """Interleaved rounds of both commands; medians, ratio, the two result sets, the load."""
    times: dict[str, list[tuple[float, float]]] = {"package": [], "scipy": []}
    cal: list[float] = []
    outs: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        base_json = Path(tmp) / "baseline.json"
        cmds = {
            "package": package_cmd(Path(tmp) / "out", quick),
            "scipy": [sys.executable, str(ROOT / "benchmarks/scipy_baseline.py"), "--out", str(base_json)]
            + (["--quick"] if quick else []),
        }
        names = list(cmds)
        for r in range(rounds):
            for name in names[r % 2 :] + names[: r % 2]:
                cal.append(calibrate(3))
                w, c, so = _timed(cmds[name])
                times[name].append((w, c))
                outs[name] = so
                print(f"  round {r + 1}: {name} {w:.2f} s (cpu {c:.2f} s)", file=sys.stderr, flush=True)
        summary = json.loads((Path(tmp) / "out/fig6/summary.json").read_text())
        baseline = json.loads(base_json.read_text())
    T = {k: med([w for w, _ in v]) for k, v in times.items()}
    C = {k: med([c for _, c in v]) for k, v in times.items()}
    return {
        "wall": T,
        "cpu": C,
        "ratio": T["scipy"] / T["package"],
        "ratio_cpu": C["scipy"] / C["package"],
        "load": med(cal) / CALIBRATION_QUIET,
        "summary": summary,
        "baseline": baseline,
        "rounds": rounds,
        "quick": quick,
    }


def _get(d: dict, path: str):
    for k in path.split("/"):
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


AGREE = [
    ("fold_phi0", "fold_phi0", "fold_phi0"),
    ("release_phi0", "release_phi0", "release_phi0"),
    ("upper_critical_phi0", "upper_critical_phi0", "upper_critical_phi0"),
    ("lower_critical_phi0", "lower_critical_phi0", "lower_critical_phi0"),
    ("zeros 1.88", "zeros/1.88", "zeros/1.88"),
    ("zeros 1.51", "zeros/1.51", "zeros/1.51"),
    ("continuation fold", "continuation/fold_phi0", "continuation_fold_phi0"),
    ("continuation X at 1.88", "continuation/X_at/1.88", "continuation_X_at/1.88"),
    ("continuation X at 1.98", "continuation/X_at/1.98", "continuation_X_at/1.98"),
    ("continuation unstable X at 1.88", "continuation/X_unstable_at/1.88", "continuation_X_unstable_at/1.88"),
]


def report(res: dict) -> str:
    T, C = res["wall"], res["cpu"]
    rows = [
        [
            "package: python -m ringchain_ida run configs/fig6.yaml --quiet",
            fmt_time(T["package"]),
            fmt_time(C["package"]),
            "1",
        ],
        [
            "scipy baseline (benchmarks/scipy_baseline.py)",
            fmt_time(T["scipy"]),
            fmt_time(C["scipy"]),
            f"{res['ratio']:.2f}",
        ],
    ]
    out = [
        f"{res['rounds']} interleaved rounds (medians), machine load factor {res['load']:.2f} "
        f"(calibration / quiet){' [QUICK: N = 64, not the target size]' if res['quick'] else ''}",
        table(["command (interpreter start included)", "wall", "cpu", "/ package"], rows),
        f"scipy / package: wall {res['ratio']:.2f}, cpu {res['ratio_cpu']:.2f} (target >= 8); package wall "
        f"{T['package']:.2f} s (target <= 2.5 s: {'met' if T['package'] <= 2.5 else 'NOT met'})",
    ]
    s, b = res["summary"].get("results", {}), res["baseline"]["results"]
    agree = []
    for name, ps, bs in AGREE:
        pv, bv = _get(s, ps), _get(b, bs)
        if pv is None and bv is None:
            continue
        diff = ""
        try:
            import numpy as np

            diff = f"{float(np.max(np.abs(np.asarray(pv, float) - np.asarray(bv, float)))):.2e}"
        except (TypeError, ValueError):
            pass
        agree.append([name, json.dumps(pv, default=float)[:40], json.dumps(bv, default=float)[:40], diff])
    out.append("\nSame numbers (package summary vs scipy baseline):")
    out.append(table(["quantity", "package", "scipy baseline", "|difference|"], agree))
    cnt = res["baseline"]["counts"]
    st = res["summary"].get("stats", {})
    out.append(
        "points: baseline "
        + ", ".join(f"{k} {v}" for k, v in cnt.items())
        + f"; package fixed_x_solves {st.get('fixed_x_solves')}, continuation_points "
        f"{st.get('continuation_points')}"
    )
    out.append(
        "baseline panel walls (last round): "
        + ", ".join(f"{k} {v:.2f} s" for k, v in res["baseline"]["walls"].items())
        + "; package: "
        + ", ".join(f"{k[5:]} {v:.2f} s" for k, v in st.items() if k.startswith("wall_"))
    )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    clock = Clock()
    print(machine_line())
    res = measure(1 if a.quick else a.rounds, a.quick)
    print(report(res))
    print(clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Every config in configs/ in ONE process (``load_config`` + ``run_config``, no figures), per-config times.

    python benchmarks/all_configs.py [--rounds 1] [--only fig2 fig6]
    python benchmarks/all_configs.py --quick     # two small configs at N = 64, for the test suite

Target (issue "Performance II"): all shipped configs in one process <= 20 s.  The machine is
shared, so besides wall time each config's CPU time (``time.process_time``, this process only)
is printed, and a fixed calibration workload (``_common.calibrate``: numpy sorts and a Python loop,
independent of the package) is timed after every config; the ratio total / calibration is a
load-independent size of the work, and ``calibration now / calibration quiet`` says how loaded
the machine was while this ran.
The configs run in the order of their file names, all in this one interpreter (the first one
pays the imports and the numba cache loads, which is part of the target).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from _common import Clock, calibrate, machine_line, med, table

ROOT = Path(__file__).resolve().parent.parent
QUICK = ("fig2", "critical_vs_P")
# The 14 configs that existed when issue "Performance II" set its target (all 14 in one process <= 20 s).
# As shipped now: twist_phase and constriction_cusp have since gained fold-curve / branch-point panels.
ISSUE_SET = (
    "constriction_cusp",
    "convergence_N",
    "critical_vs_P",
    "fig1",
    "fig2",
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "fig7_integer_clamps",
    "movie_neck",
    "movie_split",
    "twist_phase",
)
QUICK_SET = ["model.N=64"]


def run_all(names: list[str], overrides: list[str], rounds: int = 1) -> dict:
    """Wall and CPU seconds per config (medians over rounds), the calibration, and the totals."""
    from ringchain_ida.runner.config import load_config
    from ringchain_ida.runner.execute import run_config

    wall: dict[str, list[float]] = {n: [] for n in names}
    cpu: dict[str, list[float]] = {n: [] for n in names}
    cal: list[float] = []
    totals: list[float] = []
    totals_cpu: list[float] = []
    t_first = time.perf_counter()
    for r in range(rounds):
        order = names[r % len(names) :] + names[: r % len(names)] if r else names
        tw = tc = 0.0
        for n in order:
            w0, c0 = time.perf_counter(), time.process_time()
            cfg = load_config(ROOT / "configs" / f"{n}.yaml", overrides)
            run_config(cfg)
            dw, dc = time.perf_counter() - w0, time.process_time() - c0
            wall[n].append(dw)
            cpu[n].append(dc)
            tw, tc = tw + dw, tc + dc
            cal.append(calibrate(3))  # the load between the configs
            print(f"  round {r + 1}: {n}: {dw:.2f} s (cpu {dc:.2f} s)", file=sys.stderr, flush=True)
        totals.append(tw)
        totals_cpu.append(tc)
    first = time.perf_counter() - t_first if rounds == 1 else totals[0]
    return {
        "wall": {n: med(v) for n, v in wall.items()},
        "cpu": {n: med(v) for n, v in cpu.items()},
        "total": med(totals),
        "total_cpu": med(totals_cpu),
        "calibration": med(cal),
        "first_round": first,
    }


def report(res: dict, target: float = 20.0) -> str:
    from _common import CALIBRATION_QUIET

    tot = res["total"]
    rows = [
        [n, f"{w:.2f}", f"{res['cpu'][n]:.2f}", f"{100 * w / tot:.0f}%", f"{w / res['calibration']:.1f}"]
        for n, w in sorted(res["wall"].items(), key=lambda kv: -kv[1])
    ]
    rows.append(["TOTAL", f"{tot:.2f}", f"{res['total_cpu']:.2f}", "100%", f"{tot / res['calibration']:.1f}"])
    load = res["calibration"] / CALIBRATION_QUIET
    return (
        table(["config", "wall [s]", "cpu [s]", "share", "/ calibration"], rows)
        + f"\ncalibration {res['calibration'] * 1e3:.1f} ms (quiet machine: {CALIBRATION_QUIET * 1e3:.1f} ms, "
        f"load factor {load:.2f}); total {tot:.1f} s wall, {res['total_cpu']:.1f} s cpu: "
        f"target <= {target:g} s "
        f"{'met' if tot <= target else 'NOT met'} (wall), "
        f"{'met' if res['total_cpu'] <= target else 'NOT met'} (cpu)"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--only", nargs="+", help="config names (default: all of configs/)")
    ap.add_argument("--quick", action="store_true", help=f"{', '.join(QUICK)} at N = 64 (test suite)")
    a = ap.parse_args(argv)
    clock = Clock()
    print(machine_line())
    names = list(QUICK) if a.quick else a.only or sorted(p.stem for p in (ROOT / "configs").glob("*.yaml"))
    res = run_all(names, QUICK_SET if a.quick else [], a.rounds)
    print(f"{len(names)} configs in one process, {a.rounds} round(s) (medians), no figures:")
    print(report(res))
    print(clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())

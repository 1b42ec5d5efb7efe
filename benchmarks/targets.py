"""The targets of issue "Performance II", each measured against a baseline run in the same process: one table.

    python benchmarks/targets.py                   # everything, about 15-30 min on a loaded machine
    python benchmarks/targets.py --only fig6 labels
    python benchmarks/targets.py --quick           # tiny sizes, no timing meaning (test suite)

Parts (each is also a script of its own, with more detail):

  fig6        benchmarks/fig6.py: ``python -m ringchain_ida run configs/fig6.yaml --quiet`` vs the scipy
              implementation benchmarks/scipy_baseline.py (subprocesses, interleaved)
  configs     benchmarks/all_configs.py: all configs in one process (per-config times there)
  continuation benchmarks/continuation.py: continue_model in F vs natural stepping dF = 0.005
  labels      benchmarks/labels.py: label(warm=previous) vs one Newton solve, along a sweep
  steady      benchmarks/steady_state.py: Newton vs the band-LU floor, CVODE vs scipy BDF
  million     benchmarks/scaling.py: one steady state from the circle at N = 10^6 (and 10^5), subprocesses
  dask        benchmarks/dask_speedup.py: a critical_vs map on 2 dask workers vs serial

Absolute targets (seconds, MB) are met or not on this machine as it is while the script runs:
the ``load`` column gives the calibration workload's time now / on a quiet machine
(``_common.calibrate``); CPU times are shown beside wall times where measured.  With
``--quick`` the sizes are tiny and the met column means nothing (marked QUICK).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys

from _common import Clock, fmt_time, machine_line, table

PARTS = ("fig6", "configs", "continuation", "labels", "steady", "million", "dask")


def _row(target: str, measured: str, baseline: str, ratio: float | str, met: bool | None, note: str = "") -> list:
    r = ratio if isinstance(ratio, str) else f"{ratio:.3g}"
    return [target, measured, baseline, r, "n/a" if met is None else ("yes" if met else "NO"), note]


def part_fig6(quick: bool, rounds: int) -> list[list]:
    import fig6

    r = fig6.measure(1 if quick else rounds, quick)
    T, C = r["wall"], r["cpu"]
    load = f"load {r['load']:.2f}"
    print(fig6.report(r), file=sys.stderr)
    return [
        _row(
            "fig6 end to end <= 2.5 s",
            f"{T['package']:.2f} s (cpu {C['package']:.2f} s)",
            "limit 2.5 s",
            T["package"] / 2.5,
            T["package"] <= 2.5,
            load,
        ),
        _row(
            "fig6 >= 8x the scipy implementation",
            f"{T['package']:.2f} s",
            f"scipy {T['scipy']:.2f} s (cpu {C['scipy']:.2f} s)",
            r["ratio"],
            r["ratio"] >= 8,
            f"cpu ratio {r['ratio_cpu']:.2f}; {load}",
        ),
    ]


def part_configs(quick: bool, rounds: int) -> list[list]:
    import all_configs
    from _common import CALIBRATION_QUIET

    names = list(all_configs.QUICK) if quick else sorted(p.stem for p in (all_configs.ROOT / "configs").glob("*.yaml"))
    # The target's 14 configs first, alone in the process as the issue states it (before round 5 the sum was
    # read off a run of all configs in alphabetical order, where the new studies ran between them), then the rest.
    issue = [n for n in names if quick or n in all_configs.ISSUE_SET]
    rest = [n for n in names if n not in issue]
    overrides = all_configs.QUICK_SET if quick else []
    r = all_configs.run_all(issue, overrides, 1)
    if rest:
        r2 = all_configs.run_all(rest, overrides, 1)
        for key in ("wall", "cpu"):
            r[key] = {**r[key], **r2[key]}
        r["calibration"] = 0.5 * (r["calibration"] + r2["calibration"])
    t14 = sum(r["wall"][n] for n in issue)
    c14 = sum(r["cpu"][n] for n in issue)
    r["total"], r["total_cpu"] = sum(r["wall"].values()), sum(r["cpu"].values())
    print(all_configs.report(r), file=sys.stderr)

    def slowest(ns: list[str]) -> str:
        return ", ".join(f"{n} {r['wall'][n]:.1f} s" for n in sorted(ns, key=lambda n: -r["wall"][n])[:3])

    load = f"load {r['calibration'] / CALIBRATION_QUIET:.2f}"
    return [
        _row(
            f"the issue's {len(issue)} configs in one process <= 20 s",
            f"{t14:.1f} s (cpu {c14:.1f} s)",
            "limit 20 s",
            t14 / 20.0,
            t14 <= 20.0,
            f"{load}; slowest {slowest(issue)}",
        ),
        _row(
            f"all {len(names)} configs in one process (incl. the new studies)",
            f"{r['total']:.1f} s (cpu {r['total_cpu']:.1f} s)",
            "-",
            "-",
            None,
            f"slowest {slowest(names)}",
        ),
    ]


def part_continuation(quick: bool, rounds: int) -> list[list]:
    import continuation

    r = continuation.measure(64 if quick else 1000, 1 if quick else rounds)
    print(continuation.report(r), file=sys.stderr)
    pts = sum(s[1] for s in r["segments"])
    return [
        _row(
            "continuation (fold, contact, held, release) >= 10x natural stepping",
            f"{fmt_time(r['T']['continuation'])} ({pts} pts)",
            f"natural {fmt_time(r['T']['natural'])} ({r['natural_points']} pts)",
            r["ratio"],
            r["ratio"] >= 10,
        )
    ]


def part_labels(quick: bool, rounds: int) -> list[list]:
    import labels

    r = labels.measure(64 if quick else 1000, 1 if quick else max(rounds, 3))
    print(labels.report(r), file=sys.stderr)
    T = r["T"]
    return [
        _row(
            "label(warm=previous) <= 1 Newton solve",
            fmt_time(T["label warm"]),
            f"Newton {fmt_time(T['newton'])}",
            r["ratio"],
            r["ratio"] <= 1.0,
            f"warm accepted {100 * r['warm_accepted'].get('sym', 0):.0f}%",
        ),
        _row(
            "  (cold label, for reference)",
            fmt_time(T["label cold"]),
            f"Newton {fmt_time(T['newton'])}",
            r["ratio_cold"],
            None,
        ),
        _row(
            "  (full-space label warm, 4 sectors)",
            fmt_time(T["label warm, full space"]),
            f"Newton {fmt_time(T['newton'])}",
            T["label warm, full space"] / T["newton"],
            None,
        ),
    ]


def part_steady(quick: bool, rounds: int) -> list[list]:
    import steady_state

    buf = io.StringIO()
    argv = ["--no-euler", "--no-split"] + (["--quick"] if quick else ["--rounds", str(max(rounds, 5))])
    with contextlib.redirect_stdout(buf):
        steady_state.main(argv)
    print(buf.getvalue(), file=sys.stderr)
    t = steady_state.TARGETS
    out = []
    for start in ("F=0.98", "circle"):
        m, b, r, ok = t[f"newton/floor {start}"]
        out.append(
            _row(f"Newton within 3x the band-LU floor (from {start})", fmt_time(m), f"floor {fmt_time(b)}", r, ok)
        )
    for start in ("F=0.98", "circle"):
        m, b, r, ok = t[f"BDF/CVODE {start}"]
        out.append(_row(f"CVODE relaxation >= 10x scipy BDF (from {start})", fmt_time(m), f"BDF {fmt_time(b)}", r, ok))
    return out


def part_million(quick: bool, rounds: int) -> list[list]:
    import scaling

    Ns = [256, 1024] if quick else [100_000, 1_000_000]
    r = scaling.circle_target(Ns, 1 if quick else max(min(rounds, 2), 1))
    print(scaling.circle_report(r), file=sys.stderr)
    big, ref = r[Ns[-1]], r[Ns[0]]
    return [
        _row(
            f"N = {Ns[-1]} from the circle <= 10 s",
            f"{big['wall']:.2f} s (cpu {big['cpu']:.2f} s)",
            f"N = {Ns[0]}: {ref['wall']:.2f} s",
            big["wall"] / ref["wall"],
            big["wall"] <= 10.0,
            f"ratio = time / time(N = {Ns[0]}), N ratio {Ns[-1] // Ns[0]}",
        ),
        _row(
            f"N = {Ns[-1]} from the circle <= 2 GB peak RSS",
            f"{big['rss_MB']:.0f} MB",
            f"N = {Ns[0]}: {ref['rss_MB']:.0f} MB",
            big["rss_MB"] / ref["rss_MB"],
            big["rss_MB"] <= 2048,
        ),
    ]


def part_dask(quick: bool, rounds: int) -> list[list]:
    import dask_speedup

    r = (
        dask_speedup.measure("critical_vs_P", 1, 2, ("model.N=64",))
        if quick
        else dask_speedup.measure("twist_phase", rounds, 2)
    )
    print(dask_speedup.report(r), file=sys.stderr)
    return [
        _row(
            f"{r['config']} on 2 dask workers (speed-up; ideal 2)",
            fmt_time(r["T"]["dask"]),
            f"serial {fmt_time(r['T']['serial'])}",
            r["speedup"],
            None,
            f"with cluster start-up {r['speedup_with_startup']:.2f}; cpu serial / busiest worker "
            f"{r['serial_cpu'] / r['busiest_worker_cpu']:.2f}; same rows {r['same']}; load {r['load']:.2f}",
        )
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=PARTS)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    clock = Clock()
    print(machine_line())
    parts = a.only or (PARTS if not a.quick else ("configs", "continuation", "labels", "steady"))
    rows: list[list] = []
    for name in parts:
        print(f"--- {name}", file=sys.stderr, flush=True)
        rows += globals()[f"part_{name}"](a.quick, a.rounds)
    print(
        ("QUICK (tiny sizes: the numbers mean nothing)\n" if a.quick else "")
        + table(["target", "measured", "baseline", "ratio", "met", "note"], rows)
    )
    print(clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())

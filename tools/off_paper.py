"""Run the figure configs off the paper's N and tabulate what they report.

    python tools/off_paper.py                       # fig1..fig7, movies at N = 496, 1000, 2000
    python tools/off_paper.py --N 496 2000 --configs fig3 fig6 --out tools/off_paper.md

For each config and N (``--set model.N=N``, nothing else changed; the configs are in natural
units): the wall and CPU time (and CPU time per particle relative to N = 1000), the check
statuses, every null result with its reason, and for each fixed-X panel its fold (with the
difference to the confirming continuation that the study runs itself) and its release threshold
against the closed form and against an independent pseudo-arclength continuation of the same
model (``continuation_study``: its fold and its release event on the held branch).

Use OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 for timings.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ringchain_ida.experiments.base import ExperimentAborted  # noqa: E402
from ringchain_ida.experiments.studies import continuation_study  # noqa: E402
from ringchain_ida.runner.checks import evaluate, nulls  # noqa: E402
from ringchain_ida.runner.config import load_config  # noqa: E402
from ringchain_ida.runner.execute import run_config, solver_options  # noqa: E402
from ringchain_ida.solvers.errors import SolverError  # noqa: E402
from ringchain_ida.solvers.steady import SteadySolver  # noqa: E402

FIGURES = ["fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig7_integer_clamps", "movie_split", "movie_neck"]


def _node(results: dict, key: str | None) -> dict:
    return results.get(key, {}) if key else results


def _fixed_x_rows(config, results: dict, cross: bool) -> list[str]:
    """One line per fixed-X panel: fold (confirmation), release (closed form, continuation)."""
    out = []
    for panel in config.panels:
        if panel.kind != "fixed_x":
            continue
        r, p = _node(results, panel.key), panel.parameter
        fold, rel, conf = r.get(f"fold_{p}"), r.get(f"release_{p}"), r.get("fold_confirmation") or {}
        why = r.get("nulls", {})
        line = f"{panel.id}: fold {p} = " + (
            f"{fold:.10g} (continuation {conf.get('difference'):+.1e})"
            if fold is not None
            else f"null ({why.get(f'fold_{p}')})"
        )
        if rel is None:
            line += f"; release null ({why.get(f'release_{p}')})"
        else:
            line += f"; release {rel:.10g}"
            if r.get("release_theory") is not None:
                line += f" (closed form {rel - r['release_theory']:+.1e})"
        if cross:
            model = config.panel_model(panel)
            opts = solver_options(config)
            hi = (
                None
                if panel.p_max is None
                else panel.p_max * (1.0 if panel.units == "absolute" else model.parameter_scale(p))
            )
            try:
                c = continuation_study(model, p, SteadySolver(opts), opts.symmetry, p_max=hi).results
                cf, cr = c.get(f"fold_{p}"), c.get(f"release_{p}")
                line += (
                    "; continuation: fold "
                    + (f"{cf - fold:+.1e}" if cf is not None and fold is not None else str(cf))
                    + ", release "
                    + (f"{cr - rel:+.1e}" if cr is not None and rel is not None else str(cr))
                )
            except (SolverError, ExperimentAborted) as exc:
                line += f"; continuation failed: {exc}"
        out.append(line)
    return out


def run(name: str, N: int, cross: bool) -> dict:
    config = load_config(ROOT / "configs" / f"{name}.yaml", [f"model.N={N}"])
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        res = run_config(config).results
        error = None
    except ExperimentAborted as exc:
        res, error = exc.result.results, exc.reason
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    checks = evaluate(config, res)
    counts: dict[str, int] = {}
    for c in checks:
        counts[c["status"]] = counts.get(c["status"], 0) + 1
    return {
        "name": name,
        "N": N,
        "wall": wall,
        "cpu": cpu,
        "error": error,
        "checks": counts,
        "failing": [
            f"{c['quantity']}: {c['status']} ({c.get('note')})" for c in checks if c["status"] in ("fail", "missing")
        ],
        "nulls": nulls(res),
        "fixed_x": [] if error else _fixed_x_rows(config, res, cross),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, nargs="+", default=[496, 1000, 2000])
    ap.add_argument("--configs", nargs="+", default=FIGURES)
    ap.add_argument("--no-continuation", action="store_true", help="skip the independent continuation runs")
    ap.add_argument("--out", type=Path, default=None, help="also write the table (markdown) here")
    args = ap.parse_args(argv)
    rows = [run(name, N, not args.no_continuation) for name in args.configs for N in args.N]
    ref = {r["name"]: r["cpu"] / 1000 for r in rows if r["N"] == 1000}
    lines = [
        "| config | N | wall [s] | CPU [s] | CPU per particle / N=1000's | checks | nulls | notes |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        per = f"{(r['cpu'] / r['N']) / ref[r['name']]:.2f}" if r["name"] in ref else "-"
        checks = ", ".join(f"{n} {s}" for s, n in sorted(r["checks"].items()))
        notes = "; ".join(([f"ERROR: {r['error']}"] if r["error"] else []) + r["failing"] + r["fixed_x"])
        nl = "; ".join(f"{p}: {w}" for p, w in r["nulls"]) or "none"
        lines.append(
            f"| {r['name']} | {r['N']} | {r['wall']:.1f} | {r['cpu']:.1f} | {per} | {checks} | {nl} | {notes} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    return 1 if any(r["error"] or r["nulls"] or r["failing"] for r in rows if r["N"] != 1000) else 0


if __name__ == "__main__":
    sys.exit(main())

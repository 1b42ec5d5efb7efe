"""cProfile of the workloads behind the missed targets: where the time goes (function, share).

    python benchmarks/profile_misses.py [--only fig6 labels ...] [--top 14]
    python benchmarks/profile_misses.py --quick     # N = 64 (test suite)

Workloads (the same as the target scripts'):

  fig6          phases of ``python -m ringchain_ida run configs/fig6.yaml`` (interpreter start, imports,
                computation, figure) in a subprocess, and cProfile of ``run_config(fig6)`` (warm process)
  configs       cProfile of ``run_config`` over all configs in one process
  natural       natural stepping in F (polish_only + label(warm)), N = 1000 planar, to the fold
  continuation  ``continue_model`` in F, N = 1000 planar
  labels        80 warm labels along the F sweep (benchmarks/labels.py) and the 80 Newton solves
  relax         CVODE ``relax`` from the F = 0.98 state to 1e-7 (the steady_state.py case), 20 times
  million       ``SteadySolver().solve(m, m.initial_state())`` at N = 10^6 (P = 10/N)

Each profile prints the functions with the largest cumulative time (share of the profiled total)
and the largest self time.  cProfile adds overhead per Python call (~30% here), so shares, not
absolute times, are what to read.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import subprocess
import sys
import time
from pathlib import Path

from _common import Clock, machine_line, table

ROOT = Path(__file__).resolve().parent.parent
PARTS = ("fig6", "configs", "natural", "continuation", "labels", "relax", "million")


def _name(key: tuple) -> str:
    f, line, fn = key
    if f == "~":
        return fn
    p = Path(f)
    short = "/".join(p.parts[p.parts.index("ringchain_ida") :]) if "ringchain_ida" in p.parts else p.name
    return f"{short}:{line}({fn})"


def profile(fn, top: int = 14) -> str:
    pr = cProfile.Profile()
    w0, c0 = time.perf_counter(), time.process_time()
    pr.enable()
    fn()
    pr.disable()
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    st = pstats.Stats(pr)
    tot = st.total_tt
    items = [(k, v[3], v[2], v[1]) for k, v in st.stats.items()]  # key, cumulative, self, calls
    skip = ("<built-in method builtins.exec>", "profile_misses.py", "_common.py", "{method 'enable'")
    cum = [
        x for x in sorted(items, key=lambda x: -x[1]) if not any(s in _name(x[0]) for s in skip) and x[1] < 0.999 * tot
    ][:top]
    own = sorted(items, key=lambda x: -x[2])[: max(top // 2, 6)]
    rows = [[_name(k), n, f"{c:.3f}", f"{100 * c / tot:.0f}%", f"{s:.3f}"] for k, c, s, n in cum]
    rows2 = [[_name(k), n, f"{s:.3f}", f"{100 * s / tot:.0f}%"] for k, c, s, n in own]
    return (
        f"profiled total {tot:.2f} s (wall {wall:.2f} s, cpu {cpu:.2f} s with the profiler)\n"
        + table(["function (largest cumulative)", "calls", "cum [s]", "share", "self [s]"], rows)
        + "\n"
        + table(["function (largest self time)", "calls", "self [s]", "share"], rows2)
    )


PHASES = r"""
import sys, time
T0 = time.perf_counter()
import ringchain_ida.runner.cli as cli
T1 = time.perf_counter()
ph = {}
def timed(name, f):
    def g(*a, **k):
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            ph[name] = ph.get(name, 0.0) + time.perf_counter() - t
    return g
def loader(imp, call, get):  # time the lazy import, then the calls of what it returns
    return timed(imp, lambda: timed(call, get()))
cli._run_config = loader("import_compute", "computation", cli._run_config)
cli._render = loader("import_figure", "figure", cli._render)
try:
    cli.main(sys.argv[1:])
except SystemExit:
    pass
T2 = time.perf_counter()
print(repr({"imports": T1 - T0, "main": T2 - T1, **ph, "cpu": time.process_time()}))
"""


def fig6_phases(quick: bool) -> str:
    import fig6

    cmd = fig6.package_cmd(Path("/tmp/profile_misses_fig6"), quick)[3:]  # after "-m ringchain_ida"
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    rows = []
    for _ in range(1 if quick else 3):
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-c", PHASES, *cmd], cwd=ROOT, env=env, capture_output=True, text=True)
        total = time.perf_counter() - t0
        if res.returncode not in (0, 1) or not res.stdout.strip():
            raise RuntimeError(res.stderr[-3000:])
        d = eval(res.stdout.strip().splitlines()[-1])  # noqa: S307 - our own child's repr of a dict of floats
        g = d.get
        phases = {
            "interpreter start + exit": total - d["imports"] - d["main"],
            "import ringchain_ida.runner.cli (numpy, pydantic, the package's model code)": d["imports"],
            "import of the compute stack (solvers, scipy, sundials, numba caches)": g("import_compute", 0),
            "computation (run_config: the three panels)": g("computation", 0),
            "import matplotlib + plots": g("import_figure", 0),
            "figure (draw + save)": g("figure", 0),
        }
        phases["config, checks, writing files, summary"] = d["main"] - sum(
            g(k, 0) for k in ("import_compute", "computation", "import_figure", "figure")
        )
        rows.append((total, phases, d["cpu"]))
    rows.sort(key=lambda x: x[0])
    t, phases, cpu = rows[len(rows) // 2]
    out = [[k, f"{v:.2f}", f"{100 * v / t:.0f}%"] for k, v in phases.items()]
    out.append(["total (cpu of the child)", f"{t:.2f} ({cpu:.2f})", "100%"])
    return table(["phase of fig6 end to end (median run)", "wall [s]", "share"], out)


def part_fig6(quick: bool, top: int) -> None:
    from ringchain_ida.runner.config import load_config
    from ringchain_ida.runner.execute import run_config

    print(fig6_phases(quick))
    cfg = load_config(ROOT / "configs/fig6.yaml", ["model.N=64"] if quick else [])
    run_config(cfg)  # warm
    print("run_config(fig6), warm process:")
    print(profile(lambda: run_config(cfg), top))


def part_configs(quick: bool, top: int) -> None:
    from ringchain_ida.runner.config import load_config
    from ringchain_ida.runner.execute import run_config

    cfgs = [load_config(p, ["model.N=64"] if quick else []) for p in sorted((ROOT / "configs").glob("*.yaml"))]
    print(profile(lambda: [run_config(c) for c in cfgs], top))


def _branch(part: str, quick: bool, top: int) -> None:
    import continuation as C

    m, solver, start = C.setup(64 if quick else 1000)
    fn = C.natural_case(m, solver, start, 0.005) if part == "natural" else C.continuation_case(m, start)
    fn()
    print(profile(fn, top))


def part_natural(quick: bool, top: int) -> None:
    _branch("natural", quick, top)


def part_continuation(quick: bool, top: int) -> None:
    _branch("continuation", quick, top)


def part_labels(quick: bool, top: int) -> None:
    import labels as L

    from ringchain_ida.model.problem import Problem
    from ringchain_ida.solvers.polish import NewtonPolisher
    from ringchain_ida.solvers.stability import label

    sts = L.states(64 if quick else 1000)
    probs = [Problem(s.model, s.problem.constraints) for s in sts]
    pols = [NewtonPolisher(p) for p in probs]
    ys = [p.free(s.r) for p, s in zip(probs, sts, strict=True)]

    def warm():
        lab = label(probs[0], sts[0].r)
        for i in range(1, len(sts)):
            lab = label(probs[i], sts[i].r, warm=lab)

    def newton():
        for i in range(1, len(sts)):
            pols[i].solve(ys[i - 1])

    warm()
    newton()
    print(f"{len(sts) - 1} warm labels:")
    print(profile(warm, top))
    print(f"{len(sts) - 1} Newton solves:")
    print(profile(newton, top))


def part_relax(quick: bool, top: int) -> None:
    from _common import nearby_states

    from ringchain_ida import Problem
    from ringchain_ida.solvers.relax import relax

    N = 64 if quick else 1000
    m1, _, r098, _ = nearby_states(N, 10.0 / N)
    p = Problem(m1)
    y0 = p.free(r098)
    relax(p, y0, tol=1e-7, t_max=1e9)
    print("20 x relax(problem, y(F = 0.98), tol=1e-7) at F = 1:")
    print(profile(lambda: [relax(p, y0, tol=1e-7, t_max=1e9) for _ in range(20)], top))


def part_million(quick: bool, top: int) -> None:
    from ringchain_ida import SteadySolver, ring_chain

    N = 4096 if quick else 1_000_000
    m = ring_chain(N=N, K=64.0, P=10.0 / N, F=1.0)
    r0 = m.initial_state()
    print(f"SteadySolver().solve(m, m.initial_state()) at N = {N}:")
    print(profile(lambda: SteadySolver().solve(m, r0), top))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=PARTS)
    ap.add_argument("--top", type=int, default=14)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    clock = Clock()
    print(machine_line())
    for part in a.only or (("fig6", "labels", "relax") if a.quick else PARTS):
        print(f"\n### {part}", flush=True)
        globals()[f"part_{part}"](a.quick, a.top)
    print("\n" + clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())

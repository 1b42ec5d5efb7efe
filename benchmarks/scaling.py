"""Benchmark 2 (issue 6): time per steady state vs N, the fitted exponent, and peak memory.

One steady state from a nearby state (the F = 0.98 state -> F = 1.0) for N = 1000 ...
10^6, K = 64.  P is scaled as P = 10 / N (P = 0.01 at N = 1000): the circle's
tension K a = P / (2 sin(pi/N)) ~ P N / (2 pi) and the spacing a = 2 pi R / N then
stay fixed, so F / tension, the shape (X / R) and the conditioning per particle are
the same at every N and only the size grows.  With P fixed (``--fixed-P``) the radius
grows like N^2, the tension like N, and F = 1 becomes a vanishing perturbation.

Rows: KINSOL Newton (reused polisher), the pipeline ``SteadySolver().solve`` (CVODE +
KINSOL), CVODE relaxation alone on the symmetric unknowns and on the full ring.  The
peak memory is measured in subprocesses that run one case each (tracemalloc peak of
Python/numpy allocations, and ru_maxrss of the whole process), at N/2 and N.

    python benchmarks/scaling.py                 # about 10 minutes (N = 1000 ... 10^6)
    python benchmarks/scaling.py --quick         # tiny, for the test suite
    python benchmarks/scaling.py --topology      # the full ring's relaxation: bond grid vs the former cKDTree check
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import shlex
import subprocess
import sys
import time
import tracemalloc

import _common  # noqa: F401 - first: single-thread BLAS and OpenMP before numpy loads
import numpy as np
from _common import Clock, fmt_time, interleaved, machine_line, med, nearby_states, table

from ringchain_ida import Constraints, Problem, SteadySolver
from ringchain_ida.model import planar
from ringchain_ida.solvers.polish import NewtonPolisher
from ringchain_ida.solvers.relax import relax

STEADY_TOL = 1e-7


def p_of(N: int, fixed_P: bool) -> float:
    """The pressure at N: 10 / N (same shape at every N), or 0.01."""
    return 0.01 if fixed_P else 10.0 / N


def fit_exponent(Ns: list[int], ts: list[float]) -> tuple[float, float]:
    """Least-squares slope of log t vs log N, and the end-to-end slope (first to last N)."""
    x, y = np.log(np.asarray(Ns, float)), np.log(np.asarray(ts, float))
    slope = float(np.polyfit(x, y, 1)[0]) if len(Ns) > 1 else float("nan")
    ends = float((y[-1] - y[0]) / (x[-1] - x[0])) if len(Ns) > 1 else float("nan")
    return slope, ends


# --- memory: one case per subprocess ----------------------------------------------------
def memory_child(N: int, case: str, fixed_P: bool) -> dict:
    """Run one case at N and report the tracemalloc peaks and ru_maxrss (MB)."""
    out: dict = {"N": N, "case": case}
    if case == "circle":  # the N = 10^6 target: one steady state from the circle, whole pipeline
        from ringchain_ida import ring_chain

        m = ring_chain(N=N, K=64.0, P=p_of(N, fixed_P), F=1.0)
        r0 = m.initial_state()
        w0, c0 = time.perf_counter(), time.process_time()
        st = SteadySolver().solve(m, r0)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        out.update(st.stats())
        out.update(
            wall=wall,
            cpu=cpu,
            n=st.problem.dofs.n,
            residual=st.residual,
            X_over_R=m.neck_radius(st.r) / m.circle_radius,
        )
    elif case != "imports":
        tracemalloc.start()
        m1, _, r098, _ = nearby_states(N, p_of(N, fixed_P))
        sym = "none" if case == "cvode-full" else "quarter"
        p = Problem(m1, Constraints(symmetry=sym))
        y0 = p.free(r098)
        out["setup_peak_MB"] = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        if case == "newton":
            NewtonPolisher(p).solve(y0)
        elif case == "pipeline":
            SteadySolver().solve(m1, r098)
        elif case in ("cvode", "cvode-full"):
            relax(p, y0, tol=STEADY_TOL, t_max=1e9)
        else:
            raise ValueError(case)
        cur, peak = tracemalloc.get_traced_memory()
        out["case_peak_MB"] = (peak - base) / 2**20
        out["n"] = p.dofs.n
        tracemalloc.stop()
    out["ru_maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    with open("/proc/self/status") as fh:
        hwm = [line.split()[1] for line in fh if line.startswith("VmHWM")]
    out["VmHWM_MB"] = int(hwm[0]) / 1024 if hwm else float("nan")
    return out


def circle_target(Ns: list[int], rounds: int, fixed_P: bool = False) -> dict[int, dict]:
    """``SteadySolver().solve(m, m.initial_state())`` at each N, one subprocess per solve, N interleaved.

    Medians of wall and CPU time of the solve (imports and the model's setup excluded) and the
    largest peak RSS of the whole process (imports included) over the rounds.
    """
    runs: dict[int, list[dict]] = {N: [] for N in Ns}
    for r in range(rounds):
        for N in Ns[r % len(Ns) :] + Ns[: r % len(Ns)]:
            runs[N].append(run_child(N, "circle", fixed_P))
            print(
                f"  circle N = {N}: {runs[N][-1]['wall']:.2f} s, {runs[N][-1]['VmHWM_MB']:.0f} MB",
                file=sys.stderr,
                flush=True,
            )
    return {
        N: {
            "wall": med([x["wall"] for x in v]),
            "cpu": med([x["cpu"] for x in v]),
            "rss_MB": max(x["VmHWM_MB"] for x in v),
            "n": v[0]["n"],
            "steps": v[0]["relax_steps"],
            "iters": v[0]["newton_iters"],
            "residual": v[0]["residual"],
            "X_over_R": v[0]["X_over_R"],
        }
        for N, v in runs.items()
    }


def circle_report(res: dict[int, dict], wall_max: float = 10.0, rss_max_MB: float = 2048.0) -> str:
    Ns = sorted(res)
    rows = []
    for N in Ns:
        d = res[N]
        rows.append(
            [
                N,
                d["n"],
                f"{d['X_over_R']:.4f}",
                f"{d['steps']} + {d['iters']}",
                fmt_time(d["wall"]),
                fmt_time(d["cpu"]),
                f"{d['rss_MB']:.0f}",
                f"{d['wall'] / res[Ns[0]]['wall']:.2f}",
                f"{N / Ns[0]:.0f}",
            ]
        )
    big = res[Ns[-1]]
    ok_t, ok_m = big["wall"] <= wall_max, big["rss_MB"] <= rss_max_MB
    return (
        table(
            [
                "N",
                "n",
                "X/R",
                "CVODE steps + Newton it.",
                "solve wall",
                "solve cpu",
                "peak RSS [MB]",
                f"time / N={Ns[0]}",
                f"N / {Ns[0]}",
            ],
            rows,
        )
        + f"\nN = {Ns[-1]}: {big['wall']:.2f} s (target <= {wall_max:g} s: {'met' if ok_t else 'NOT met'}), "
        f"peak RSS {big['rss_MB']:.0f} MB (target <= {rss_max_MB:.0f} MB: {'met' if ok_m else 'NOT met'})"
    )


def run_child(N: int, case: str, fixed_P: bool) -> dict:
    """``memory_child`` in a fresh interpreter, started through /bin/sh.

    On Linux ru_maxrss survives fork + exec: a child spawned directly reports at least
    the parent's peak.  The intermediate shell (which forks, not execs, the command
    because of the trailing ``exit``) gives the case a fresh account.
    """
    cmd = [sys.executable, __file__, "--child", str(N), case] + (["--fixed-P"] if fixed_P else [])
    line = " ".join(shlex.quote(c) for c in cmd) + "; exit $?"
    res = subprocess.run(["/bin/sh", "-c", line], capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


# --- the topology check: the bond grid against the former cKDTree check ------------------
def kdtree_self_intersection(r: np.ndarray) -> tuple[int, int] | None:
    """The former ``planar.self_intersection`` (git 5b74b31): candidate pairs from a cKDTree of the bond
    midpoints within the longest bond, O(N log N), crossing test vectorised over them."""
    from scipy.spatial import cKDTree

    p = np.asarray(r, float)[:, :2]
    N = p.shape[0]
    q = np.roll(p, -1, axis=0)
    d = q - p
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    pairs = cKDTree(0.5 * (p + q)).query_pairs(float(length.max()) * (1.0 + 1e-9), output_type="ndarray")
    if pairs.size == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    adjacent = ((j - i) % N == 1) | ((i - j) % N == 1) | (i == j)
    i, j = i[~adjacent], j[~adjacent]
    if i.size == 0:
        return None

    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    o1, o2 = orient(p[i], q[i], p[j]), orient(p[i], q[i], q[j])
    o3, o4 = orient(p[j], q[j], p[i]), orient(p[j], q[j], q[i])
    cross = (o1 * o2 < 0) & (o3 * o4 < 0)
    if not cross.any():
        return None
    k = int(np.flatnonzero(cross)[0])
    a, b = sorted((int(i[k]), int(j[k])))
    return a, b


def kdtree_bond_clearance(p: np.ndarray) -> float:
    """The former ``planar.bond_clearance`` (git 5b74b31): exact distances of the bonds whose midpoints
    lie within 2 L of each other (a cKDTree), capped at L."""
    from scipy.spatial import cKDTree

    N = p.shape[0]
    q = np.roll(p, -1, axis=0)
    d = q - p
    L = float(np.sqrt(np.einsum("ij,ij->i", d, d)).max())
    pairs = cKDTree(0.5 * (p + q)).query_pairs(2.0 * L, output_type="ndarray")
    if pairs.size == 0:
        return L
    i, j = pairs[:, 0], pairs[:, 1]
    keep = ((j - i) % N != 1) & ((i - j) % N != 1)
    i, j = i[keep], j[keep]
    if i.size == 0:
        return L

    def point_segment(x: np.ndarray, a: np.ndarray, ab: np.ndarray) -> np.ndarray:
        t = np.clip(np.einsum("ij,ij->i", x - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
        e = x - (a + t[:, None] * ab)
        return np.sqrt(np.einsum("ij,ij->i", e, e))

    dist = np.minimum.reduce(
        [
            point_segment(p[i], p[j], d[j]),
            point_segment(q[i], p[j], d[j]),
            point_segment(p[j], p[i], d[i]),
            point_segment(q[j], p[i], d[i]),
        ]
    )
    return float(min(L, dist.min()))


CHECKS = {
    "grid": (planar.self_intersection, planar.bond_clearance),
    "cKDTree": (kdtree_self_intersection, kdtree_bond_clearance),
}
TOPOLOGY_ERROR = planar.PairMeeting.topology_error
VARIANTS = ["cKDTree", "grid", "none"]


def use_check(name: str, counts: dict[str, int]) -> None:
    """Install one topology check in ``planar`` (counting the full checks and clearances); "none": no check
    at all (the relaxation's floor)."""
    planar.PairMeeting.topology_error = (lambda self, r: None) if name == "none" else TOPOLOGY_ERROR
    si, bc = CHECKS["grid" if name == "none" else name]

    def full(r: np.ndarray) -> tuple[int, int] | None:
        counts["checks"] += 1
        return si(r)

    def clear(p: np.ndarray) -> float:
        counts["clearances"] += 1
        return bc(p)

    planar.self_intersection, planar.bond_clearance = full, clear


def topology(Ns: list[int], rounds: int, linsolver: str) -> None:
    """Full-ring CVODE relaxation (F 0.98 -> 1.0) with each check and none, rounds rotated in one process
    (wall and CPU medians, same trajectory checked), and the check alone on the F = 0.98 state (cold
    caches: a 64 MB array is swept before each call, as CVODE's work does between two steps)."""
    junk = np.ones(8 * 2**20)
    rows, alone, res = [], [], {}
    try:
        for N in Ns:
            m1, _, r098, _ = nearby_states(N, 10.0 / N)
            pf = Problem(m1, Constraints(symmetry="none"))
            y = pf.free(r098)
            out: dict[str, dict] = {}
            for name in VARIANTS:
                counts = {"checks": 0, "clearances": 0}
                use_check(name, counts)
                st = relax(pf, y, tol=STEADY_TOL, t_max=1e9, linsolver=linsolver)
                out[name] = {"steps": st.stats["steps"], "y": st.y, "w": [], "c": [], **counts}
            same = all(np.array_equal(out["grid"]["y"], out[v]["y"]) for v in VARIANTS)
            n_rounds = rounds if N <= 20000 else min(rounds, 3)
            for r in range(n_rounds):
                for name in VARIANTS[r % 3 :] + VARIANTS[: r % 3]:
                    use_check(name, {"checks": 0, "clearances": 0})
                    w0, c0 = time.perf_counter(), time.process_time()
                    relax(pf, y, tol=STEADY_TOL, t_max=1e9, linsolver=linsolver)
                    out[name]["w"].append(time.perf_counter() - w0)
                    out[name]["c"].append(time.process_time() - c0)
            res[N] = {k: (med(v["w"]), med(v["c"])) for k, v in out.items()}
            g, k = out["grid"], out["cKDTree"]
            rows.append(
                [
                    N,
                    pf.dofs.n,
                    f"{g['steps']} / {g['checks']} / {g['clearances']}",
                    f"{fmt_time(res[N]['cKDTree'][0])} ({fmt_time(res[N]['cKDTree'][1])})",
                    f"{fmt_time(res[N]['grid'][0])} ({fmt_time(res[N]['grid'][1])})",
                    f"{res[N]['cKDTree'][0] / res[N]['grid'][0]:.2f} ({res[N]['cKDTree'][1] / res[N]['grid'][1]:.2f})",
                    f"{fmt_time(res[N]['none'][0])} ({fmt_time(res[N]['none'][1])})",
                    "yes" if same and (g["checks"], g["clearances"]) == (k["checks"], k["clearances"]) else "NO",
                ]
            )
            fns = {
                "grid check": CHECKS["grid"][0],
                "cKDTree check": CHECKS["cKDTree"][0],
                "grid clearance": CHECKS["grid"][1],
                "cKDTree clearance": CHECKS["cKDTree"][1],
            }
            t: dict[str, list[float]] = {name: [] for name in fns}
            for _ in range(15):
                for name, fn in fns.items():
                    junk += 1.0
                    c0 = time.process_time()
                    fn(r098 if "check" in name else r098[:, :2])
                    t[name].append(time.process_time() - c0)
            alone.append([N] + [fmt_time(med(v)) for v in t.values()])
            print(f"  N = {N}: done", file=sys.stderr, flush=True)
    finally:
        planar.self_intersection, planar.bond_clearance = CHECKS["grid"]
        planar.PairMeeting.topology_error = TOPOLOGY_ERROR
    print(f"\nFull ring (symmetry none), CVODE {linsolver} relax F 0.98 -> 1.0, medians of rotated rounds: wall (CPU)")
    print(
        table(
            [
                "N",
                "n",
                "steps / full checks / clearances",
                "cKDTree check",
                "bond grid",
                "ratio",
                "no check (floor)",
                "same steps",
            ],
            rows,
        )
    )
    fits = []
    for name in VARIANTS:
        for i, what in enumerate(("wall", "CPU")):
            ts = [res[N][name][i] for N in Ns]
            slope, ends = fit_exponent(Ns, ts)
            fits.append([name, what, f"{slope:.3f}", f"{ends:.3f}"])
    print(table(["check", "time", "exponent (LSQ)", "end to end"], fits))
    print("\nThe check alone on the F = 0.98 state, cold caches (CPU, medians of 15):")
    print(table(["N", "grid check", "cKDTree check", "grid clearance", "cKDTree clearance"], alone))


# --- main --------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, nargs="+", default=[1000, 4000, 16000, 64000, 100000, 1000000])
    ap.add_argument(
        "--sparse-max",
        type=int,
        default=200000,
        help="largest N for CVODE 'sparse' (SuperLU; 'auto' uses band above 20 000 unknowns)",
    )
    ap.add_argument("--rounds", type=int, default=5, help="interleaved repeats (3 above N = 20000)")
    ap.add_argument("--full-ring-max", type=int, default=100000, help="largest N for full-ring CVODE")
    ap.add_argument("--fixed-P", action="store_true", help="P = 0.01 at every N")
    ap.add_argument("--no-memory", action="store_true", help="skip the memory subprocesses")
    ap.add_argument("--quick", action="store_true", help="tiny sizes for the test suite")
    ap.add_argument(
        "--circle-N",
        type=int,
        nargs="*",
        default=[100000, 1000000],
        help="N of the from-the-circle target (one subprocess per solve); none to skip",
    )
    ap.add_argument("--circle-rounds", type=int, default=2)
    ap.add_argument(
        "--topology",
        action="store_true",
        help="only the full ring's relaxation with the bond grid vs the former cKDTree check (--N, --rounds)",
    )
    ap.add_argument("--linsolver", default="sparse", help="CVODE's linear solver for --topology")
    ap.add_argument("--child", nargs=2, metavar=("N", "CASE"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        print(json.dumps(memory_child(int(a.child[0]), a.child[1], a.fixed_P)))
        return 0
    if a.quick:
        a.N, a.rounds, a.full_ring_max, a.circle_N, a.circle_rounds = [64, 128], 1, 128, [512], 1
    clock = Clock()
    print(machine_line())
    if a.topology:
        topology(a.N if a.N else [1000, 10000, 100000], a.rounds, a.linsolver)
        print(f"\ntimings: {clock.line()}")
        return 0
    print(
        f"K = 64, F: 0.98 -> 1.0, P = {'0.01' if a.fixed_P else '10/N'}; quarter symmetry unless "
        f"'full ring'; medians of interleaved rounds\n"
    )

    res: dict[int, dict] = {}
    for N in a.N:
        P = p_of(N, a.fixed_P)
        m1, _, r098, _ = nearby_states(N, P)
        pq = Problem(m1)
        yq = pq.free(r098)
        pol = NewtonPolisher(pq)
        nr = pol.solve(yq)
        st = SteadySolver().solve(m1, r098).stats()
        d: dict = {
            "n": pq.dofs.n,
            "iters": nr.stats["newton_iters"],
            "pipeline steps": st["relax_steps"],
            "pipe_iters": st["newton_iters"],
            "X/R": r098[0, 0] / m1.circle_radius,
        }
        cases = {
            "newton": lambda pol=pol, yq=yq: pol.solve(yq),
            "pipeline": lambda m1=m1, r=r098: SteadySolver().solve(m1, r),
        }
        problems = {"": (pq, yq)}
        if N <= a.full_ring_max:
            pf = Problem(m1, Constraints(symmetry="none"))
            problems[" full"] = (pf, pf.free(r098))
            d["n_full"] = pf.dofs.n
        for tag, (p, y) in problems.items():
            for ls in ("sparse", "band") if N <= a.sparse_max else ("band",):
                key = f"cvode{tag} {ls}"
                d[key + " steps"] = relax(p, y, tol=STEADY_TOL, t_max=1e9, linsolver=ls).stats["steps"]
                cases[key] = lambda p=p, y=y, ls=ls: relax(p, y, tol=STEADY_TOL, t_max=1e9, linsolver=ls)
        rounds = a.rounds if N <= 20000 else min(a.rounds, 3) if N <= 200000 else min(a.rounds, 2)
        t0 = time.perf_counter()
        times = interleaved(cases, rounds, {"newton": 5 if N <= 20000 else 1})
        d.update({k: med(v) for k, v in times.items()})
        res[N] = d
        print(f"  N = {N}: done in {time.perf_counter() - t0:.1f} s", flush=True)

    def cell(d: dict, key: str) -> str:
        if key not in d:
            return "n/a"
        steps = d.get(key + " steps")
        return fmt_time(d[key]) + (f" ({steps})" if steps is not None else "")

    rows = []
    for N, d in res.items():
        rows.append(
            [
                N,
                d["n"],
                f"{d['X/R']:.4f}",
                f"{fmt_time(d['newton'])} ({d['iters']})",
                f"{d['newton'] / d['n'] / max(d['iters'], 1) * 1e9:.0f}",
                f"{fmt_time(d['pipeline'])} ({d['pipeline steps']} + {d['pipe_iters']})",
                cell(d, "cvode sparse"),
                cell(d, "cvode band"),
                cell(d, "cvode full sparse"),
                cell(d, "cvode full band"),
            ]
        )
    print(
        "\n"
        + table(
            [
                "N",
                "n",
                "X/R (F=.98)",
                "Newton (it.)",
                "ns/(unknown it.)",
                "pipeline (steps + it.)",
                "CVODE sparse (steps)",
                "CVODE band DQ",
                "full ring CVODE sparse",
                "full ring CVODE band DQ",
            ],
            rows,
        )
    )

    Ns = list(res)
    fits = []
    for key, name in (
        ("newton", "KINSOL Newton"),
        ("pipeline", "pipeline (CVODE + KINSOL)"),
        ("cvode sparse", "CVODE sparse (quarter)"),
        ("cvode band", "CVODE band DQ (quarter)"),
        ("cvode full sparse", "CVODE sparse (full ring)"),
        ("cvode full band", "CVODE band DQ (full ring)"),
    ):
        pts = [(N, res[N][key]) for N in Ns if key in res[N]]
        if len(pts) < 2:
            continue
        slope, ends = fit_exponent([p[0] for p in pts], [p[1] for p in pts])
        big = [p for p in pts if p[0] >= pts[-1][0] / 8] if len(pts) > 2 else pts
        tail = fit_exponent([p[0] for p in big], [p[1] for p in big])[0] if len(big) > 1 else math.nan
        fits.append(
            [
                name,
                f"{pts[0][0]}-{pts[-1][0]}",
                f"{slope:.3f}",
                f"{ends:.3f}",
                f"{tail:.3f} ({big[0][0]}-{big[-1][0]})",
                "<= 1.1",
                "met" if max(slope, ends) <= 1.1 else "NOT met",
            ]
        )
    print(
        "\nExponent of time vs N (LSQ fit of log t on log N; end to end = first to last N; "
        "large N = the last N/8 .. N):"
    )
    print(table(["method", "N range", "LSQ fit", "end to end", "large N", "target", ""], fits))

    print("\ntimings: " + clock.line())
    if not a.no_memory:
        big = max(Ns)
        half = big // 2 - (big // 2) % 4
        mem_rows: list[list[object]] = []
        n_big = 0
        base = run_child(big, "imports", a.fixed_P)
        mem_rows.append(["(imports only)", "", "", "", "", f"{base['ru_maxrss_MB']:.0f}", f"{base['VmHWM_MB']:.0f}"])
        ratios = []
        for case in ("newton",) if a.quick else ("newton", "pipeline", "cvode-full"):
            if case == "cvode-full" and big > a.full_ring_max:
                continue
            pair = []
            for N in (half, big):
                m = run_child(N, case, a.fixed_P)
                pair.append(m)
                n_big = max(n_big, m["n"] if case != "cvode-full" else 0)
                mem_rows.append(
                    [
                        case,
                        N,
                        m["n"],
                        f"{m['setup_peak_MB']:.1f}",
                        f"{m['case_peak_MB']:.1f}",
                        f"{m['ru_maxrss_MB']:.0f}",
                        f"{m['VmHWM_MB']:.0f}",
                    ]
                )
            lo, hi = pair
            ratios.append(
                f"{case}: tracemalloc {hi['case_peak_MB'] / max(lo['case_peak_MB'], 1e-9):.2f}, "
                f"RSS above imports {
                    (hi['VmHWM_MB'] - base['VmHWM_MB']) / max(lo['VmHWM_MB'] - base['VmHWM_MB'], 1e-9):.2f}"
            )
        print(
            f"\nPeak memory (one case per subprocess; tracemalloc = Python/numpy allocations, "
            f"ru_maxrss = whole process incl. SUNDIALS; a dense n x n double matrix would be "
            f"{n_big**2 * 8 / 2**30:.3g} GiB at N = {big} quarter (n = {n_big}), "
            f"(3N)^2 {(3 * big) ** 2 * 8 / 2**30:.3g} GiB):"
        )
        print(
            table(
                ["case", "N", "n", "tracemalloc setup [MB]", "tracemalloc case [MB]", "ru_maxrss [MB]", "VmHWM [MB]"],
                mem_rows,
            )
        )
        print(f"peak(N = {big}) / peak(N = {half}) (2.00 = linear): " + "; ".join(ratios))
    if a.circle_N:
        print(
            f"\nOne steady state from the circle, F = 1, P = 10/N (``SteadySolver().solve(m, m.initial_state())``, "
            f"one subprocess per solve, {a.circle_rounds} interleaved rounds, medians; peak RSS of the whole "
            "process):"
        )
        print(circle_report(circle_target(a.circle_N, a.circle_rounds, a.fixed_P)))
    print(f"\ntotal wall {time.perf_counter() - clock.wall0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

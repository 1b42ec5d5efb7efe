"""A critical_vs map on 2 dask workers (LocalCluster) against serial, in one run.

    python benchmarks/dask_speedup.py [--config twist_phase] [--rounds 3] [--workers 2]
    python benchmarks/dask_speedup.py --quick     # critical_vs_P at N = 64 (test suite)

One process: the config is loaded once and keeps its ``critical_vs`` panels (the map; other panels
are serial studies); ``run_config(config)`` (serial) and
``run_config(config, executor=...)`` on a ``runner.executors.open_executor("dask", workers)``
LocalCluster alternate for ``rounds`` rounds (the cluster stays up).  Reported: the cluster's
start-up, the first dask run (cold workers: imports and numba cache loads in each worker),
the medians of the later runs, the speed-up serial / dask with and without the start-up,
and whether the dask rows equal the serial ones.  On 2 cores the ideal is 2 (less the
serial part of the study: model setup, and for constriction_cusp the refinement of the closing).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from _common import CALIBRATION_QUIET, Clock, calibrate, fmt_time, machine_line, med, table

ROOT = Path(__file__).resolve().parent.parent


def measure(config: str = "twist_phase", rounds: int = 3, workers: int = 2, overrides: tuple[str, ...] = ()) -> dict:
    from ringchain_ida.runner.config import load_config
    from ringchain_ida.runner.execute import run_config
    from ringchain_ida.runner.executors import open_executor

    cfg = load_config(ROOT / "configs" / f"{config}.yaml", list(overrides))
    # the map alone: the config's other panels (twist_phase's fold curve and branch point) are serial studies
    cfg = cfg.model_copy(update={"panels": [p for p in cfg.panels if p.kind == "critical_vs"]})
    t0 = time.perf_counter()
    serial0 = run_config(cfg)  # warm-up in this process (imports, numba caches)
    first_serial = time.perf_counter() - t0
    times: dict[str, list[float]] = {"serial": [], "dask": []}
    cpu: list[float] = []
    cal: list[float] = []
    same = True
    t0 = time.perf_counter()
    with open_executor("dask", workers) as ex:
        startup = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = run_config(cfg, executor=ex)
        first_dask = time.perf_counter() - t0
        same &= _rows(res) == _rows(serial0)
        client = getattr(ex, "_client", None)  # the dask client behind the executor: the workers' CPU clocks
        worker_cpu: list[float] = []
        for r in range(rounds):
            order = ("serial", "dask") if r % 2 == 0 else ("dask", "serial")
            for name in order:
                cal.append(calibrate(3))
                w0 = client.run(time.process_time) if client is not None and name == "dask" else None
                c0, t0 = time.process_time(), time.perf_counter()
                res = run_config(cfg, executor=ex if name == "dask" else None)
                times[name].append(time.perf_counter() - t0)
                if name == "serial":
                    cpu.append(time.process_time() - c0)
                elif w0 is not None:
                    w1 = client.run(time.process_time)
                    worker_cpu.append(max(w1[k] - w0[k] for k in w1))  # the busiest worker
                same &= _rows(res) == _rows(serial0)
    T = {k: med(v) for k, v in times.items()}
    return {
        "config": config,
        "workers": workers,
        "rounds": rounds,
        "T": T,
        "startup": startup,
        "first_dask": first_dask,
        "first_serial": first_serial,
        "serial_cpu": med(cpu),
        "speedup": T["serial"] / T["dask"],
        "speedup_with_startup": T["serial"] / (T["dask"] + startup),
        "same": same,
        "load": med(cal) / CALIBRATION_QUIET,
        "n_values": len(cfg.panels[0].values),
        "busiest_worker_cpu": med(worker_cpu) if worker_cpu else float("nan"),
    }


def _rows(res) -> str:
    return json.dumps(
        {k: v for k, v in res.results.items() if k.startswith("critical_vs") or "critical" in k},
        sort_keys=True,
        default=str,
    )


def report(r: dict) -> str:
    T = r["T"]
    rows = [
        ["serial (in this process, warm)", fmt_time(T["serial"]), "1"],
        [f"dask LocalCluster, {r['workers']} workers (warm)", fmt_time(T["dask"]), f"{r['speedup']:.2f}"],
        ["dask cluster start-up", fmt_time(r["startup"]), ""],
        ["dask first run (cold workers)", fmt_time(r["first_dask"]), f"{T['serial'] / r['first_dask']:.2f}"],
        ["dask start-up + one warm run", fmt_time(T["dask"] + r["startup"]), f"{r['speedup_with_startup']:.2f}"],
    ]
    return (
        f"{r['config']} ({r['n_values']} values), {r['rounds']} interleaved rounds (medians); machine load factor "
        f"{r['load']:.2f}; serial cpu {r['serial_cpu']:.2f} s\n"
        + table(["run", "median", "speed-up vs serial"], rows)
        + f"\nspeed-up on {r['workers']} dask workers: {r['speedup']:.2f} (start-up excluded), "
        f"{r['speedup_with_startup']:.2f} (included); dask rows equal serial rows: {r['same']}"
        + f"\nCPU: serial {r['serial_cpu']:.2f} s, busiest worker {r['busiest_worker_cpu']:.2f} s per dask run: "
        f"with a free core per worker the speed-up would be ~{r['serial_cpu'] / r['busiest_worker_cpu']:.2f}"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="twist_phase")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    clock = Clock()
    print(machine_line())
    if a.quick:
        r = measure("critical_vs_P", 1, a.workers, ("model.N=64",))
    else:
        r = measure(a.config, a.rounds, a.workers)
    print(report(r))
    print(clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())

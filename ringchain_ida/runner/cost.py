"""What one steady state costs at a given N: a per-particle model, measured, stated before a large run.

A steady state (the start state and one CVODE relaxation + KINSOL polish, as every point of
a sweep or scan needs) costs memory in proportion to N: every array, the banded Jacobian and
its sparse LU are O(N).  The time is O(N) for the planar problems and grows a little faster
for the twist problem (more CVODE steps at larger N).  Measured on the development machine
(Intel Xeon, 2 cores, one thread; peak RSS above the ~80 MB of the interpreter and libraries;
K = 64, P = 0.01, the default ``symmetry: quarter``)::

    N        planar, F = 1          twist, K' = K, phi0 = 0.5
    10^4     0.24 s     16 MB       0.76 s     22 MB
    10^5     1.1 s     112 MB       7.8 s     147 MB
    10^6     11 s      861 MB       169 s     1.36 GB
    full ring (symmetry: none), 10^5:  planar 4.6 s 317 MB, twist 34 s 431 MB

The model: time = t_5 (N / 10^5)^b with t_5 = 1.1 s, b = 1 (planar) and t_5 = 7.8 s,
b = 1.33 (twist); memory = 100 MB + N x 1.1 kB (planar) or 1.5 kB (twist); both times 2 (time)
and 1.8 (memory) for ``symmetry: half`` and 4.3 and 2.9 for ``none``.  At N = 10^6 it gives
11 s / 1.2 GB planar and 167 s / 1.6 GB twist; below N ~ 10^4 fixed costs dominate and
nothing is said.

The coefficients belong to the model (``Model.COST``: seconds at 10^5 particles, the
exponent, bytes per particle), so a new model states its own.

The command line states the estimate (one line on stderr) when N >= :data:`ANNOUNCE_N` and
refuses (exit 2, naming the field) when a steady state would need more memory than the machine
has (:func:`memory_limit`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..model.base import Model
from .schema import Config, CriticalPanel

SYMMETRY_TIME = {"quarter": 1.0, "half": 2.0, "none": 4.3}
SYMMETRY_MEMORY = {"quarter": 1.0, "half": 1.8, "none": 2.9}
BASE_BYTES = 100e6
ANNOUNCE_N = 100_000
FALLBACK_LIMIT = 24e9


@dataclass(frozen=True)
class Estimate:
    """Expected wall time [s] and peak memory [bytes] of one steady state."""

    N: int
    seconds: float
    bytes: float

    def text(self) -> str:
        return f"expected ~{_seconds(self.seconds)} and ~{self.bytes / 1e9:.2g} GB per steady state"


def _seconds(t: float) -> str:
    if t < 120:
        return f"{t:.2g} s"
    if t < 7200:
        return f"{t / 60:.2g} min"
    return f"{t / 3600:.2g} h"


def estimate(model: Model, symmetry: str = "quarter", N: int | None = None) -> Estimate:
    """The per-particle model above (``model.COST``) for one steady state of ``model`` (at N particles)."""
    N = int(model.N if N is None else N)
    seconds_1e5, exponent, per_particle = model.COST
    t = seconds_1e5 * (N / 1e5) ** exponent * SYMMETRY_TIME.get(symmetry, 4.3)
    b = BASE_BYTES + N * per_particle * SYMMETRY_MEMORY.get(symmetry, 2.9)
    return Estimate(N, t, b)


def memory_limit() -> float:
    """The machine's physical memory [bytes] (24 GB if it cannot be read)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return FALLBACK_LIMIT


def largest(config: Config) -> tuple[Estimate, str, Model]:
    """The costliest steady state any panel needs: its estimate, the field that sets its N, its model."""
    best: tuple[Estimate, str, Model] | None = None
    sym = config.solver.symmetry
    for i, p in enumerate(config.panels):
        m = config.panel_model(p)
        cands = [(m.N, f"panels[{i}].model.N" if "N" in p.model else "model.N")]
        if isinstance(p, CriticalPanel) and p.parameter == "N":
            cands.append((int(max(p.values)), f"panels[{i}].values"))
        for n, field in cands:
            est = estimate(m, sym, n)
            if best is None or (est.bytes, est.seconds) > (best[0].bytes, best[0].seconds):
                best = (est, field, m)
    assert best is not None  # a config has at least one panel
    return best


def preflight(config: Config) -> tuple[str | None, str | None, str | None]:
    """(field, problem, note) for the largest N: a problem if it cannot fit in memory, a note if large."""
    est, field, model = largest(config)
    N = est.N
    limit = memory_limit()
    if est.bytes > limit:
        problem = (
            f"N = {N} needs ~{est.bytes / 1e9:.3g} GB per steady state, more than this machine's "
            f"{limit / 1e9:.3g} GB (cost model: 100 MB + {model.COST[2] / 1e3:.2g} kB per "
            "particle; see ringchain_ida/runner/cost.py)"
        )
        return field, problem, None
    if N >= ANNOUNCE_N:
        return field, None, f"{field} = {N}: {est.text()} (cost model in ringchain_ida/runner/cost.py)"
    return field, None, None

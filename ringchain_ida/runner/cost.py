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

The command line states the estimate (one line on stderr) when N >= :data:`ANNOUNCE_N` and
refuses (exit 2, naming the field) when a steady state would need more memory than the machine
has (:func:`memory_limit`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from .schema import Config, CriticalPanel

SECONDS_AT_1E5 = {False: 1.1, True: 7.8}  # planar, twist (quarter symmetry)
TIME_EXPONENT = {False: 1.0, True: 1.33}
BYTES_PER_PARTICLE = {False: 1100.0, True: 1500.0}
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


def estimate(N: int, twist: bool = False, symmetry: str = "quarter") -> Estimate:
    """The per-particle model above for one steady state of N particles."""
    twist = bool(twist)
    t = SECONDS_AT_1E5[twist] * (N / 1e5) ** TIME_EXPONENT[twist] * SYMMETRY_TIME.get(symmetry, 4.3)
    b = BASE_BYTES + N * BYTES_PER_PARTICLE[twist] * SYMMETRY_MEMORY.get(symmetry, 2.9)
    return Estimate(int(N), t, b)


def memory_limit() -> float:
    """The machine's physical memory [bytes] (24 GB if it cannot be read)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return FALLBACK_LIMIT


def largest_N(config: Config) -> tuple[int, str, bool]:
    """The largest N any panel uses, the field that sets it, and whether that panel is a twist problem."""
    best = (config.model.N, "model.N", config.model.twist)
    for i, p in enumerate(config.panels):
        twist = bool(p.model.get("twist", config.model.twist))
        cands = []
        if "N" in p.model:
            cands.append((int(p.model["N"]), f"panels[{i}].model.N"))
        else:
            cands.append((config.model.N, "model.N"))
        if isinstance(p, CriticalPanel) and p.parameter == "N":
            cands.append((int(max(p.values)), f"panels[{i}].values"))
        for n, field in cands:
            if n > best[0] or (n == best[0] and twist and not best[2]):
                best = (n, field, twist)
    return best


def preflight(config: Config) -> tuple[str | None, str | None, str | None]:
    """(field, problem, note) for the largest N: a problem if it cannot fit in memory, a note if large."""
    N, field, twist = largest_N(config)
    est = estimate(N, twist, config.solver.symmetry)
    limit = memory_limit()
    if est.bytes > limit:
        problem = (
            f"N = {N} needs ~{est.bytes / 1e9:.3g} GB per steady state, more than this machine's "
            f"{limit / 1e9:.3g} GB (cost model: 100 MB + {BYTES_PER_PARTICLE[twist] / 1e3:.2g} kB per "
            "particle; see ringchain_ida/runner/cost.py)"
        )
        return field, problem, None
    if N >= ANNOUNCE_N:
        return field, None, f"{field} = {N}: {est.text()} (cost model in ringchain_ida/runner/cost.py)"
    return field, None, None

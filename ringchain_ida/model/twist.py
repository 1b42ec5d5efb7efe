"""The twisted ring chain: clamped end regions rotated by +/- phi0 (Eq. 7), pressure along e_t (Eq. 8).

Its contacts (``AxisGeometry``) are the chain reaching the y axis anywhere: a particle whose
approach is one coordinate (the forced pair in the mirror-symmetric states) reaching
rho = 0, or a bond passing through the axis (its ends' azimuths about y a half turn
apart).  A bond on the axis is held by the ``Link`` g = x_a z_b - z_a x_b = 0 (frictionless:
its contact point slides along the bond); a particle by x = z = 0 with y free.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import geometry, kernels
from .base import ContactGeometry, ParameterError, register
from .chain import RingChain, kernels_sign
from .problem import Contact, Link

LET_GO = 1e-7
"""How far (x the length scale) a released site or bond is put off the axis, to its side: ten times
CVODE's absolute tolerance (1e-8 x the length scale), so the side is not lost in the integration error."""
TWO_PI = 2.0 * math.pi
_NO_TURNS = np.zeros(0)
_CLAMP_ROWS: dict[tuple, tuple[np.ndarray, tuple[np.ndarray, ...]]] = {}
BOND_Q = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])
"""g = v^T Q v / 2 = x_a z_b - z_a x_b for v = (x_a, z_a, x_b, z_b): the bond (a, b) meets the y axis."""


def wrap(a):
    """Angles into [-pi, pi)."""
    return (np.asarray(a) + math.pi) % TWO_PI - math.pi


@functools.lru_cache(maxsize=64)
def clamp_sites(N: int, rule: str) -> np.ndarray:
    """The clamped particles of Eq. (7) (``geometry.clamp_mask``) as sorted indices, cached read-only."""
    m = np.flatnonzero(geometry.clamp_mask(N, rule))
    m.flags.writeable = False
    return m


def pressure_sign(N: int) -> np.ndarray:
    """The sign s_i of e_t, Eq. (8) (``chain.kernels_sign``)."""
    return kernels_sign(N)


@register
@dataclass(frozen=True)
class TwistChain(RingChain):
    """The 3D twist problem: Eq. (8) with the end regions of Eq. (7) clamped.

    Constraints need ``clamp_ref``: the F = 0, phi0 = 0 spheroid whose end regions
    Eq. (7) rotates by +/- phi0.
    """

    kind = "twist"
    COST = (7.8, 1.33, 1500.0)  # measured (runner/cost.py): more CVODE steps at larger N
    TWISTED_PRESSURE = True  # e_t = s_i (-z_i, 0, x_i) / rho_i, Eq. (8); e_z on the axis (its in-plane limit)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.N % 4:
            raise ParameterError(f"N must be divisible by 4 for the twist problem, got {self.N}")

    def _model_pin_mask(self, constraints: Any, mask: np.ndarray) -> None:
        mask[clamp_sites(self.N, self.clamp_rule)] = True

    def _model_pin_values(self, constraints: Any, vals: np.ndarray) -> None:
        if constraints.clamp_ref is None:
            raise ParameterError("the twist problem needs clamp_ref (the F=0 spheroid)")
        if self.clamp_rule != "symmetric" and constraints.symmetry != "none":
            raise ParameterError(
                f"clamp_rule {self.clamp_rule!r} breaks the mirror symmetry: "
                "use the full-ring unknowns (solver.symmetry: none)"
            )
        geometry.clamp_into(vals, self._clamp_rows(constraints.clamp_ref), self.phi0)

    def _clamp_rows(self, ref: np.ndarray) -> tuple[np.ndarray, ...]:
        """``geometry.clamp_rows`` of the reference at the clamps, cached per reference array (the same
        array object: a family's problems share it; references are never changed in place) so that a
        new phi0 costs one compiled pass."""
        key = (id(ref), self.N, self.clamp_rule)
        hit = _CLAMP_ROWS.get(key)
        if hit is not None:  # the entry keeps its array alive: no other array has this id meanwhile
            return hit[1]
        rows = geometry.clamp_rows(ref, clamp_sites(self.N, self.clamp_rule))
        if len(_CLAMP_ROWS) >= 64:
            _CLAMP_ROWS.pop(next(iter(_CLAMP_ROWS)))
        _CLAMP_ROWS[key] = (ref, rows)  # the reference kept alive with its rows: its id is not reused
        return rows

    def contact_geometry(self, constraints: Any) -> ContactGeometry:
        return AxisGeometry(self, constraints)

    def links(self, constraints: Any) -> list[Link]:
        """A held bond (a, b) meets the axis: x_a z_b - z_a x_b = 0 (``BOND_Q``)."""
        return [
            Link(np.array([3 * a, 3 * a + 2, 3 * b, 3 * b + 2]), BOND_Q, c.side)
            for c in constraints.contacts
            if c.kind == "bond"
            for a, b in [c.sites]
        ]

    def winding(self, r: np.ndarray, constraints: Any = None) -> np.ndarray:
        """The total azimuth (about y) turned by each arc between its clamps: (right, left) [rad].

        Right: from the bottom clamp through i = 1 to the top clamp; left: from the top clamp
        through i = N/2 + 1 to the bottom clamp.  Untwisted 0; the clamps alone fix it to
        2 phi0 + 2 pi n; only the chain passing through the axis changes n.  Held particles
        count at the azimuth they came from, a held bond as a half turn to its side.
        """
        N = self.N
        az = np.arctan2(r[:, 2], r[:, 0])
        inc = wrap(np.roll(az, -1) - az)  # bond m -> m + 1
        if constraints is not None:
            sides = {0: 0.0, N // 2: math.pi} if constraints.hold else {}
            sides.update({c.sites[0]: c.side for c in constraints.contacts if c.kind == "site"})
            for m, th in sides.items():
                az[m] = th
            rho = np.hypot(r[:, 0], r[:, 2])
            for c in constraints.contacts:  # a held bond's nearer end: exactly opposite the other (g = 0)
                if c.kind == "bond":
                    a, b = c.sites
                    half = math.copysign(math.pi, c.side)
                    if rho[a] < rho[b]:
                        az[a] = az[b] - half
                    else:
                        az[b] = az[a] + half
            inc = wrap(np.roll(az, -1) - az)
            for c in constraints.contacts:
                if c.kind == "bond":
                    inc[c.sites[0]] = math.copysign(math.pi, c.side)
        cm = geometry.clamp_mask(N, self.clamp_rule)
        out = []
        m = np.arange(N)
        for arc in (np.roll(m, N // 4)[: N // 2 + 1], m[N // 4 : 3 * N // 4 + 1]):
            free = arc[~cm[arc]]
            bonds = np.arange(free[0] - 1, free[-1] + 1) % N if free[0] <= free[-1] else None
            if bonds is None:  # the arc wraps through m = 0
                bonds = np.r_[np.arange(free[0] - 1, N), np.arange(0, free[-1] + 1)] % N
            out.append(float(inc[bonds].sum()))
        return np.array(out)

    def profile_2d(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(+/- r_i, y_i): the distance from the y axis, signed by the side of the ring."""
        return np.hypot(r[:, 0], r[:, 2]) * pressure_sign(self.N), r[:, 1].copy()

    profile_xlabel = "$r_i$ (signed by side)"


_AXIS_CANDIDATES: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _axis_candidates(model: TwistChain, c: Any, group: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(candidate sites, whether each is the forced pair's orbit, candidate bonds (first site)).

    Sites: kept in a plane through the axis by a mirror (z forced to 0, x free), one per orbit.
    Bonds: (a, a + 1) not both pinned, with no end on the axis, held or a site candidate, one
    per orbit, and not in the orbit of a held bond.
    """
    N = model.N
    m = np.arange(N)
    if c.fixed_X is not None:
        return m[:0], np.zeros(0, bool), m[:0]
    mask, vals = model.pins(c)
    on_axis = mask[:, 0] & mask[:, 2] & (vals[:, 0] == 0.0) & (vals[:, 2] == 0.0)
    xz_pinned = mask[:, 0] & mask[:, 2]
    imgs = np.stack([img for img, *_ in group])  # (G, N)
    z_zero = np.zeros(N, bool)
    for img, sgn, _ in group[1:]:
        z_zero |= (img == m) & (sgn[2] < 0) & (sgn[0] > 0)
    sites = m[z_zero & ~mask[:, 0] & (imgs.min(axis=0) == m)]
    pair = np.array([set(imgs[:, s_].tolist()) == {0, N // 2} for s_ in sites], bool)
    blocked = on_axis.copy()
    for s_ in sites:
        blocked[imgs[:, s_]] = True
    a, b = m, (m + 1) % N
    ia, ib = imgs[:, a], imgs[:, b]
    keys = (np.minimum(ia, ib) * N + np.maximum(ia, ib)).min(axis=0)  # one number per bond orbit
    own = np.minimum(a, b) * N + np.maximum(a, b)
    held = [h.sites for h in c.contacts if h.kind == "bond"]
    for x, y in held:  # next to a held bond the contact is its slide, not a new contact
        for s_ in (x, y):
            blocked[imgs[:, s_]] = True
    held_keys = {int(keys[x]) if (x + 1) % N == y else int(keys[y]) for x, y in held}
    ok = ~(xz_pinned[a] & xz_pinned[b]) & ~blocked[a] & ~blocked[b] & (keys == own) & ~np.isin(keys, list(held_keys))
    return sites, pair, m[ok]


class AxisGeometry(ContactGeometry):
    """The twist's contacts: the chain reaching the y axis (``TwistChain``; the rule is ``solvers.contacts``).

    Candidates, while open:
      site  a particle that a mirror keeps in a plane through the axis (z = 0; in the symmetric
            states the forced pair): gap sigma x, sigma its side.  In the quarter symmetry the two
            forced particles are one orbit and their contact is the paper's pair hold.
      bond  a bond (a, a + 1) with neither end held: gap pi - |dtheta|, dtheta the azimuth turned
            from a to a + 1, followed continuously from step to step; it reaches 0 when the bond
            passes through the axis.
    Holds: a site at x = z = 0 (y free) remembers the azimuth it came from; it is released
    when its own force (in x, z) points into the sector of directions that keep the chain's
    winding about the axis (between the antipodes of its neighbours, on the side it came from).
    A bond is held by its ``Link`` while the free motion pushes it through (generic); its
    contact point at s = -a.d / |d|^2 (d = b - a in x, z) slides; at s = 0 or 1 the hold passes
    to that end particle (a site hold on the side it came from).
    """

    def __init__(self, model: TwistChain, constraints: Any) -> None:
        super().__init__(model, constraints)
        N = model.N
        c = constraints
        self.N = N
        _, group = model.symmetry_group(c.symmetry)
        self.group = group
        key = (model.structure_key(), model.clamp_rule, c.symmetry, c.hold_key(), c.fixed_X is None)
        cached = _AXIS_CANDIDATES.get(key)
        if cached is None:
            cached = _axis_candidates(model, c, group)
            if len(_AXIS_CANDIDATES) > 64:
                _AXIS_CANDIDATES.pop(next(iter(_AXIS_CANDIDATES)))
            _AXIS_CANDIDATES[key] = cached
        self.sites, self.site_pair, self.bonds = cached
        self.open = c.fixed_X is None
        self.groups = np.r_[np.zeros(self.sites.size, int), np.ones(self.bonds.size, int)]  # one event each
        self.sigma: np.ndarray | None = None
        self.dth: np.ndarray | None = None

    # --- geometry -----------------------------------------------------------------------
    def _azimuth(self, r: np.ndarray, sites: np.ndarray) -> np.ndarray:
        """Azimuths about y; for a particle on the axis, the direction of its force (where it goes)."""
        x, z = r[sites, 0], r[sites, 2]
        az = np.arctan2(z, x)
        tiny = (x * x + z * z) <= (1e-12 * self.model.length_scale) ** 2
        if tiny.any():
            f = self.model.forces(r, sites[tiny])
            az[tiny] = np.arctan2(f[:, 2], f[:, 0])
        return az

    def _bond_turns(self, r: np.ndarray) -> np.ndarray:
        a, b = self.bonds, (self.bonds + 1) % self.N
        return wrap(self._azimuth(r, b) - self._azimuth(r, a))

    def _pass(self, r: np.ndarray, commit: bool) -> np.ndarray:
        """The gaps (or, with ``commit``, the memory carried to r, in place) in one compiled pass
        (``kernels.axis_gaps``); where a bond end lies on the axis the turns come from ``_bond_turns``."""
        out = np.empty(self.sites.size + self.bonds.size)
        tiny = 1e-12 * self.model.length_scale
        args = (r, self.sites, self.sigma, self.bonds, self.dth, self.N, tiny)
        if not kernels.axis_gaps(*args, _NO_TURNS, out, commit):
            kernels.axis_gaps(*args, self._bond_turns(r), out, commit)
        return out

    def gaps(self, r: np.ndarray) -> np.ndarray:
        if self.sigma is None:
            self._start(r)
        return self._pass(r, commit=False)

    def _start(self, r: np.ndarray) -> None:
        x = r[self.sites, 0]
        f = self.model.forces(r, self.sites)[:, 0] if self.sites.size else np.zeros(0)
        self.sigma = np.where(x != 0.0, np.sign(x), np.where(f >= 0.0, 1.0, -1.0))
        d = self._bond_turns(r)
        # a bond just released from the axis (|d| = pi to round-off): the side it moves to
        near = np.abs(d) > math.pi * (1.0 - 1e-9)
        if near.any():
            a, b = self.bonds[near], (self.bonds[near] + 1) % self.N
            ends = np.unique(np.r_[a, b])
            f3 = np.zeros((self.N, 3))
            f3[ends] = self.model.forces(r, ends)
            g_dot = f3[a, 0] * r[b, 2] + r[a, 0] * f3[b, 2] - f3[a, 2] * r[b, 0] - r[a, 2] * f3[b, 0]
            d[near] = np.where(g_dot >= 0.0, 1.0, -1.0) * math.pi
        inherited = getattr(self, "_inherited", None)
        if inherited is not None:  # continue the memory from before the switch
            turns, sides = inherited
            for j, a in enumerate(self.bonds.tolist()):
                if a in turns:
                    d[j] = turns[a] + wrap(d[j] - turns[a])
            for k, s_ in enumerate(self.sites.tolist()):
                if s_ in sides:
                    self.sigma[k] = sides[s_]
        self.dth = d

    def inherit(self, previous: ContactGeometry) -> None:
        """The unwrapped turns of the bonds and the sides of the sites that stay candidates."""
        if not isinstance(previous, AxisGeometry) or previous.dth is None:
            return
        self._inherited = (
            dict(zip(previous.bonds.tolist(), previous.dth.tolist(), strict=True)),
            dict(zip(previous.sites.tolist(), previous.sigma.tolist(), strict=True)),
        )

    def accept(self, r: np.ndarray) -> None:
        if self.sigma is None:
            self._start(r)
            return
        self._pass(r, commit=True)

    def made(self, k: int, r: np.ndarray) -> Any:
        ns = self.sites.size
        if k < ns:
            if self.site_pair[k]:
                return "pair"
            return Contact("site", (int(self.sites[k]),), 0.0 if self.sigma[k] > 0 else math.pi)
        j = k - ns
        a = int(self.bonds[j])
        return Contact("bond", (a, (a + 1) % self.N), 1.0 if self.dth[j] > 0 else -1.0)

    # --- holds --------------------------------------------------------------------------
    def _sector(self, r: np.ndarray, site: int, side: float) -> tuple[float, float, float]:
        """(start, width, local winding w) of the directions that keep the winding at ``site``."""
        N = self.N
        tp, tn = self._azimuth(r, np.array([(site - 1) % N, (site + 1) % N]))
        w = float(wrap(side - tp) + wrap(tn - side))
        return float(tp - math.pi + max(w, 0.0)), TWO_PI - abs(w), w

    def releases(self, r: np.ndarray, f: np.ndarray, holds: list) -> np.ndarray:
        out = []
        for h in holds:
            if h == "pair":
                out.append(self.model.release_force(r))
                continue
            m = h.sites[0]
            start, W, _ = self._sector(r, m, h.side)
            fx, fz = f[m, 0], f[m, 2]
            phi = (math.atan2(fz, fx) - start) % TWO_PI
            out.append(math.hypot(fx, fz) * math.sin(0.5 * phi) * math.sin(0.5 * (W - phi)))
        return np.array(out)

    def slides(self, r: np.ndarray, holds: list) -> np.ndarray:
        out = np.full((len(holds), 2), np.inf)
        for k, h in enumerate(holds):
            if h != "pair" and h.kind == "bond":
                a, b = h.sites
                p, d = r[a, [0, 2]], r[b, [0, 2]] - r[a, [0, 2]]
                s = -float(p @ d) / max(float(d @ d), 1e-300)
                out[k] = (s, 1.0 - s)
        return out

    def slid(self, hold: Any, end: int, r: np.ndarray) -> Any:
        a, b = hold.sites
        N = self.N
        d = r[b, [0, 2]] - r[a, [0, 2]]
        half = math.copysign(math.pi, hold.side)
        if end == 0:  # a reached the axis along -d: the path a-1 -> a -> b turns w
            prev = float(self._azimuth(r, np.array([(a - 1) % N]))[0])
            w = float(wrap(math.atan2(-d[1], -d[0]) - prev)) + half
            return Contact("site", (a,), prev + 0.5 * w)
        prev = float(self._azimuth(r, np.array([a]))[0])  # b reached it along +d: a -> b -> b+1
        nxt = float(self._azimuth(r, np.array([(b + 1) % N]))[0])
        w = half + float(wrap(nxt - math.atan2(d[1], d[0])))
        return Contact("site", (b,), prev + 0.5 * w)

    def let_go(self, hold: Any, r: np.ndarray) -> np.ndarray:
        """A released site or bond moved ``LET_GO`` x the length scale off the axis, to the side it was
        held on (the site along the azimuth it came from; the bond normal to itself, so that g has
        its open sign): exactly on the axis its side is not defined by the state."""
        if hold == "pair":
            return r
        eps = LET_GO * self.model.length_scale
        r = np.array(r, float)
        if hold.kind == "site":
            m = hold.sites[0]
            r[m, 0] = eps * math.cos(hold.side)
            r[m, 2] = eps * math.sin(hold.side)
            return r
        a, b = hold.sites
        d = r[b, [0, 2]] - r[a, [0, 2]]
        nd = max(float(np.hypot(*d)), 1e-300)
        n = np.array([d[1], -d[0]]) / nd  # moving both ends by delta n changes g by delta |d|
        g = float(r[a, 0] * r[b, 2] - r[a, 2] * r[b, 0])
        delta = (math.copysign(eps, hold.side) * nd - g) / nd  # the bond's line at eps from the axis, on its side
        r[[a, b]] += delta * np.array([n[0], 0.0, n[1]])
        return r

    def reanchor(self, r: np.ndarray, holds: list) -> list:
        out = []
        for h in holds:
            if h != "pair" and h.kind == "site":
                N = self.N
                tp = float(self._azimuth(r, np.array([(h.sites[0] - 1) % N]))[0])
                _, _, w = self._sector(r, h.sites[0], h.side)
                h = Contact("site", h.sites, float(wrap(tp + 0.5 * w)))
            out.append(h)
        return out

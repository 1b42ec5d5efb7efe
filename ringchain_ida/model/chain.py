"""The single ring chain of Eqs. (1), (4), (6) and (8): the code that planar and twist share.

Index convention: the paper numbers particles i = 1..N; this package stores them
0-based, m = i - 1, so particle i = 1 is row 0 and the forced partner i = N/2 + 1
is row N/2.  Particle m sits at angle theta_m = 2 pi m / N on the initial circle
(counter-clockwise), so i = 1 is at theta = 0 and i = N/4 + 1 at the top.

The stencil is m, m + 1, m - 1 (mod N): the Jacobian is cyclic block-tridiagonal and
banded in the interleaved order 1, N, 2, N-1, ...  A subclass supplies the vector e
of the pressure term (``TWISTED_PRESSURE``: e_z or e_t) and its own pins (``_model_pin_mask``, ``_model_pin_values``).

Optional bending (``kappa`` > 0, not in the paper; docs/bilayer.md section 2): the discrete
curvature energy (kappa/2) sum |r_{m+1} - 2 r_m + r_{m-1}|^2 / a0^3 of ``bending``, with a0 the
bond 2 R0 sin(pi/N) of the circle of Eq. (3) (R0 = P / (4 K sin^2(pi/N)), independent of kappa).
Its force is linear and reaches m +/- 2: the stencil becomes m, m+1, m-1, m+2, m-2 (band 14 in
the interleaved order instead of 8).  With kappa = 0 nothing changes.
"""

from __future__ import annotations

import functools
import math
from abc import abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from . import bending, geometry, kernels, theory
from .base import Model, ParameterError

_NO_SIGN = np.ones(1)
_PIN_MASKS: dict[tuple, np.ndarray] = {}  # RingChain._pin_mask
_OWN_KERNELS: dict[type, bool] = {}  # RingChain._compiled, per class


@functools.lru_cache(maxsize=64)
def kernels_sign(N: int) -> np.ndarray:
    """s_i of Eq. (8): + for i <= N/4 and i >= 3N/4 + 1, - for N/4 + 1 <= i <= 3N/4 (m = i - 1).

    In the z = 0 plane this makes e_t = e_z on both halves, so Eq. (8) reduces to Eq. (1) there.
    """
    m = np.arange(N)
    s = np.where((4 * m < N) | (4 * m >= 3 * N), 1.0, -1.0)
    s.flags.writeable = False  # cached
    return s


SYMMETRIES = ("quarter", "half", "s2", "s12", "none")

# The distinct sectors (chi1, chi2) of each symmetry: the characters of S1 and S2 that its elements see.
SECTORS = {
    "quarter": [(1, 1), (-1, 1), (1, -1), (-1, -1)],
    "half": [(1, 1), (-1, 1)],
    "s2": [(1, 1), (1, -1)],
    "s12": [(1, 1), (-1, 1)],
    "none": [(1, 1)],
}


def interleaved_position(N: int) -> np.ndarray:
    """Position of particle m in the order 0, N-1, 1, N-2, ... (1, N, 2, N-1, ... 1-based)."""
    m = np.arange(N)
    return np.where(m < N // 2, 2 * m, 2 * (N - m) - 1)


@functools.lru_cache(maxsize=64)
def mirror_group(N: int, symmetry: str) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray, tuple[int, int]]]]:
    """Representatives and group elements (image, coordinate signs, (a, b) for S1^a S2^b) of a ring of N.

    S1: i -> N+2-i with (x, y, z) -> (x, -y, -z) (the mirror through the forced pair);
    S2: i -> N/2+2-i with (x, y, z) -> (-x, y, -z).  Symmetries: "quarter" {e, S1, S2, S1 S2},
    "half" {e, S1}, "s2" {e, S2}, "s12" {e, S1 S2} (the rotation by pi about y), "none" {e}.
    "s2" and "s12" are the isotropy subgroups of the twist's symmetry-breaking modes.
    Cached (read-only arrays).
    """
    m = np.arange(N)
    m.flags.writeable = False
    ident = (m, np.ones(3), (0, 0))
    s1 = ((N - m) % N, np.array([1.0, -1.0, -1.0]), (1, 0))
    s2 = ((N // 2 - m) % N, np.array([-1.0, 1.0, -1.0]), (0, 1))
    s12 = ((N // 2 + m) % N, np.array([-1.0, -1.0, 1.0]), (1, 1))
    for img in (s1[0], s2[0], s12[0]):
        img.flags.writeable = False
    if symmetry == "none":
        return m, [ident]
    if symmetry == "half":
        return np.arange(N // 2 + 1), [ident, s1]
    if symmetry in ("quarter", "s2") and N % 4:
        raise ParameterError(f"N must be divisible by 4 for the symmetric states (symmetry {symmetry!r}), got N={N}")
    if symmetry == "quarter":
        return np.arange(N // 4 + 1), [ident, s1, s2, s12]
    if symmetry == "s2":
        return np.arange(N // 4, 3 * N // 4 + 1), [ident, s2]
    if symmetry == "s12":
        return np.arange(N // 2), [ident, s12]
    raise ParameterError(f"symmetry must be one of {SYMMETRIES}, got {symmetry!r}")


@dataclass(frozen=True)
class RingChain(Model):
    """The ring chain: N particles, springs K, pressure P, squeeze K'' and constriction F.

    N        number of particles (even, at least 16; divisible by 4 for the symmetric states)
    K        spring constant of the chain, Eq. (1)
    P        strength of the pressure-like force, Eq. (1) (> 0: it sets the length scale R)
    K_prime  spring constant K' of the virtual circular chain; the squeeze is
             K2 = K'' = 4 K' sin^2(pi/N) (N' = N as in the paper), Eq. (6)
    F        ring-constriction force on i = 1 and i = N/2 + 1, Eq. (4)
    phi0     twist angle of the clamped end regions, Eq. (7) (twist model only)
    clamp_rule  how Eq. (7)'s index bounds are read (see ``geometry.clamp_mask``)
    kappa    bending modulus of the discrete curvature energy (``bending``; 0: the paper's chain)
    """

    FIELD_DOCS: ClassVar[dict[str, str]] = {
        "N": "number of particles (>= 16, even; divisible by 4 for the symmetric states and the twist)",
        "K": "spring constant K of Eq. (1) (> 0)",
        "P": "pressure-like force P of Eq. (1) (> 0: it sets the length scale R = P / (4 K sin^2(pi/N)))",
        "K_prime": "K' of the virtual chain; K'' = 4 K' sin^2(pi/N), Eq. (6) (>= 0)",
        "F": "ring-constriction force F on i = 1, N/2+1, Eq. (4) (>= 0)",
        "phi0": "twist angle phi0 of the clamped end regions, Eq. (7) (twist model) [rad]",
        "clamp_rule": "Eq. (7)'s clamp bounds: on i-1, centred (symmetric); or on i in integer arithmetic "
        "(integer: off-centre by one particle, needs solver.symmetry: none)",
        "kappa": "bending modulus: (kappa/2) sum |r_{i+1} - 2 r_i + r_{i-1}|^2 / a0^3, a0 = 2 R0 sin(pi/N) the bond "
        "of the circle of Eq. (3); not in the paper (>= 0; 0: no bending) [force length^2]",
    }

    N: int
    K: float = 64.0
    P: float = 0.01
    K_prime: float = 0.0
    F: float = 0.0
    phi0: float = 0.0
    clamp_rule: str = "symmetric"
    kappa: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.N, int) or isinstance(self.N, bool):
            raise ParameterError(f"N must be an integer, got {self.N!r}")
        if self.N < 16:
            raise ParameterError(f"N must be at least 16, got {self.N}")
        if self.N % 2:
            raise ParameterError(f"N must be even (forced pair i=1, N/2+1), got {self.N}")
        self._check_finite(K=self.K, P=self.P, K_prime=self.K_prime, F=self.F, phi0=self.phi0, kappa=self.kappa)
        if self.K <= 0:
            raise ParameterError(f"K must be positive, got {self.K}")
        if self.P < 0:
            raise ParameterError(f"P must be non-negative, got {self.P}")
        if self.K_prime < 0:
            raise ParameterError(f"K_prime must be non-negative, got {self.K_prime}")
        if self.F < 0:
            raise ParameterError(f"F must be non-negative, got {self.F}")
        if self.kappa < 0:
            raise ParameterError(f"kappa must be non-negative, got {self.kappa}")
        if self.kappa > 0 and self.P <= 0:
            raise ParameterError("kappa > 0 needs P > 0 (the bond a0 of the circle of Eq. (3) sets its scale)")
        if self.clamp_rule not in geometry.CLAMP_RULES:
            raise ParameterError(f"clamp_rule must be one of {geometry.CLAMP_RULES}, got {self.clamp_rule!r}")

    # --- derived parameters ---------------------------------------------------------
    @property
    def K2(self) -> float:
        """K'' = 4 K' sin^2(pi/N), the squeeze constant of Eq. (6)."""
        return 4.0 * self.K_prime * math.sin(math.pi / self.N) ** 2

    @property
    def circle_radius(self) -> float:
        """R = P / (4 K sin^2(pi/N)), Eq. (3) (exact on the lattice, K'' = 0).

        With bending: P / (4 K s^2 + 16 kappa s^4 / a0^3), s = sin(pi/N) (``bending.circle_radius``).
        """
        if self.kappa:
            return bending.circle_radius(self.N, self.K, self.P, self.kappa, self.bond_ref)
        return self.P / (4.0 * self.K * math.sin(math.pi / self.N) ** 2)

    @property
    def bond_ref(self) -> float:
        """a0 = 2 R0 sin(pi/N): the bond of the circle of Eq. (3), R0 = P / (4 K sin^2(pi/N)) (no bending)."""
        s = math.sin(math.pi / self.N)
        return 2.0 * self.P / (4.0 * self.K * s * s) * s

    @property
    def bending_modulus(self) -> float | None:
        """kappa_c = kappa (a/a0)^3, the continuum modulus at the circle's bond a (None without bending)."""
        if not self.kappa:
            return None
        return bending.kappa_continuum(self.kappa, self.bond_ref, 2.0 * self.circle_radius * math.sin(math.pi / self.N))

    # --- scales -----------------------------------------------------------------------
    @property
    def length_scale(self) -> float:
        """The circle radius R of Eq. (3)."""
        return max(self.circle_radius, 1e-12)

    @property
    def force_scale(self) -> float:
        """Spring tension K 2 pi R / N of the circle: the scale of every force term."""
        R = self.circle_radius if self.P > 0 else 1.0
        return self.K * 2.0 * math.pi * R / self.N

    @property
    def rate_scale(self) -> float:
        """4 K sin^2(pi/N): the slowest relaxation rate of the free circle (its breathing mode)."""
        return 4.0 * self.K * math.sin(math.pi / self.N) ** 2

    # --- sites, stencil, ordering, symmetry -----------------------------------------
    @property
    def n_sites(self) -> int:
        return self.N

    def neighbours(self) -> np.ndarray:
        if self.kappa:
            return bending.bending_neighbours(self.N)  # m, m+1, m-1, m+2, m-2
        m = np.arange(self.N)
        return np.stack([m, (m + 1) % self.N, (m - 1) % self.N])

    def structure_key(self) -> tuple:
        """The bending term widens the stencil to 5 slots."""
        return (type(self), self.n_sites, self.kappa > 0)

    def band_position(self) -> np.ndarray:
        return interleaved_position(self.N)

    def symmetry_group(self, symmetry: str) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray, tuple[int, int]]]]:
        return mirror_group(self.N, symmetry)

    def sectors(self, symmetry: str) -> list[tuple[int, int]]:
        """The distinct sectors (chi1, chi2) of ``symmetry``, the symmetric one (1, 1) first."""
        mirror_group(self.N, symmetry)  # validates
        return SECTORS[symmetry]

    @property
    def pair(self) -> list[int]:
        """The forced pair i = 1 and i = N/2 + 1 (rows 0 and N/2)."""
        return [0, self.N // 2]

    def pins(self, constraints: Any) -> tuple[np.ndarray, np.ndarray]:
        """Frozen coordinates: the model's own (``_model_pin_mask``), the contact holds, fixed X.

        The pair hold puts both forced particles on the axis, x = 0 (and z = 0), where the
        mirror symmetries make that their meeting point; where they do not (symmetry "half"
        or "none") the pair is glued instead (``shares``).  A site contact holds its particle
        (and its mirror images) at x = z = 0 with y free.  The mask is cached (read-only) per
        everything it depends on (``_pin_mask``); the values are computed on every call.
        """
        N = self.N
        vals = np.zeros((N, 3))
        self._model_pin_values(constraints, vals)  # first: it validates the constraints
        mask = self._pin_mask(constraints)
        if constraints.fixed_X is not None:  # x_1 = -x_{N/2+1} = X, y = z = 0
            pair = self.pair
            vals[pair] = 0.0
            vals[0, 0], vals[N // 2, 0] = constraints.fixed_X, -constraints.fixed_X
        return mask, vals

    def _pin_mask(self, constraints: Any) -> np.ndarray:
        """The pinned coordinates (N, 3) under ``constraints``, cached read-only: keyed on the sites,
        stencil and symmetry group (``structure_key``), the clamp rule, the symmetry, the pair hold,
        the held sites and whether X is fixed: everything the mask depends on."""
        sites = tuple(sorted(c.sites[0] for c in getattr(constraints, "contacts", ()) if c.kind == "site"))
        key = (
            self.structure_key(),
            self.clamp_rule,
            constraints.symmetry,
            bool(constraints.hold),
            self._pair_glued(constraints),
            sites,
            constraints.fixed_X is not None,
        )
        mask = _PIN_MASKS.get(key)
        if mask is not None:
            return mask
        N = self.N
        mask = np.zeros((N, 3), bool)
        self._model_pin_mask(constraints, mask)
        pair = self.pair
        if constraints.hold and not self._pair_glued(constraints):  # the pair on the axis: x = 0 (and z = 0)
            mask[pair, 0] = True
            mask[pair, 2] = True
        if sites:
            _, group = self.symmetry_group(constraints.symmetry)
            images = np.unique([g[0][m] for g in group for m in sites])
            mask[images, 0] = True
            mask[images, 2] = True
        if constraints.fixed_X is not None:
            mask[pair] = True
        mask.flags.writeable = False
        if len(_PIN_MASKS) >= 64:
            _PIN_MASKS.pop(next(iter(_PIN_MASKS)))
        _PIN_MASKS[key] = mask
        return mask

    @abstractmethod
    def _model_pin_mask(self, constraints: Any, mask: np.ndarray) -> None:
        """Mark the model's own pinned coordinates (planar: every z; twist: the clamps of Eq. 7)."""

    @abstractmethod
    def _model_pin_values(self, constraints: Any, vals: np.ndarray) -> None:
        """Write the values of the model's own pins (and check the constraints it needs)."""

    def _pair_glued(self, constraints: Any) -> bool:
        """The pair hold glues the pair (shared coordinates) rather than pinning it at x = 0: when
        no mirror maps one forced particle onto the other (symmetry "half" or "none")."""
        return False

    def bond_length(self) -> float:
        """The bond length 2 R sin(pi/N) of the circle of Eq. (3)."""
        return 2.0 * self.length_scale * math.sin(math.pi / self.N)

    # --- the force field ----------------------------------------------------------------
    TWISTED_PRESSURE: ClassVar[bool] = False  # e = e_t of Eq. (8) (True) or e_z of Eq. (1) (False)

    def _kernel_args(self, rows: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        m = np.arange(self.N) if rows is None else np.asarray(rows, dtype=np.int64)
        sign = kernels_sign(self.N) if self.TWISTED_PRESSURE else _NO_SIGN
        return m, sign

    def forces(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """dr_i/dt, Eqs. (1), (4), (6), (8), at every particle (or at particles ``rows``).

        K (r_{i+1} - 2 r_i + r_{i-1}) + P u_i x e_i - K'' (x_i, 0, z_i) -/+ F e_x (i = 1, N/2+1)
        (``kernels.chain_forces``).  Clamps and contact holds are constraints on the unknowns, not forces.
        """
        m, sign = self._kernel_args(rows)
        f = kernels.chain_forces(
            np.ascontiguousarray(r, dtype=float),
            m,
            float(self.K),
            float(self.P),
            self.K2,
            float(self.F),
            self.TWISTED_PRESSURE,
            sign,
        )
        if self.kappa:
            f += bending.bending_forces(r, self.kappa, self.bond_ref, m)
        return f

    def jacobian_blocks(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The analytic Jacobian of ``forces``: blocks B (3, n, 3, 3) for the stencil m, m+1, m-1.

        With u = d/|d| and g = u x e: dg/dd = -[e]_x (I - u u^T) / |d| = -([e]_x - (e x u) u^T) / |d|,
        and where e depends on r_m (twist), dg/dr_m = [u]_x de/dr_m (``kernels.chain_blocks``).
        """
        m, sign = self._kernel_args(rows)
        B = kernels.chain_blocks(
            np.ascontiguousarray(r, dtype=float), m, float(self.K), float(self.P), self.K2, self.TWISTED_PRESSURE, sign
        )
        if self.kappa:  # slots m, m+1, m-1 as above, then m+2, m-2
            B = np.concatenate([B, np.zeros((2,) + B.shape[1:])]) + bending.bending_blocks(
                r, self.kappa, self.bond_ref, m
            )
        return B

    def _compiled(self) -> bool:
        """The compiled kernels are this model's forces and Jacobian: no bending, no subclass's own."""
        cls = type(self)
        own = _OWN_KERNELS.get(cls)
        if own is None:
            own = _OWN_KERNELS[cls] = all(
                getattr(cls, name) is getattr(RingChain, name) for name in ("forces", "jacobian_blocks", "neighbours")
            )
        return own and not self.kappa

    def free_motion_into(self, dofs: Any, y: np.ndarray, out: np.ndarray) -> None:
        """S f(A y + b) in one compiled pass (``kernels.chain_free_motion_into``: the gather of r on the
        stencil, ``forces``, the reduction), where no glued pair needs the mean of two forces."""
        if not self._compiled() or dofs.share_k.size:
            super().free_motion_into(dofs, y, out)
            return
        buf, at, index, gsign, fixed = dofs.state_args(y)
        m, sign = self._kernel_args(dofs.particles)
        kernels.chain_free_motion_into(
            np.asarray(y, float),
            at,
            index,
            gsign,
            fixed,
            buf,
            m,
            float(self.K),
            float(self.P),
            self.K2,
            float(self.F),
            self.TWISTED_PRESSURE,
            sign,
            dofs.local,
            out,
        )

    def jacobian_into(self, r: np.ndarray, dofs: Any, out: np.ndarray, dest: np.ndarray) -> None:
        """``jacobian_blocks`` at ``dofs.particles`` scattered straight into S J A's storage (``Model``),
        in one compiled pass without the blocks array (``kernels.chain_jacobian_into``)."""
        if not self._compiled():  # bending (slots m +/- 2) or a subclass's own Jacobian: blocks + scatter
            super().jacobian_into(r, dofs, out, dest)
            return
        st = dofs._st
        m, sign = self._kernel_args(dofs.particles)
        kernels.chain_jacobian_into(
            np.ascontiguousarray(r, dtype=float),
            m,
            float(self.K),
            float(self.P),
            self.K2,
            self.TWISTED_PRESSURE,
            sign,
            st["jac_ptr"],
            st["jac_loc"],
            st["jac_w"],
            dofs.targets(dest),
            out,
        )

    def dG_dp(self, name: str, r: np.ndarray) -> np.ndarray | None:
        """d f / d F exactly (-e_x on i = 1, +e_x on i = N/2 + 1, Eq. 4); None for the others."""
        if name != "F":
            return None
        d = np.zeros((self.N, 3))
        d[0, 0], d[self.N // 2, 0] = -1.0, 1.0
        return d

    UNITS: ClassVar[dict[str, str]] = {
        "F": "force",
        "phi0": "rad",
        "P": "force",
        "K_prime": "force/length",
        "K": "force/length",
        "N": "1",
        "kappa": "force length^2",
    }

    def parameter_scale(self, name: str) -> float:
        """The natural unit of a parameter: F in the force scale, phi0 in rad, P in itself, K' in K."""
        return {
            "F": self.force_scale,
            "phi0": 1.0,
            "P": max(self.P, 1e-12),
            "K_prime": self.K,
            "K": self.K,
            "N": float(self.N),
            "kappa": self.bending_scale,
        }[name]

    @property
    def bending_scale(self) -> float:
        """T R0^2 with T = K a0 the tension of the circle of Eq. (3): kappa / (T R0^2) = (bending length / R0)^2."""
        return self.K * self.bond_ref * (self.bond_ref / (2.0 * math.sin(math.pi / self.N))) ** 2

    def parameter_range(self, name: str) -> tuple[float, float]:
        """The default range of a study: F in [0, 4 force scale], phi0 in [-pi, pi], P and K' up to 10x."""
        if name == "F":
            return 0.0, 4.0 * self.force_scale
        if name == "phi0":
            return -math.pi, math.pi
        if name == "P":
            return 0.0, 10.0 * self.P
        if name == "K_prime":
            return 0.0, 10.0 * max(self.K_prime, self.K)
        if name == "kappa":
            return 0.0, 0.1 * self.bending_scale
        raise ParameterError(f"no default range for parameter {name!r}")

    def parameter_unit(self, name: str) -> str:
        return self.UNITS.get(name, "1")

    # --- states and observables ---------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """The circle of Eq. (3)."""
        return geometry.circle(self.N, self.circle_radius)

    def reference_model(self) -> Model:
        """The planar, unforced chain whose steady state (the spheroid) every experiment starts from."""
        from .planar import PlanarChain

        return PlanarChain(
            N=self.N, K=self.K, P=self.P, K_prime=self.K_prime, clamp_rule=self.clamp_rule, kappa=self.kappa
        )

    def neck_radius(self, r: np.ndarray) -> float:
        """X = sqrt(x_1^2 + z_1^2), the distance of particle i = 1 from the y axis."""
        return geometry.neck_radius(r)

    def half_distance(self, r: np.ndarray) -> float:
        """r = |r_1 - r_{N/2+1}| / 2, half the distance of the forced pair (Fig. 2b)."""
        return geometry.half_distance(r)

    def pair_force(self, r: np.ndarray) -> float:
        """f_x on particle i = 1 (Eq. 4): v = dx_1/dt of Figs. 3, 6b; the release force when held."""
        return float(self.forces(r, np.array([0]))[0, 0])

    def neck_positions(self, r: np.ndarray, constraints: Any) -> list[float]:
        """y of every hold in ``constraints`` (the pair: y_1; a site: its y; a bond: y at its contact point)."""
        out = [float(r[0, 1])] if constraints.hold else []
        for c in getattr(constraints, "contacts", ()):
            if c.kind == "site":
                out.append(float(r[c.sites[0], 1]))
            else:
                a, b = c.sites
                pa, d = r[a, [0, 2]], r[b, [0, 2]] - r[a, [0, 2]]
                s = float(np.clip(-(pa @ d) / max(float(d @ d), 1e-300), 0.0, 1.0))
                out.append(float((1.0 - s) * r[a, 1] + s * r[b, 1]))
        return sorted(out, reverse=True)

    def contact_gap(self, r: np.ndarray) -> float:
        """(x_1 - x_{N/2+1}) / 2: the hold starts when it falls to 0 (x_1 = X in symmetric states)."""
        return 0.5 * float(r[0, 0] - r[self.N // 2, 0])

    def release_force(self, r: np.ndarray) -> float:
        """(f_x(1) - f_x(N/2+1)) / 2: the net outward force on the held pair; the hold ends above 0."""
        f = self.forces(r, np.array(self.pair))
        return 0.5 * float(f[0, 0] - f[1, 0])

    def closed_forms(self, parameter: str, held: np.ndarray | None = None) -> dict[str, float]:
        """Closed-form critical values of ``parameter`` (``theory``), to check the numerics against.

        F (K'' = 0): the release P (cot(2 pi/N) + 1), Eq. (5) on the lattice and its continuum
        form N P / (2 pi).  phi0: the release angle of the rigidly twisted held state, from
        the untwisted held state ``held`` (its particle i = 2).
        """
        if parameter == "F":
            out = {"theory_NP_2pi": theory.remerging_force_continuum(self.N, self.P)}
            if self.K2 == 0.0 and self.kappa == 0.0:
                out.update(
                    release_theory=theory.release_force_estimate(self.N, self.P),
                    remerging_eq5=theory.remerging_force_eq5(self.N, self.P),
                    remerging_continuum=theory.remerging_force_continuum(self.N, self.P),
                )
            return out
        if parameter == "phi0" and held is not None:
            x2, y2 = float(held[1, 0]), float(held[1, 1])
            return {"release_theory": theory.twist_release_angle(self.K, self.P, x2, y2)}
        return {}

    def circle_modes(self, r: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J(q) (len(q), 2, 2) at the circle r (``modes.fourier_blocks``, local frames e_r, e_theta)."""
        from .modes import fourier_blocks

        return fourier_blocks(self.neighbours(), self.jacobian_blocks(r), self.N, q)

    def circle_mode_theory(self, q: np.ndarray, kappa: float) -> dict[str, np.ndarray]:
        """The exact 2 x 2 mode matrix (``bending.ring_mode_matrix``) with continuum modulus ``kappa`` at the
        circle's bond a: static stiffness -(J_AA - J_AB J_BA / J_BB); continuum K a^2 (q^2 - 1) / R^2 +
        kappa a (q^2 - 1)(q^2 - 3) / R^4 per particle: the N -> infinity limit of the exact matrix (measured to
        0.1 % at N = 4000; the bilayer has q^2 (q^2 - 1) instead: here the bending also pulls the circle in,
        which the fixed-a0 energy does and the bilayer's leaflets do not, a tension-like -3 kappa / R^2)."""
        q = np.asarray(q, float)
        R = self.circle_radius
        a = 2.0 * R * math.sin(math.pi / self.N)

        def static(J: np.ndarray) -> np.ndarray:
            return -(J[..., 0, 0] - J[..., 0, 1] * J[..., 1, 0] / J[..., 1, 1])

        J0 = bending.ring_mode_matrix(self.N, self.K, q)
        return {
            "static": static(bending.ring_mode_matrix(self.N, self.K, q, kappa, a)),
            "static_tension": static(J0),
            "static_continuum": self.K * a * a * (q * q - 1) / R**2 + kappa * a * (q * q - 1) * (q * q - 3) / R**4,
            "rate_tension": np.linalg.eigvals(J0).real.max(axis=-1),
        }

    def profile_2d(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The closed curve drawn for a state: (x_i, y_i) (planar) or (+/- r_i, y_i) (twist)."""
        return r[:, 0].copy(), r[:, 1].copy()

    profile_xlabel = "$x_i$"

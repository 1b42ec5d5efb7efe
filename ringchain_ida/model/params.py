"""Parameters of the ring-chain model, named as in the paper.

Index convention: the paper numbers particles i = 1..N; this package stores them
0-based, m = i - 1, so particle i = 1 is row 0 and the forced partner i = N/2 + 1
is row N/2.  Particle m sits at angle theta_m = 2 pi m / N on the initial circle
(counter-clockwise), so i = 1 is at theta = 0 and i = N/4 + 1 at the top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace


class ParameterError(ValueError):
    """An impossible model parameter (named in the message)."""


@dataclass(frozen=True)
class RingChain:
    """The ring chain of Eqs. (1), (4), (6) and (8).

    N        number of particles (even; divisible by 4 for the symmetric default)
    K        spring constant of the chain, Eq. (1)
    P        strength of the pressure-like force, Eq. (1)
    K_prime  spring constant K' of the virtual circular chain; the squeeze is
             K2 = K'' = 4 K' sin^2(pi/N) (N' = N as in the paper), Eq. (6)
    F        ring-constriction force on i = 1 and i = N/2 + 1, Eq. (4)
    phi0     twist angle of the clamped end regions, Eq. (7)
    twist    False: the planar problem, z = 0, pressure along e_z (Eqs. 1-6);
             True: the 3D twist problem with the pressure along e_t (Eq. 8)
    clamp_rule  how Eq. (7)'s index bounds are read: "symmetric" or "integer"
             (see ``geometry.clamp_mask``)
    """

    N: int
    K: float = 64.0
    P: float = 0.01
    K_prime: float = 0.0
    F: float = 0.0
    phi0: float = 0.0
    twist: bool = False
    clamp_rule: str = "symmetric"

    def __post_init__(self) -> None:
        if not isinstance(self.N, int) or isinstance(self.N, bool):
            raise ParameterError(f"N must be an integer, got {self.N!r}")
        if self.N < 16:
            raise ParameterError(f"N must be at least 16, got {self.N}")
        if self.N % 2:
            raise ParameterError(f"N must be even (forced pair i=1, N/2+1), got {self.N}")
        for name in ("K", "P", "K_prime", "F", "phi0"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ParameterError(f"{name} must be finite, got {v!r}")
        if self.K <= 0:
            raise ParameterError(f"K must be positive, got {self.K}")
        if self.P < 0:
            raise ParameterError(f"P must be non-negative, got {self.P}")
        if self.K_prime < 0:
            raise ParameterError(f"K_prime must be non-negative, got {self.K_prime}")
        if self.F < 0:
            raise ParameterError(f"F must be non-negative, got {self.F}")
        if self.clamp_rule not in ("symmetric", "integer"):
            raise ParameterError(f"clamp_rule must be 'symmetric' or 'integer', got {self.clamp_rule!r}")

    @property
    def K2(self) -> float:
        """K'' = 4 K' sin^2(pi/N), the squeeze constant of Eq. (6)."""
        return 4.0 * self.K_prime * math.sin(math.pi / self.N) ** 2

    @property
    def circle_radius(self) -> float:
        """R = P / (4 K sin^2(pi/N)), Eq. (3) (exact on the lattice, K'' = 0)."""
        return self.P / (4.0 * self.K * math.sin(math.pi / self.N) ** 2)

    @property
    def force_scale(self) -> float:
        """Spring tension K 2 pi R / N of the circle: the scale of every force term."""
        R = self.circle_radius if self.P > 0 else 1.0
        return self.K * 2.0 * math.pi * R / self.N

    def with_(self, **changes: float) -> RingChain:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)

"""Geometry of a single ring: circle, clamp regions, R, r, X, area, profile."""

from __future__ import annotations

import numpy as np

from . import kernels


def circle(N: int, R: float) -> np.ndarray:
    """N particles on a circle of radius R in z = 0, particle m at theta = 2 pi m / N."""
    th = 2.0 * np.pi * np.arange(N) / N
    return np.stack([R * np.cos(th), R * np.sin(th), np.zeros(N)], axis=1)


CLAMP_RULES = ("symmetric", "integer")


def clamp_mask(N: int, rule: str = "symmetric") -> np.ndarray:
    """Particles clamped by Eq. (7).

    ``symmetric`` (default): 3N/16 < i-1 < 5N/16 and 11N/16 < i-1 < 13N/16.  The paper
    writes the bounds on i; we put them on m = i - 1 (the angle 2 pi m / N), which
    centres the regions on the top and bottom particles i = N/4 + 1 and 3N/4 + 1 and
    keeps both mirror symmetries exact (125 particles each at N = 1000).
    ``integer``: the paper's bounds on i in integer arithmetic, 3N/16 -> floor(3N/16):
    at N = 1000, i = 188..311 and 688..811 (124 each, one off the symmetry axis), the
    reading of Eq. (7) that a C or Fortran code with integer division gives.  It breaks
    the mirror symmetry, so it needs the full-ring unknowns.
    """
    if rule == "symmetric":
        m16 = 16 * np.arange(N)
        return ((m16 > 3 * N) & (m16 < 5 * N)) | ((m16 > 11 * N) & (m16 < 13 * N))
    if rule == "integer":
        i = np.arange(N) + 1
        return ((i > 3 * N // 16) & (i < 5 * N // 16)) | ((i > 11 * N // 16) & (i < 13 * N // 16))
    raise ValueError(f"clamp rule must be one of {CLAMP_RULES}, got {rule!r}")


def clamp_rows(r0: np.ndarray, sites: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What Eq. (7) needs of the reference r0 at the clamped ``sites``: (sites, x0, y0, +/- x0), + at the top."""
    m = np.ascontiguousarray(sites, dtype=np.int64)
    r = np.asarray(r0, float)
    x0 = np.ascontiguousarray(r[m, 0])
    return m, x0, np.ascontiguousarray(r[m, 1]), np.where(m < r.shape[0] // 2, 1.0, -1.0) * x0


def clamp_into(out: np.ndarray, rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], phi0: float) -> None:
    """Eq. (7) written into the rows of out (N, 3) (``clamp_rows``): x = x0 cos(phi0), y = y0, z = +/- x0 sin(phi0)."""
    kernels.clamp_into(out, *rows, float(np.cos(phi0)), float(np.sin(phi0)))


def clamp_positions(r0: np.ndarray, phi0: float, sites: np.ndarray | None = None) -> np.ndarray:
    """Eq. (7): x = x0 cos(phi0), z = +/- x0 sin(phi0), y = y0 (+ at the top, - at the bottom).

    ``sites``: only those rows of r0 (the clamped ones), in their order; all if None.
    """
    r = np.array(r0, float)
    m = np.arange(r.shape[0]) if sites is None else np.asarray(sites)
    clamp_into(r, clamp_rows(r, m), phi0)
    return r if sites is None else r[m]


def neck_radius(r: np.ndarray) -> float:
    """X = sqrt(x_1^2 + z_1^2), the distance of particle i = 1 from the y axis."""
    return float(np.hypot(r[0, 0], r[0, 2]))


def half_distance(r: np.ndarray) -> float:
    """r = |r_1 - r_{N/2+1}| / 2, half the distance of the forced pair (Fig. 2b)."""
    N = r.shape[0]
    return float(0.5 * np.linalg.norm(r[0] - r[N // 2]))


def mean_radius(r: np.ndarray) -> float:
    """Mean distance of the particles from their centroid (R of Fig. 1b)."""
    c = r.mean(axis=0)
    return float(np.linalg.norm(r - c, axis=1).mean())


def enclosed_area(r: np.ndarray) -> float:
    """V of Eq. (2): the shoelace area of the (x, y) polygon."""
    x, y = r[:, 0], r[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def profile_area(r: np.ndarray) -> float:
    """Area enclosed by the profile (s_i r_i, y_i), s_i = +1 on the right half, -1 on the left.

    In the z = 0 plane it is ``enclosed_area``; for twisted states it is the area of the
    meridian section of the surface of revolution that the profile describes.
    """
    N = r.shape[0]
    m = np.arange(N)
    s = np.where((4 * m < N) | (4 * m >= 3 * N), 1.0, -1.0)
    rho = np.hypot(r[:, 0], r[:, 2]) * s
    y = r[:, 1]
    return float(0.5 * np.sum(rho * np.roll(y, -1) - np.roll(rho, -1) * y))


def profile(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The profile (r_i, y_i) with r_i = sqrt(x_i^2 + z_i^2) (Figs. 5, 7)."""
    return np.hypot(r[:, 0], r[:, 2]), r[:, 1].copy()

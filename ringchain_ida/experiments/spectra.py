"""The shape modes of the circle: relaxation rates and quasi-static stiffness against bending theory.

``mode_spectrum`` splits the Jacobian at the model's F = 0 circle by angular mode number q
(``Model.circle_modes``) and measures, for q = q_min..q_max,

* the slowest in-plane relaxation rate of mode q (the eigenvalue of J(q) nearest 0), and
* the quasi-static stiffness: the force per particle that holds the mean radial mode with every
  other motion relaxed (``modes.static_mode_stiffness``: tangential, and for a bilayer also the
  thickness and the slip of the leaflets),

and compares both with the model's theory (``Model.circle_mode_theory``: the lattice formula, the
same without bending, the continuum ring with tension and bending).  The bending modulus is fitted
to the static stiffness on q = fit_q_min..fit_q_max (least squares in the relative error of the
bending part, static - static without bending) and reported against ``Model.bending_modulus``.

Why the static stiffness and not the rates: in the bilayer the zero-rest-length leaflets are
isotropic, so the bending-plus-slip mode relaxes at the bare rate (docs/bilayer.md section 3); the
single chain's bending term shows in both.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ..model.base import Model, ParameterError
from ..model.modes import static_mode_stiffness
from .base import ExperimentResult, Table


def _circle(model: Model) -> tuple[Model, np.ndarray]:
    """The model's reference (F = 0) state, which must be an exact circle (an equilibrium) for the modes."""
    m = model.reference_model()
    r = m.initial_state()
    res = float(np.abs(m.forces(r)).max()) / m.force_scale
    if res > 1e-8:
        raise ParameterError(
            f"the shape modes need the circle as the F = 0 equilibrium (K_prime = 0); "
            f"the initial state's residual is {res:.2e} x force scale"
        )
    return m, r


def mode_spectrum(
    model: Model, q_min: int = 2, q_max: int = 20, fit_q_min: int = 8, fit_q_max: int | None = None
) -> ExperimentResult:
    """Rates and static stiffness of the circle's modes q_min..q_max; kappa fitted on fit_q_min..fit_q_max."""
    m, r = _circle(model)
    q = np.arange(q_min, q_max + 1, dtype=float)
    Jq = m.circle_modes(r, q)
    kappa_th = m.bending_modulus
    if Jq is None or kappa_th is None:
        raise ParameterError(f"model kind {m.kind!r} has no shape-mode theory (circle_modes, bending_modulus)")
    static = static_mode_stiffness(Jq)
    rates = np.linalg.eigvals(Jq).real.max(axis=-1)  # the slowest mode (eigenvalues < 0)
    th = m.circle_mode_theory(q, kappa_th)
    fit_q_max = q_max if fit_q_max is None else fit_q_max
    sel = (q >= fit_q_min) & (q <= fit_q_max)
    bend = static - th["static_tension"]

    def resid(k: np.ndarray) -> np.ndarray:
        return (m.circle_mode_theory(q[sel], float(k[0]))["static"] - static[sel]) / bend[sel]

    kappa_fit = float(least_squares(resid, [kappa_th], x_scale=[kappa_th], xtol=1e-14, ftol=1e-14).x[0])
    fit = m.circle_mode_theory(q, kappa_fit)
    t = Table(
        "mode_spectrum",
        [
            "q",
            "static",
            "static_tension",
            "static_theory",
            "static_fit",
            "static_continuum",
            "bending_measured",
            "bending_theory",
            "rate_slowest",
            "rate_tension",
        ],
        ["1", *["force/length"] * 7, "1/time", "1/time"],
    )
    t.extend(
        np.column_stack(
            [
                q,
                static,
                th["static_tension"],
                th["static"],
                fit["static"],
                th["static_continuum"],
                bend,
                th["static"] - th["static_tension"],
                -rates,
                -th["rate_tension"],
            ]
        )
    )
    rate_shift = np.abs(rates / th["rate_tension"] - 1.0)
    static_shift = np.abs(static / th["static_tension"] - 1.0)
    out = ExperimentResult()
    out.results = {
        "kappa_eff_fit": kappa_fit,
        "kappa_eff_theory": float(kappa_th),
        "kappa_eff_relative_error": kappa_fit / kappa_th - 1.0,
        "fit_q": [int(fit_q_min), int(fit_q_max)],
        "theory_misfit": float(np.max(np.abs(th["static"][sel] / static[sel] - 1.0))),
        "continuum_misfit": float(np.max(np.abs(th["static_continuum"][sel] / static[sel] - 1.0))),
        "static_bending_share": float(np.max(static_shift[sel])),
        "rate_bending_share": float(np.max(rate_shift[sel])),
        "rate_shift_at_q_max": float(rate_shift[-1]),
        "static_shift_at_q_max": float(static_shift[-1]),
    }
    out.tables.append(t)
    return out

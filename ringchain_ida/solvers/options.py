"""One frozen object with every solver setting, built once from the config and passed whole."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

LINSOLVERS = ("auto", "sparse", "band")


@dataclass(frozen=True)
class SolverOptions:
    """Settings of every stage (relaxation, Newton, stability, continuation).

    relax_tol     CVODE hands over to Newton at max|dy/dt| <= relax_tol x force scale
    polish        polish every relaxed state with Newton (KINSOL)
    tol           Newton (KINSOL) and the continuation corrector stop at max|G| <= tol x force scale
    rtol          CVODE relative tolerance (atol = rtol x length scale)
    linsolver     CVODE's linear solver: 'sparse' (analytic Jacobian, SuperLU_MT), 'band' (SUNDIALS band LU,
                  difference-quotient Jacobian), 'auto': sparse up to 20 000 unknowns, band above
    t_max         the relaxation gives up at this time (in 1 / rate units of the model)
    max_switches  contact/release switches allowed in one steady-state solve
    verify        keep a Newton result only if it is linearly stable in its unknowns
    symmetry      the unknowns: 'quarter' (mirror-symmetric states), 'half' or 'none' (full space)
    """

    relax_tol: float = 1e-4
    polish: bool = True
    tol: float = 1e-10
    rtol: float = 1e-8
    linsolver: str = "auto"
    t_max: float = 1e9
    max_switches: int = 20
    verify: bool = True
    symmetry: str = "quarter"

    def __post_init__(self) -> None:
        if self.linsolver not in LINSOLVERS:
            raise ValueError(f"linsolver must be one of {LINSOLVERS}, got {self.linsolver!r}")

    def with_(self, **changes: Any) -> SolverOptions:
        return replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

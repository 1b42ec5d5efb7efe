"""The config schema: every key, its type, unit and default (pydantic, extra keys forbidden).

A config file is one experiment: ``model`` (the paper's parameters), ``solver``,
a list of ``panels`` (each a kind of computation, the panels of one figure), the
paper's values in ``expect``, and ``output`` options.  Field descriptions double as
the reference documentation of the config format.

Every number must be finite and at most :data:`MAX_ABS` in size (a larger one can only be a
typo); the physical signs hold wherever a model value appears (in ``model``, a panel's
``model``, and the values a panel sweeps or scans): K > 0, P > 0, K' >= 0, F >= 0,
|phi0| <= 4 pi.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

MAX_POINTS = 100_000
MAX_ABS = 1e9
"""The largest magnitude of any number in a config: the model's values are O(1e-4 .. 1e5)."""
MAX_N = 100_000_000
"""More particles than a machine holds (about 1.5 kB each, see ``runner/cost.py``)."""
MAX_PHI0 = 4 * math.pi
"""phi0 is in radians: beyond two turns of each end only a typo (degrees?) gets."""
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _real(v: float) -> float:
    if not math.isfinite(v):
        raise ValueError(f"must be a finite number, got {v}")
    if abs(v) > MAX_ABS:
        raise ValueError(f"{v:g} is beyond {MAX_ABS:g} in size, the bound of every number in a config (a typo?)")
    return v


Real = Annotated[float, AfterValidator(_real)]
"""A finite float of magnitude at most MAX_ABS."""


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


class ModelSection(Strict):
    """The ring chain's parameters, named as in the paper (Eqs. 1-8)."""

    N: int = Field(
        1000,
        description="number of particles (>= 16, divisible by 4 for the symmetric states, "
        f"at most {MAX_N:.0e}; the run states its time and memory for a large N)",
    )
    K: Real = Field(64.0, gt=0, description="spring constant K of Eq. (1)")
    P: Real = Field(
        0.01,
        gt=0,
        description="pressure-like force P of Eq. (1); P > 0: the circle radius "
        "R = P / (4 K sin^2(pi/N)) is the model's length scale",
    )
    K_prime: Real = Field(0.0, ge=0, description="K' of the virtual chain; K'' = 4 K' sin^2(pi/N), Eq. (6)")
    F: Real = Field(0.0, ge=0, description="ring-constriction force F on i = 1, N/2+1, Eq. (4)")
    phi0: Real = Field(0.0, description="twist angle phi0 of the clamped end regions, Eq. (7) [rad]")
    twist: bool = Field(False, description="the 3D twist problem of Eq. (8) instead of the planar Eq. (6)")
    clamp_rule: Literal["symmetric", "integer"] = Field(
        "symmetric",
        description="Eq. (7)'s clamp bounds: on i-1, centred (symmetric); or on i in integer "
        "arithmetic (integer: off-centre by one particle, needs solver.symmetry: none)",
    )

    @field_validator("N")
    @classmethod
    def _n(cls, v: int) -> int:
        if v < 16:
            raise ValueError(f"N must be at least 16, got {v}")
        if v % 4:
            raise ValueError(f"N must be divisible by 4 (forced pair i=1, N/2+1 and the mirror symmetry), got {v}")
        if v > MAX_N:
            raise ValueError(f"N = {v} is more than {MAX_N:.0e} particles (~1.5 kB each): a typo?")
        return v

    @field_validator("P", mode="before")
    @classmethod
    def _p(cls, v: Any) -> Any:
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v <= 0:
            raise ValueError(
                f"P must be positive, got {v}: the circle radius R = P / (4 K sin^2(pi/N)) is the "
                "model's length scale; at P <= 0 the chain shrinks to a point (no finite steady state)"
            )
        return v

    @field_validator("phi0", mode="before")
    @classmethod
    def _phi0(cls, v: Any) -> Any:
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and abs(v) > MAX_PHI0:
            raise ValueError(
                f"|phi0| = {abs(v):g} is more than 4 pi = {MAX_PHI0:.4f} (two turns of each end): "
                "phi0 is in radians (degrees?)"
            )
        return v


def value_problem(parameter: str, v: float) -> str | None:
    """Why ``parameter = v`` is not a valid model value (its ``model`` field's rule), or None."""
    try:
        ModelSection(**{parameter: v})
    except ValidationError as e:
        msg = str(e.errors()[0]["msg"])
        return msg.removeprefix("Value error, ")
    return None


def _check_values(parameter: str | None, named: dict[str, float | None]) -> None:
    """Each value must be a valid ``parameter`` (F >= 0, P > 0, ...): ValueError naming the first bad one."""
    if parameter is None or parameter not in ModelSection.model_fields:
        return
    for what, v in named.items():
        problem = None if v is None else value_problem(parameter, v)
        if problem:
            raise ValueError(f"{what} = {v:g} is not a valid {parameter}: {problem}")


def _listed(name: str, values: list[float]) -> dict[str, float | None]:
    return {f"{name}[{i}]": v for i, v in enumerate(values)}


class SolverSection(Strict):
    """How steady states are computed (CVODE relaxation, then KINSOL Newton)."""

    verify: bool = Field(True, description="accept Newton's result only if it is linearly stable")

    symmetry: Literal["quarter", "half", "none"] = Field(
        "quarter", description="unknowns: the mirror-symmetric quarter (default), half, or the full ring"
    )
    relax_tol: Real = Field(
        1e-4,
        gt=0,
        lt=1,
        description="CVODE hands over to Newton at max|dr/dt| <= "
        "relax_tol x force scale (tightened 100x while Newton's result is unstable)",
    )
    tol: Real = Field(1e-10, gt=0, lt=1, description="KINSOL polishes to max|dr/dt| <= tol x force scale")
    rtol: Real = Field(1e-8, gt=0, lt=1e-2, description="CVODE relative tolerance")
    linsolver: Literal["sparse", "band"] = Field(
        "sparse", description="CVODE linear solver: sparse with the analytic Jacobian, or band by difference quotients"
    )


Overrides = dict[str, Real]


def _check_overrides(v: dict[str, Any]) -> dict[str, Any]:
    allowed = set(ModelSection.model_fields)
    for k in v:
        if k not in allowed:
            raise ValueError(f"unknown model parameter {k!r} (allowed: {', '.join(sorted(allowed))})")
    ModelSection(**v)  # types and ranges
    return v


class PanelBase(Strict):
    id: str = Field(..., description="panel name, used in file names and plot titles")
    key: str | None = Field(None, description="nest this panel's results under this key")
    model: dict[str, Any] = Field(default_factory=dict, description="model parameters that differ in this panel")

    @field_validator("model")
    @classmethod
    def _model(cls, v: dict[str, Any]) -> dict[str, Any]:
        return _check_overrides(v)

    @field_validator("id")
    @classmethod
    def _id(cls, v: str) -> str:
        if not _NAME.match(v):
            raise ValueError(f"must be a plain name (letters, digits, _ . -), got {v!r}")
        return v


class RadiusPanel(PanelBase):
    """Fig. 1: circle radius R versus P against Eq. (3)."""

    kind: Literal["radius_vs_P"]
    P: list[Real] = Field(..., min_length=1, description="pressures P to relax the circle at")

    @field_validator("P")
    @classmethod
    def _p(cls, v: list[float]) -> list[float]:
        _check_values("P", _listed("P", v))
        return v


class ProfilesPanel(PanelBase):
    """Steady profiles at a few values of one parameter (each continued from the last)."""

    kind: Literal["profiles"]
    parameter: Literal["F", "phi0", "P", "K_prime"]
    values: list[Real] = Field(..., min_length=1)

    @field_validator("values")
    @classmethod
    def _values(cls, v: list[float], info: ValidationInfo) -> list[float]:
        _check_values(info.data.get("parameter"), _listed("values", v))
        return v


def _n_points(start: float, stop: float, step: float, what: str) -> int:
    if step == 0:
        raise ValueError(f"{what}: step must not be 0")
    n = (stop - start) / step
    if n < 0:
        raise ValueError(f"{what}: step {step} has the wrong sign for {start} -> {stop}")
    if n > MAX_POINTS:
        raise ValueError(f"{what}: {n:.0f} points, more than {MAX_POINTS}")
    return int(math.floor(n + 1e-9)) + 1


class SweepPanel(PanelBase):
    """Quasi-static sweep: start -> stop in steps (signed), optionally back to ``back_to``.

    At each step the previous state relaxes by the dynamics (CVODE, with contact and
    release events) and is then polished (KINSOL).
    """

    kind: Literal["sweep"]
    parameter: Literal["F", "phi0"]
    start: Real
    stop: Real
    step: Real = Field(..., description="signed step; its sign must lead from start to stop")
    back_to: Real | None = Field(None, description="if set, sweep back from stop to here (a hysteresis loop)")
    stability: bool = Field(False, description="label each point by the leading eigenvalues (symmetric and full space)")

    @model_validator(mode="after")
    def _steps(self) -> SweepPanel:
        _check_values(self.parameter, {"start": self.start, "stop": self.stop, "back_to": self.back_to})
        _n_points(self.start, self.stop, self.step, "sweep")
        if self.back_to is not None:
            _n_points(self.stop, self.back_to, -self.step, "sweep back")
        return self


class FixedXPanel(PanelBase):
    """The fixed-X condition (Figs. 3, 6b): v(X) curves, the stationary branches, the fold."""

    kind: Literal["fixed_x"]
    parameter: Literal["F", "phi0"]
    curves: list[Real] = Field(default_factory=list, description="parameter values of the v(X) curves")
    X_min: Real | None = Field(None, gt=0, description="smallest X of the scans (default 0.005 X0 of the start state)")
    X_max: Real | None = Field(None, gt=0, description="largest X of the scans (default 0.98 X0 of the start state)")
    X_points: int = Field(41, ge=3, le=2000)
    p_max: Real | None = Field(
        None,
        gt=0,
        description="largest parameter value searched for stationary states "
        "(default: pi for phi0, 4 x force scale for F)",
    )
    fold: bool = Field(True, description="locate the fold (maximum of the parameter along the branch) exactly")
    release: bool = Field(True, description="locate the exact release threshold of the held (split/necked) state")

    @model_validator(mode="after")
    def _range(self) -> FixedXPanel:
        _check_values(self.parameter, {**_listed("curves", self.curves), "p_max": self.p_max})
        if self.X_max is not None and self.X_min is not None and self.X_max <= self.X_min:
            raise ValueError(f"X_max ({self.X_max}) must exceed X_min ({self.X_min})")
        return self


class CriticalPanel(PanelBase):
    """Exact upper (fold) and lower (release) critical values versus a second parameter."""

    kind: Literal["critical_vs"]
    parameter: Literal["P", "K_prime", "N"]
    values: list[Real] = Field(..., min_length=1)
    driven: Literal["F", "phi0"] = Field("F", description="the parameter whose critical values are found")
    X_points: int = Field(40, ge=5, le=2000, description="points of each fixed-X branch scan")
    p_max: Real | None = Field(None, gt=0, description="largest value of the driven parameter searched")
    refine_closing: bool = Field(False, description="locate where the hysteresis closes by bisection in K'")

    @model_validator(mode="after")
    def _values(self) -> CriticalPanel:
        if self.parameter == "N":
            bad = [v for v in self.values if v != int(v) or v < 16 or int(v) % 4]
            if bad:
                raise ValueError(f"values: every N must be an integer >= 16 divisible by 4, got {bad[:5]}")
            if max(self.values) > MAX_N:
                raise ValueError(f"values: N = {max(self.values):.0f} is more than {MAX_N:.0e} particles: a typo?")
        else:
            _check_values(self.parameter, _listed("values", self.values))
        _check_values(self.driven, {"p_max": self.p_max})
        return self


class MoviePanel(PanelBase):
    """The dynamics of one jump: the steady state at ``from_value`` relaxing at ``to_value`` (a movie).

    The state at ``from_value`` is reached quasi-statically from 0 in steps of ``ramp_step``;
    then the parameter is set to ``to_value`` and the CVODE trajectory (contact and release
    followed) is recorded at ``frames`` output times, written as data (CSV, NPZ) and as a
    GIF (MP4 too if ffmpeg is installed) and a PNG strip of snapshots with 3D views.
    """

    kind: Literal["movie"]
    parameter: Literal["F", "phi0"]
    from_value: Real = Field(..., description="parameter value of the initial steady state")
    to_value: Real = Field(..., description="parameter value the state relaxes at")
    frames: int = Field(60, ge=2, le=2000, description="number of recorded frames (output times)")
    t_max: Real | None = Field(None, gt=0, description="stop at this time (default: when steady) [time]")
    spacing: Literal["linear", "geometric", "motion"] = Field(
        "linear",
        description="frame times: linear in t, geometric in t, or equal steps of the path length "
        "travelled by the membrane (motion)",
    )
    ramp_step: Real = Field(0.05, gt=0, description="step of the quasi-static ramp from 0 to from_value")
    snapshots: int = Field(6, ge=1, le=24, description="snapshots in the PNG strip")
    fps: int = Field(12, ge=1, le=60, description="frames per second of the animation")

    @model_validator(mode="after")
    def _values(self) -> MoviePanel:
        _check_values(self.parameter, {"from_value": self.from_value, "to_value": self.to_value})
        return self


class ContinuationPanel(PanelBase):
    """Pseudo-arclength continuation from the unforced / untwisted state (KINSOL on the bordered system)."""

    kind: Literal["continuation"]
    parameter: Literal["F", "phi0"]
    p_max: Real | None = Field(
        None, gt=0, description="end of the continuation range (default: pi for phi0, 4 x force scale for F)"
    )
    ds_max: Real = Field(0.05, gt=0, le=1, description="largest arclength step")
    full_space: bool = Field(False, description="also label each point in the full space (slower)")
    compare_at: list[Real] = Field(
        default_factory=list,
        description="parameter values at which X on the open branch is reported (cross-checks against sweeps)",
    )

    @model_validator(mode="after")
    def _values(self) -> ContinuationPanel:
        _check_values(self.parameter, {**_listed("compare_at", self.compare_at), "p_max": self.p_max})
        return self


Panel = Annotated[
    RadiusPanel | ProfilesPanel | SweepPanel | FixedXPanel | CriticalPanel | MoviePanel | ContinuationPanel,
    Field(discriminator="kind"),
]


class Expect(Strict):
    """One reproduction check: |measured - value| <= tol."""

    quantity: str = Field(..., description="dotted path into the summary's results")
    value: Real | str = Field(..., description="the reference value, or the dotted path of another result")
    tol: Real = Field(..., ge=0, description="allowed absolute difference (for 'equal')")
    relation: Literal["equal", "greater", "less"] = Field(
        "equal",
        description="equal: |measured - value| <= tol; greater: measured > value + tol; less: measured < value - tol",
    )
    source: str = Field(..., min_length=1, description="where the value comes from (paper sentence, figure, theory)")
    tol_reason: str = Field("", description="why this tolerance")
    deviation: str | None = Field(
        None, description="a known deviation from the paper: the reason; reported, not failed"
    )


class OutputSection(Strict):
    pdf: bool = Field(False, description="also write the figure as PDF")
    dpi: int = Field(120, ge=50, le=600)


class Config(Strict):
    name: str = Field(..., description="results folder name: results/<name>/")
    title: str = Field("", description="what this config reproduces")
    model: ModelSection = Field(default_factory=ModelSection)
    solver: SolverSection = Field(default_factory=SolverSection)
    panels: list[Panel] = Field(..., min_length=1)
    expect: list[Expect] = Field(default_factory=list)
    output: OutputSection = Field(default_factory=OutputSection)

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not _NAME.match(v) or ".." in v:
            raise ValueError(f"must be a plain folder name (no '/' or '..'), got {v!r}")
        return v

    @model_validator(mode="after")
    def _ids(self) -> Config:
        ids = [p.id for p in self.panels]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"panel ids must be unique, repeated: {', '.join(sorted(dup))}")
        return self

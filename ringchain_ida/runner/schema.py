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

import dataclasses
import math
import re
import typing
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    create_model,
    field_validator,
    model_validator,
)

from ..model import MODELS, Model, ParameterError, make_model

MAX_POINTS = 100_000
MAX_ABS = 1e9
"""The largest magnitude of any number in a config: the model's values are O(1e-4 .. 1e5)."""
MAX_N = 100_000_000
"""More particles than a machine holds (about 1.5 kB each, see ``runner/cost.py``)."""
MAX_PHI0 = 4 * math.pi
"""phi0 is in radians: beyond two turns of each end only a typo (degrees?) gets."""
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")

Units = Literal["natural", "absolute", "fold"]
UNITS_DOC = (
    "units of this panel's parameter values (null: the config's `units`). natural: F in the force scale "
    "K 2 pi R / N (~ N P / (2 pi), Eq. 5; the fold is ~1.06 of it at K' = 0), phi0 in rad, P in the model's P, "
    "K' in K, X (fixed_x X_min/X_max) in X0, the neck radius of the unforced state; N is a count in every unit. "
    "absolute: the model's own units. fold: values of F or phi0 as multiples of the exact fold of the panel's "
    "model (located by a fixed-X scan confirmed by continuation first; movie, profiles, sweep, continuation only)"
)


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
    """The model: ``kind`` selects the class (``model.MODELS``), the rest are its parameters (Eqs. 1-8).

    Generated from each model class's dataclass fields, so a new model needs no schema code;
    the values are validated by the model class itself (one place).  The key ``twist: true``
    of earlier configs still means ``kind: twist``.
    """

    kind: str = Field("planar", description="the model: " + ", ".join(sorted(MODELS)))

    def build(self) -> Model:
        """The model object of this section."""
        return make_model(self.kind, **self.model_dump(exclude={"kind"}))

    @model_validator(mode="after")
    def _valid(self) -> ModelSection:
        """The config's bounds (P > 0, N <= MAX_N, |phi0| <= 4 pi, every number finite and below MAX_ABS),
        then the model class's own checks."""
        values = self.model_dump(exclude={"kind"})
        P, N, phi0 = values.get("P"), values.get("N"), values.get("phi0")
        if P is not None and P <= 0:
            raise ValueError(
                f"P must be positive, got {P:g}: the circle radius R = P / (4 K sin^2(pi/N)) is the "
                "model's length scale; at P <= 0 the chain shrinks to a point (no finite steady state)"
            )
        if N is not None and N > MAX_N:
            raise ValueError(f"N = {N} is more than {MAX_N:.0e} particles (~1.5 kB each): a typo?")
        if phi0 is not None and abs(phi0) > MAX_PHI0:
            raise ValueError(
                f"phi0 = {phi0:g} is more than 4 pi = {MAX_PHI0:.4f} in size (two turns of each "
                "end): phi0 is in radians (degrees?)"
            )
        try:
            self.build()
        except ParameterError as exc:
            raise ValueError(str(exc)) from None
        return self


def _section(cls: type[Model]) -> type[ModelSection]:
    """The pydantic section of a model class: its dataclass fields with their defaults and FIELD_DOCS."""
    hints = typing.get_type_hints(cls)
    spec: dict[str, Any] = {"kind": (Literal[cls.kind], Field(cls.kind, description=f"the {cls.kind} model"))}
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not dataclasses.MISSING else 1000 if f.name == "N" else ...
        hint = Real if hints[f.name] is float else hints[f.name]  # every number finite and bounded
        spec[f.name] = (hint, Field(default, description=cls.FIELD_DOCS.get(f.name, "")))
    return create_model(f"{cls.__name__}Section", __base__=ModelSection, __doc__=(cls.__doc__ or "").strip(), **spec)


MODEL_SECTIONS: dict[str, type[ModelSection]] = {kind: _section(cls) for kind, cls in MODELS.items()}
ModelUnion = Annotated[typing.Union[tuple(MODEL_SECTIONS.values())], Field(discriminator="kind")]  # noqa: UP007
MODEL_KEYS = sorted({k for sec in MODEL_SECTIONS.values() for k in sec.model_fields} | {"twist"})


def _twist_is_parameter(kind: Any) -> bool:
    """True if the model kind has its own ``twist`` parameter (the bilayer): then it is no legacy key."""
    sec = MODEL_SECTIONS.get(kind) if isinstance(kind, str) else None
    return sec is not None and "twist" in sec.model_fields


def legacy_kind_override(v: dict[str, Any], kind: str | None = None) -> dict[str, Any]:
    """A panel's overrides with ``twist`` turned into ``kind`` (no default kind: the config's stays).

    ``kind``: the config's model kind; if it has a ``twist`` parameter, ``twist`` stays that parameter.
    """
    if "twist" not in v or _twist_is_parameter(v.get("kind", kind)):
        return dict(v)
    v = dict(v)
    twist = v.pop("twist")
    v.setdefault("kind", "twist" if twist else "planar")
    return v


def legacy_kind(v: Any) -> Any:
    """``twist: true/false`` (the configs before model kinds) as ``kind: twist/planar``; default planar."""
    if not isinstance(v, dict):
        return v
    v = dict(v)
    if "twist" in v and not _twist_is_parameter(v.get("kind")):
        twist = v.pop("twist")
        kind = "twist" if twist else "planar"
        if v.setdefault("kind", kind) != kind:
            raise ValueError(f"twist: {twist} contradicts kind: {v['kind']} (use kind only)")
    v.setdefault("kind", "planar")
    return v


def value_problem(parameter: str, v: float) -> str | None:
    """Why ``parameter = v`` is not a valid model value (the first model kind that has it decides), or None."""
    for sec in MODEL_SECTIONS.values():
        if parameter in sec.model_fields:
            try:
                sec(**{parameter: v})
            except ValidationError as e:
                return str(e.errors()[0]["msg"]).removeprefix("Value error, ")
            return None
    return None


def _check_values(parameter: str | None, named: dict[str, float | None]) -> None:
    """Each value must be a valid ``parameter`` (F >= 0, P > 0, ...): ValueError naming the first bad one."""
    if parameter is None or parameter not in MODEL_KEYS:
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
    linsolver: Literal["auto", "sparse", "band"] = Field(
        "auto",
        description="CVODE linear solver: sparse (SuperLU_MT) with the analytic Jacobian, band (SUNDIALS band LU) "
        "by difference quotients, or auto: sparse up to 20 000 unknowns, band above",
    )


Overrides = dict[str, Real]


def _check_overrides(v: dict[str, Any]) -> dict[str, Any]:
    """Panel-level model overrides: known keys (the config combines and validates them, ``Config``)."""
    for k in v:
        if k not in MODEL_KEYS:
            raise ValueError(f"unknown model parameter {k!r} (allowed: {', '.join(MODEL_KEYS)})")
    return v


NATURAL_OVERRIDES = {"P": "P", "K_prime": "K"}
"""Panel model overrides read in natural units: parameter -> the config model's parameter it is a multiple of."""


class PanelBase(Strict):
    id: str = Field(..., description="panel name, used in file names and plot titles")
    key: str | None = Field(None, description="nest this panel's results under this key")
    model: dict[str, Any] = Field(
        default_factory=dict,
        description="model parameters that differ in this panel "
        "(in natural units P is a multiple of the config's P and K_prime of its K; the "
        "others are absolute)",
    )
    units: Units | None = Field(None, description=UNITS_DOC)

    SCALED: ClassVar[dict[str, str]] = {}
    """The fields holding parameter values: field -> 'parameter' (the panel's) or a parameter name."""

    def scaled_parameter(self, field: str) -> str:
        """The model parameter whose unit the values of ``field`` are in."""
        which = self.SCALED[field]
        return getattr(self, which) if which in ("parameter", "driven") else which

    @field_validator("model")
    @classmethod
    def _model(cls, v: dict[str, Any]) -> dict[str, Any]:
        return _check_overrides(v)

    def varied_parameters(self) -> set[str]:
        """The model parameters this panel sets by what it computes (its swept or scanned parameter)."""
        p = getattr(self, "parameter", None)
        return {p} if p else set()

    @field_validator("id")
    @classmethod
    def _id(cls, v: str) -> str:
        if not _NAME.match(v):
            raise ValueError(f"must be a plain name (letters, digits, _ . -), got {v!r}")
        return v


class RadiusPanel(PanelBase):
    """Fig. 1: circle radius R versus P against Eq. (3)."""

    kind: Literal["radius_vs_P"]
    P: list[Real] = Field(
        ...,
        min_length=1,
        description="pressures P to relax the circle at (natural units: "
        "multiples of the model's P); the results are keyed by these values",
    )
    SCALED: ClassVar[dict[str, str]] = {"P": "P"}

    @field_validator("P")
    @classmethod
    def _p(cls, v: list[float]) -> list[float]:
        _check_values("P", _listed("P", v))
        return v

    def varied_parameters(self) -> set[str]:
        return {"P", "F"}  # the circle at each P of the list, unforced


class ProfilesPanel(PanelBase):
    """Steady profiles at a few values of one parameter (each continued from the last)."""

    kind: Literal["profiles"]
    parameter: Literal["F", "phi0", "P", "K_prime"]
    values: list[Real] = Field(
        ..., min_length=1, description="parameter values (in the panel's units); the results are keyed by these values"
    )
    step: Real = Field(
        0.05, gt=0, description="step of the quasi-static continuation between the values (in the panel's units)"
    )
    SCALED: ClassVar[dict[str, str]] = {"values": "parameter", "step": "parameter"}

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
    start: Real = Field(
        ...,
        description="first value (in the panel's units); start below the fold, on the "
        "open branch (natural units: F = 0.94 is below the fold at every N for K' = 0)",
    )
    stop: Real = Field(..., description="last value of the up leg (in the panel's units)")
    step: Real = Field(
        ...,
        description="signed step (in the panel's units); its sign must lead from start to "
        "stop; X_up/X_down are keyed by the grid values in these units",
    )
    back_to: Real | None = Field(None, description="if set, sweep back from stop to here (a hysteresis loop)")
    stability: bool = Field(False, description="label each point by the leading eigenvalues (symmetric and full space)")
    SCALED: ClassVar[dict[str, str]] = {
        "start": "parameter",
        "stop": "parameter",
        "step": "parameter",
        "back_to": "parameter",
    }
    seed: int | None = Field(
        None,
        description="if set, start every relaxation from the previous state plus a "
        "reproducible random displacement (this seed) of the unknowns, so that an instability "
        "is followed as the dynamics would follow it",
    )
    amplitude: Real = Field(1e-4, gt=0, lt=1, description="size of that displacement [length scale R]")
    symmetry: Literal["quarter", "half", "none"] | None = Field(
        None, description="the unknowns of this panel (default: solver.symmetry); none: the full space"
    )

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
    curves: list[Real] = Field(
        default_factory=list,
        description="parameter values of the v(X) curves (in the panel's units; zeros.<value> in the results)",
    )
    X_min: Real | None = Field(
        None,
        gt=0,
        description="smallest X of the scans: a fraction of X0, the neck radius "
        "of the unforced state (natural units), or a length (absolute); default 0.005 X0",
    )
    X_max: Real | None = Field(
        None,
        gt=0,
        description="largest X of the scans (as X_min); default 0.98 X0. The "
        "scan extends towards X0 or X = 0, or refines, until the fold is bracketed",
    )
    X_points: int = Field(41, ge=3, le=2000)
    p_max: Real | None = Field(
        None,
        gt=0,
        description="largest parameter value searched for stationary states, "
        "in the panel's units (default: pi for phi0, 4 x force scale for F)",
    )
    fold: bool = Field(
        True,
        description="locate the fold (maximum of the parameter along the branch) exactly: "
        "accepted only if bracketed by converged branch points on both sides and confirmed by a "
        "continuation to 1e-6 relative (fold_confirmed_by); a disagreement fails the run",
    )
    release: bool = Field(True, description="locate the exact release threshold of the held (split/necked) state")

    SCALED: ClassVar[dict[str, str]] = {"curves": "parameter", "p_max": "parameter"}

    @model_validator(mode="after")
    def _range(self) -> FixedXPanel:
        _check_values(self.parameter, {**_listed("curves", self.curves), "p_max": self.p_max})
        if self.X_max is not None and self.X_min is not None and self.X_max <= self.X_min:
            raise ValueError(f"X_max ({self.X_max}) must exceed X_min ({self.X_min})")
        return self


class CriticalPanel(PanelBase):
    """Exact upper (fold) and lower (release) critical values versus a second parameter."""

    kind: Literal["critical_vs"]
    parameter: Literal["P", "K_prime", "N", "h", "K_h", "kappa"]
    values: list[Real] = Field(
        ...,
        min_length=1,
        description="values of the parameter (natural units: P in the model's P, K' in K; N always a count)",
    )
    driven: Literal["F", "phi0"] = Field("F", description="the parameter whose critical values are found")
    X_points: int = Field(
        40,
        ge=5,
        le=2000,
        description="points of each fixed-X branch scan (0.005 X0 .. 0.98 X0, extended until the fold is bracketed)",
    )
    p_max: Real | None = Field(
        None,
        gt=0,
        description="largest value of the driven parameter searched (in the panel's units, of each row's model)",
    )
    SCALED: ClassVar[dict[str, str]] = {"values": "parameter", "p_max": "driven"}
    refine_closing: bool = Field(
        False,
        description="locate where the hysteresis closes by bisection in K' "
        "(or h, K_h, kappa: the bending parameters; then also its kappa_eff, cusp_kappa)",
    )

    def varied_parameters(self) -> set[str]:
        return {self.parameter, self.driven}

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
    GIF and an MP4 (the ffmpeg of imageio-ffmpeg) and a PNG strip of snapshots with 3D views.
    """

    kind: Literal["movie"]
    parameter: Literal["F", "phi0"]
    from_value: Real = Field(
        ...,
        description="parameter value of the initial steady state (in the panel's "
        "units; units: fold puts it relative to the exact fold at any N)",
    )
    to_value: Real = Field(..., description="parameter value the state relaxes at (in the panel's units)")
    frames: int = Field(60, ge=2, le=2000, description="number of recorded frames (output times)")
    t_max: Real | None = Field(None, gt=0, description="stop at this time (default: when steady) [time]")
    spacing: Literal["linear", "geometric", "motion"] = Field(
        "linear",
        description="frame times: linear in t, geometric in t, or equal steps of the path length "
        "travelled by the membrane (motion)",
    )
    ramp_step: Real = Field(
        0.05, gt=0, description="step of the quasi-static ramp from 0 to from_value (in the panel's units)"
    )
    snapshots: int = Field(6, ge=1, le=24, description="snapshots in the PNG strip")
    fps: int = Field(12, ge=1, le=60, description="frames per second of the animation")
    SCALED: ClassVar[dict[str, str]] = {"from_value": "parameter", "to_value": "parameter", "ramp_step": "parameter"}
    symmetry: Literal["quarter", "half", "none"] | None = Field(
        None,
        description="unknowns of the trajectory (default: those of the start state, solver.symmetry); "
        "none: the full space",
    )
    perturbation: Literal["none", "mode", "random"] = Field(
        "none",
        description="start from the steady state displaced along its leading full-space eigenmode (mode) "
        "or randomly (random, seed), by amplitude; the growth rate is then measured",
    )
    amplitude: Real = Field(1e-3, gt=0, lt=1, description="size of the displacement (max |dr_i|) [length scale R]")
    seed: int = Field(1, description="seed of a random perturbation")
    mode_sector: tuple[int, int] | None = Field(
        None, description="symmetry sector (chi1, chi2) of the eigenmode (default: the leading one)"
    )

    @model_validator(mode="after")
    def _values(self) -> MoviePanel:
        _check_values(self.parameter, {"from_value": self.from_value, "to_value": self.to_value})
        return self


class ContinuationPanel(PanelBase):
    """Pseudo-arclength continuation from the unforced / untwisted state (KINSOL on the bordered system)."""

    kind: Literal["continuation"]
    parameter: Literal["F", "phi0"]
    p_max: Real | None = Field(
        None,
        gt=0,
        description="end of the continuation range, in the panel's units (default: pi for phi0, 4 x force scale for F)",
    )
    ds_max: Real = Field(0.05, gt=0, le=1, description="largest arclength step")
    full_space: bool = Field(False, description="also label each point in the full space (slower)")
    compare_at: list[Real] = Field(
        default_factory=list,
        description="parameter values (in the panel's units) at "
        "which X on the open branch is reported (X_at.<value>, X_unstable_at.<value>: "
        "cross-checks against sweeps)",
    )
    SCALED: ClassVar[dict[str, str]] = {"p_max": "parameter", "compare_at": "parameter"}

    @model_validator(mode="after")
    def _values(self) -> ContinuationPanel:
        _check_values(self.parameter, {**_listed("compare_at", self.compare_at), "p_max": self.p_max})
        return self


class BranchPointPanel(PanelBase):
    """Symmetry-breaking branch points of the symmetric branch (continued from 0), and the branch they start.

    A branch point is where a symmetry sector's block of the full-space Jacobian is singular: located by
    the extended system, reported with every sector vanishing there (two when they are isospectral),
    confirmed by Brent on the sector's leading eigenvalue along the branch (they must agree to
    ``confirm_tol``), and the bifurcating branch switched onto in the fixed space of the mode's isotropy
    and continued with full-space stability labels: ``bifurcation`` is subcritical or supercritical.
    """

    kind: Literal["branch_point"]
    parameter: Literal["F", "phi0"]
    p_max: float | None = Field(
        None, gt=0, description="end of the continuation range (default: pi for phi0, 4 x force scale for F)"
    )
    ds_max: float = Field(0.05, gt=0, le=1, description="largest arclength step of the symmetric branch")
    full_space: bool = Field(False, description="also label the symmetric branch in the full space (slower)")
    sectors: list[tuple[Literal[-1, 1], Literal[-1, 1]]] | None = Field(
        None, description="sectors (chi1, chi2) scanned (default: every non-symmetric sector)"
    )
    switch: bool = Field(True, description="switch onto the bifurcating branch at the first branch point")
    switch_sectors: Literal["first", "all"] = Field(
        "first", description="switch along the first vanishing sector's mode, or along each of them"
    )
    switch_steps: int = Field(
        80, ge=1, le=5000, description="largest number of steps of each half of the bifurcating branch"
    )
    switch_ds_max: float = Field(0.05, gt=0, le=1, description="largest arclength step of the bifurcating branch")
    stop_at_return: bool = Field(
        True, description="end a half where it comes back through the branch point (a closed loop)"
    )
    confirm_tol: float = Field(
        1e-6,
        gt=0,
        le=1e-2,
        description="the extended system and the leading eigenvalue must agree to this x the parameter's scale",
    )


class FoldCurvePanel(PanelBase):
    """The fold of the branch in ``parameter`` continued in a second parameter (the extended system).

    Starts from the fold of the one-parameter continuation at ``range[0]`` and ends at ``range[1]`` or where
    the fold reaches the contact boundary (X = 0), where the hysteresis closes: ``cusp_<second>``.  At
    every value of ``grid`` the curve is compared with the one-parameter fold of a ``critical_vs`` panel
    (``grid_max_difference``).  ``branch_point``: the first symmetry-breaking branch point continued
    likewise (where the symmetric open branch loses full-space stability), checked at
    ``branch_point_check`` against branch points located on one-parameter continuations.
    """

    kind: Literal["fold_curve"]
    parameter: Literal["F", "phi0"]
    second: Literal["K_prime", "P"] = Field("K_prime", description="the second parameter")
    range: tuple[float, float] = Field(
        ..., description="the second parameter's range: the curve starts at the first value"
    )
    p_max: float | None = Field(
        None,
        gt=0,
        description="largest value of the parameter on the curve (default: pi for phi0, 4 x force scale for F)",
    )
    grid: list[float] = Field(
        default_factory=list,
        description="second-parameter values at which the curve is compared with one-parameter folds",
    )
    X_points: int = Field(40, ge=5, le=2000, description="points of each grid fold's fixed-X scan")
    ds: float = Field(0.05, gt=0, le=1, description="first arclength step of the curve")
    ds_max: float = Field(0.2, gt=0, le=2, description="largest arclength step of the curve")
    max_steps: int = Field(400, ge=1, le=20000, description="largest number of curve steps")
    branch_point: bool = Field(False, description="also continue the first branch point in the second parameter")
    branch_point_check: list[float] = Field(
        default_factory=list,
        description="second-parameter values at which "
        "the branch-point curve is compared with one-parameter branch points",
    )

    @model_validator(mode="after")
    def _range(self) -> FoldCurvePanel:
        _check_values(
            self.second,
            {
                **_listed("range", list(self.range)),
                **_listed("grid", self.grid),
                **_listed("branch_point_check", self.branch_point_check),
            },
        )
        lo, hi = self.range
        if not lo < hi:
            raise ValueError(f"range: the second value must exceed the first, got {list(self.range)}")
        for name in ("grid", "branch_point_check"):
            bad = [v for v in getattr(self, name) if not lo <= v <= hi]
            if bad:
                raise ValueError(f"{name}: values outside range {list(self.range)}: {bad}")
        return self


class FullSpacePanel(PanelBase):
    """The loop start -> stop -> back_to in the symmetric unknowns beside the same loop in the full space.

    The full-space loop starts every relaxation from a reproducibly perturbed state (``seed``,
    ``amplitude``) and follows the geometric contact rule (necks anywhere); reported: the
    leading full-space rate of the symmetric branch at ``rates_at``, where the full-space up leg
    leaves the symmetric branch, and each jump with the neck positions of the state it lands in.
    """

    kind: Literal["full_space"]
    parameter: Literal["F", "phi0"]
    start: Real
    stop: Real
    step: Real = Field(..., description="signed step; its sign must lead from start to stop")
    back_to: Real | None = Field(None, description="if set, sweep back from stop to here (a hysteresis loop)")
    seed: int = Field(1, description="seed of the perturbations of the full-space loop")
    amplitude: Real = Field(1e-4, gt=0, lt=1, description="size of the perturbations [length scale R]")
    rates_at: list[Real] = Field(
        default_factory=list,
        description="values at which the leading full-space eigenvalue of the symmetric open branch is reported",
    )
    stability: bool = Field(True, description="label every point by its leading eigenvalues")

    @model_validator(mode="after")
    def _steps(self) -> FullSpacePanel:
        _n_points(self.start, self.stop, self.step, "full_space")
        if self.back_to is not None:
            _n_points(self.stop, self.back_to, -self.step, "full_space back")
        return self


class ModeSpectrumPanel(PanelBase):
    """The circle's shape modes q: relaxation rates and quasi-static stiffness against bending theory.

    At the model's F = 0 circle (K' = 0) the Jacobian splits by mode number q; per q the slowest in-plane
    rate and the force per particle that holds the mean radial mode with everything else relaxed.  The
    bending modulus is fitted to the static stiffness on fit_q_min..fit_q_max (``experiments.spectra``).
    """

    kind: Literal["mode_spectrum"]
    q_min: int = Field(2, ge=2, description="lowest mode number (q = 0, 1 are the rotation and translation)")
    q_max: int = Field(20, ge=3, le=10_000, description="highest mode number (below N/2)")
    fit_q_min: int = Field(8, ge=2, description="lowest q of the bending fit (the ring's corrections are O(1/q^2))")
    fit_q_max: int | None = Field(None, ge=2, description="highest q of the bending fit (default q_max)")

    @model_validator(mode="after")
    def _qs(self) -> ModeSpectrumPanel:
        hi = self.q_max if self.fit_q_max is None else self.fit_q_max
        if not (self.q_min < self.q_max and self.q_min <= self.fit_q_min < hi <= self.q_max):
            raise ValueError("need q_min < q_max and q_min <= fit_q_min < fit_q_max <= q_max")
        return self


PANELS: tuple[type[PanelBase], ...] = (
    RadiusPanel,
    ProfilesPanel,
    SweepPanel,
    FixedXPanel,
    CriticalPanel,
    MoviePanel,
    ContinuationPanel,
    BranchPointPanel,
    FoldCurvePanel,
    FullSpacePanel,
    ModeSpectrumPanel,
)
"""Every panel schema; ``kinds.KINDS`` pairs each with its study and drawing (a test checks they match)."""
Panel = Annotated[typing.Union[PANELS], Field(discriminator="kind")]  # noqa: UP007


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
    tol_unit: Literal["F", "phi0", "P", "K", "K_prime", "length"] | None = Field(
        None,
        description="tol is in the natural unit of this parameter of the config's model (F: the force scale "
        "K 2 pi R / N), e.g. one sweep step in natural units, or (length) in the model's length scale R of Eq. (3); "
        "null: tol is absolute",
    )
    applies_at: dict[str, Real] | None = Field(
        None,
        description="the model parameters (or ratios 'a/b' of two) at which the reference value holds, e.g. "
        "a paper's F: {N: 1000, P: 0.01, K_prime/K: 0} (F scales with P at fixed N and K'/K, whatever K); a length: "
        "{N: 1000, P/K: 0.00015625, K_prime/K: 0}; an angle: {N: 1000, K_prime/K: 1}. Where the config's model "
        "differs the check is 'not applicable' (reported, not failed)",
    )

    @field_validator("applies_at")
    @classmethod
    def _applies(cls, v: dict[str, float] | None) -> dict[str, float] | None:
        for k in v or {}:
            for part in k.split("/"):
                if part not in MODEL_KEYS or k.count("/") > 1:
                    raise ValueError(
                        f"{k!r}: a model parameter or a ratio a/b of two (allowed: {', '.join(MODEL_KEYS)})"
                    )
        return v


class OutputSection(Strict):
    pdf: bool = Field(False, description="also write the figure as PDF")
    dpi: int = Field(120, ge=50, le=600)


class Config(Strict):
    name: str = Field(..., description="results folder name: results/<name>/")
    title: str = Field("", description="what this config reproduces")
    units: Literal["natural", "absolute"] = Field(
        "natural",
        description="default units of every panel's parameter values (a panel's `units` overrides it): "
        "natural (the same config describes the same physics at any N, P, K, K') or absolute",
    )
    model: ModelUnion = Field(default_factory=lambda: MODEL_SECTIONS["planar"]())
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

    @field_validator("model", mode="before")
    @classmethod
    def _legacy(cls, v: Any) -> Any:
        return legacy_kind(v)

    def panel_model(self, panel: PanelBase) -> Model:
        """The panel's model: the config's ``model`` with the panel's overrides (validated here).

        In natural (or fold) units the overrides of P and K' are multiples of the config model's
        P and K (``NATURAL_OVERRIDES``), so that a panel's model scales with the config's.  A panel
        may switch the model kind: the parameters the two kinds share carry over.
        """
        base = self.model.model_dump()
        over = legacy_kind_override(panel.model, self.model.kind)
        units = panel.units or self.units
        if units != "absolute":
            for k, ref in NATURAL_OVERRIDES.items():
                if k in over and isinstance(over[k], (int, float)) and isinstance(base.get(ref), (int, float)):
                    over[k] = over[k] * base[ref]
        kind = over.get("kind", base["kind"])
        if kind != base["kind"] and kind in MODEL_SECTIONS:  # another model: the parameters it shares carry over
            base = {k: v for k, v in base.items() if k in MODEL_SECTIONS[kind].model_fields}
        merged = legacy_kind({**base, **over})
        sec = MODEL_SECTIONS.get(merged["kind"])
        if sec is None:
            raise ValueError(f"panel {panel.id}: model.kind must be one of {sorted(MODEL_SECTIONS)}")
        known = set(sec.model_fields)
        extra = sorted(set(merged) - known)
        if extra:
            raise ValueError(f"panel {panel.id}: model kind {merged['kind']!r} has no parameter {extra[0]!r}")
        try:
            return sec(**merged).build()
        except ValidationError as exc:  # one line, the first problem (the model's own message)
            err = exc.errors()[0]
            msg = str(err["msg"]).removeprefix("Value error, ")
            raise ParameterError(msg if err["type"] == "value_error" else f"{err['loc'][-1]}: {msg}") from None

    @model_validator(mode="after")
    def _units(self) -> Config:
        """Each panel's ``units`` resolved (null: the config's); ``fold`` only for F and phi0 values."""
        for i, p in enumerate(self.panels):
            if p.units is None:
                p.units = self.units
            if p.units == "fold" and (
                p.kind not in ("movie", "profiles", "sweep", "continuation")
                or getattr(p, "parameter", None) not in ("F", "phi0")
            ):
                raise ValueError(
                    f"panels[{i}].units: 'fold' needs a movie, profiles, sweep or continuation "
                    f"panel of F or phi0 (got a {p.kind} panel)"
                )
        return self

    @model_validator(mode="after")
    def _models(self) -> Config:
        """Every panel's model is a valid model (each panel's own values are checked by its class)."""
        try:
            self.model.build().symmetry_group(self.solver.symmetry)
        except ParameterError as exc:
            first = str(exc).split(" ", 1)[0]
            raise ValueError(f"model.{first}: {exc}" if first in MODEL_KEYS else f"model: {exc}") from None
        for i, p in enumerate(self.panels):
            try:
                m = self.panel_model(p)
                m.symmetry_group(self.solver.symmetry)
            except (ParameterError, ValueError) as exc:
                first = str(exc).split(" ", 1)[0]
                where = f"panels[{i}].model.{first}" if first in MODEL_KEYS else f"panels[{i}].model"
                raise ValueError(f"{where}: {exc}") from None
        return self

    @model_validator(mode="after")
    def _ids(self) -> Config:
        ids = [p.id for p in self.panels]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"panel ids must be unique, repeated: {', '.join(sorted(dup))}")
        return self

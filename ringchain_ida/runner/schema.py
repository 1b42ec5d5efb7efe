"""The config schema: every key, its type, unit and default (pydantic, extra keys forbidden).

A config file is one experiment: ``model`` (the paper's parameters), ``solver``,
a list of ``panels`` (each a kind of computation, the panels of one figure), the
paper's values in ``expect``, and ``output`` options.  Field descriptions double as
the reference documentation of the config format.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator, model_validator

from ..model import MODELS, Model, ParameterError, make_model

MAX_POINTS = 100_000
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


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
        spec[f.name] = (hints[f.name], Field(default, description=cls.FIELD_DOCS.get(f.name, "")))
    return create_model(f"{cls.__name__}Section", __base__=ModelSection, __doc__=(cls.__doc__ or "").strip(),
                        **spec)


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


class SolverSection(Strict):
    """How steady states are computed (CVODE relaxation, then KINSOL Newton)."""

    verify: bool = Field(True, description="accept Newton's result only if it is linearly stable")

    symmetry: Literal["quarter", "half", "none"] = Field(
        "quarter", description="unknowns: the mirror-symmetric quarter (default), half, or the full ring")
    relax_tol: float = Field(1e-4, gt=0, lt=1, description="CVODE hands over to Newton at max|dr/dt| <= "
                             "relax_tol x force scale (tightened 100x while Newton's result is unstable)")
    tol: float = Field(1e-10, gt=0, lt=1, description="KINSOL polishes to max|dr/dt| <= tol x force scale")
    rtol: float = Field(1e-8, gt=0, lt=1e-2, description="CVODE relative tolerance")
    linsolver: Literal["sparse", "band"] = Field(
        "sparse", description="CVODE linear solver: sparse with the analytic Jacobian, or band by difference quotients")


Overrides = dict[str, float]


def _check_overrides(v: dict[str, Any]) -> dict[str, Any]:
    """Panel-level model overrides: known keys (the config combines and validates them, ``Config``)."""
    for k in v:
        if k not in MODEL_KEYS:
            raise ValueError(f"unknown model parameter {k!r} (allowed: {', '.join(MODEL_KEYS)})")
    return v


class PanelBase(Strict):
    id: str = Field(..., description="panel name, used in file names and plot titles")
    key: str | None = Field(None, description="nest this panel's results under this key")
    model: dict[str, Any] = Field(default_factory=dict, description="model parameters that differ in this panel")

    @field_validator("model")
    @classmethod
    def _model(cls, v: dict[str, Any]) -> dict[str, Any]:
        return _check_overrides(v)

    def parameter_values(self) -> dict[str, tuple[str, list[float]]]:
        """The model-parameter values this panel visits: {field: (parameter, values)} (checked by ``Config``)."""
        return {}

    @field_validator("id")
    @classmethod
    def _id(cls, v: str) -> str:
        if not _NAME.match(v):
            raise ValueError(f"must be a plain name (letters, digits, _ . -), got {v!r}")
        return v


class RadiusPanel(PanelBase):
    """Fig. 1: circle radius R versus P against Eq. (3)."""

    kind: Literal["radius_vs_P"]
    P: list[float] = Field(..., min_length=1, description="pressures P to relax the circle at")

    @field_validator("P")
    @classmethod
    def _p(cls, v: list[float]) -> list[float]:
        if any(p <= 0 for p in v):
            raise ValueError("every P must be positive")
        return v


class ProfilesPanel(PanelBase):
    """Steady profiles at a few values of one parameter (each continued from the last)."""

    kind: Literal["profiles"]
    parameter: Literal["F", "phi0", "P", "K_prime"]
    values: list[float] = Field(..., min_length=1)

    def parameter_values(self) -> dict[str, tuple[str, list[float]]]:
        return {"values": (self.parameter, self.values)}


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
    start: float
    stop: float
    step: float = Field(..., description="signed step; its sign must lead from start to stop")
    back_to: float | None = Field(None, description="if set, sweep back from stop to here (a hysteresis loop)")
    stability: bool = Field(False, description="label each point by the leading eigenvalues (symmetric and full space)")

    def parameter_values(self) -> dict[str, tuple[str, list[float]]]:
        out = {"start": (self.parameter, [self.start]), "stop": (self.parameter, [self.stop])}
        if self.back_to is not None:
            out["back_to"] = (self.parameter, [self.back_to])
        return out

    @model_validator(mode="after")
    def _steps(self) -> SweepPanel:
        _n_points(self.start, self.stop, self.step, "sweep")
        if self.back_to is not None:
            _n_points(self.stop, self.back_to, -self.step, "sweep back")
        return self


class FixedXPanel(PanelBase):
    """The fixed-X condition (Figs. 3, 6b): v(X) curves, the stationary branches, the fold."""

    kind: Literal["fixed_x"]
    parameter: Literal["F", "phi0"]
    curves: list[float] = Field(default_factory=list, description="parameter values of the v(X) curves")
    X_min: float | None = Field(None, gt=0, description="smallest X of the scans (default 0.005 X0 of the start state)")
    X_max: float | None = Field(None, gt=0, description="largest X of the scans (default 0.98 X0 of the start state)")
    X_points: int = Field(41, ge=3, le=2000)
    p_max: float | None = Field(None, gt=0, description="largest parameter value searched for stationary states "
                                "(default: pi for phi0, 4 x force scale for F)")
    fold: bool = Field(True, description="locate the fold (maximum of the parameter along the branch) exactly")
    release: bool = Field(True, description="locate the exact release threshold of the held (split/necked) state")

    def parameter_values(self) -> dict[str, tuple[str, list[float]]]:
        return {"curves": (self.parameter, self.curves)}

    @model_validator(mode="after")
    def _range(self) -> FixedXPanel:
        if self.X_max is not None and self.X_min is not None and self.X_max <= self.X_min:
            raise ValueError(f"X_max ({self.X_max}) must exceed X_min ({self.X_min})")
        return self


class CriticalPanel(PanelBase):
    """Exact upper (fold) and lower (release) critical values versus a second parameter."""

    kind: Literal["critical_vs"]
    parameter: Literal["P", "K_prime", "N", "h", "K_h", "kappa"]
    values: list[float] = Field(..., min_length=1)
    driven: Literal["F", "phi0"] = Field("F", description="the parameter whose critical values are found")
    X_points: int = Field(40, ge=5, le=2000, description="points of each fixed-X branch scan")
    p_max: float | None = Field(None, gt=0, description="largest value of the driven parameter searched")
    refine_closing: bool = Field(False, description="locate where the hysteresis closes by bisection in K' "
                                 "(or h, K_h, kappa: the bending parameters; then also its kappa_eff, cusp_kappa)")

    @model_validator(mode="after")
    def _values(self) -> CriticalPanel:
        if self.parameter == "N":
            bad = [v for v in self.values if v != int(v) or v < 16 or int(v) % 4]
            if bad:
                raise ValueError(f"values: every N must be an integer >= 16 divisible by 4, got {bad}")
        elif any(v < 0 for v in self.values) or (self.parameter == "P" and any(v == 0 for v in self.values)):
            raise ValueError(f"values: {self.parameter} must be positive")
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
    from_value: float = Field(..., description="parameter value of the initial steady state")
    to_value: float = Field(..., description="parameter value the state relaxes at")
    frames: int = Field(60, ge=2, le=2000, description="number of recorded frames (output times)")
    t_max: float | None = Field(None, gt=0, description="stop at this time (default: when steady) [time]")
    spacing: Literal["linear", "geometric", "motion"] = Field(
        "linear", description="frame times: linear in t, geometric in t, or equal steps of the path length "
        "travelled by the membrane (motion)")
    ramp_step: float = Field(0.05, gt=0, description="step of the quasi-static ramp from 0 to from_value")
    snapshots: int = Field(6, ge=1, le=24, description="snapshots in the PNG strip")
    fps: int = Field(12, ge=1, le=60, description="frames per second of the animation")

    def parameter_values(self) -> dict[str, tuple[str, list[float]]]:
        return {"from_value": (self.parameter, [self.from_value]), "to_value": (self.parameter, [self.to_value])}

    @model_validator(mode="after")
    def _values(self) -> MoviePanel:
        for v in (self.from_value, self.to_value):
            if not math.isfinite(v):
                raise ValueError(f"{self.parameter} values must be finite")
        return self


class ContinuationPanel(PanelBase):
    """Pseudo-arclength continuation from the unforced / untwisted state (KINSOL on the bordered system)."""

    kind: Literal["continuation"]
    parameter: Literal["F", "phi0"]
    p_max: float | None = Field(None, gt=0, description="end of the continuation range (default: pi for phi0, "
                                "4 x force scale for F)")
    ds_max: float = Field(0.05, gt=0, le=1, description="largest arclength step")
    full_space: bool = Field(False, description="also label each point in the full space (slower)")
    compare_at: list[float] = Field(default_factory=list, description="parameter values at which X on the open "
                                    "branch is reported (cross-checks against sweeps)")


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


PANELS: tuple[type[PanelBase], ...] = (RadiusPanel, ProfilesPanel, SweepPanel, FixedXPanel, CriticalPanel,
                                       MoviePanel, ContinuationPanel, ModeSpectrumPanel)
"""Every panel schema; ``kinds.KINDS`` pairs each with its study and drawing (a test checks they match)."""
Panel = Annotated[typing.Union[PANELS], Field(discriminator="kind")]  # noqa: UP007


class Expect(Strict):
    """One reproduction check: |measured - value| <= tol."""

    quantity: str = Field(..., description="dotted path into the summary's results")
    value: float | str = Field(..., description="the reference value, or the dotted path of another result")
    tol: float = Field(..., ge=0, description="allowed absolute difference (for 'equal')")
    relation: Literal["equal", "greater", "less"] = Field(
        "equal", description="equal: |measured - value| <= tol; greater: measured > value + tol; "
        "less: measured < value - tol")
    source: str = Field(..., min_length=1, description="where the value comes from (paper sentence, figure, theory)")
    tol_reason: str = Field("", description="why this tolerance")
    deviation: str | None = Field(
        None, description="a known deviation from the paper: the reason; reported, not failed")


class OutputSection(Strict):
    pdf: bool = Field(False, description="also write the figure as PDF")
    dpi: int = Field(120, ge=50, le=600)


class Config(Strict):
    name: str = Field(..., description="results folder name: results/<name>/")
    title: str = Field("", description="what this config reproduces")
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
        """The panel's model: the config's ``model`` with the panel's overrides (validated here)."""
        override = legacy_kind_override(panel.model, self.model.kind)
        base = self.model.model_dump()
        kind = override.get("kind", base["kind"])
        if kind != base["kind"] and kind in MODEL_SECTIONS:  # another model: the parameters it shares carry over
            base = {k: v for k, v in base.items() if k in MODEL_SECTIONS[kind].model_fields}
        merged = legacy_kind({**base, **override})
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
    def _models(self) -> Config:
        """Every panel's model, and every parameter value a panel visits, is a valid model."""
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
            for name, (parameter, values) in p.parameter_values().items():
                for v in values:
                    try:
                        m.with_(**{parameter: v})
                    except (ParameterError, TypeError) as exc:
                        raise ValueError(f"panels[{i}].{name}: {exc}") from None
        return self

    @model_validator(mode="after")
    def _ids(self) -> Config:
        ids = [p.id for p in self.panels]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"panel ids must be unique, repeated: {', '.join(sorted(dup))}")
        return self

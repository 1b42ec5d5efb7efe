"""The model interface: what the numerics need of a model, and nothing else.

A model is a frozen dataclass of its parameters (named as in the paper: N, K, P,
K_prime, F, phi0, ...) that implements the contract below.  ``DofMap``, ``Problem``,
the solvers, the continuation and the runner only ever talk to this interface; none
of them asks which model it has.  A new model is one new module with one class
decorated by ``@register`` (and one import line in ``model/__init__``).

Contract
--------
Sites.  The full state r has shape (n_sites, 3); rows are the model's particles in
any order the model chooses (the ring chain: row m = particle i = m + 1).

Stencil.  ``neighbours()`` is an int array (S, n_sites): slot k of site j is the site
nbr[k, j]; slot 0 is j itself.  A site may appear in several slots (contributions are
summed).  ``jacobian_blocks(r, rows)`` has shape (S, len(rows), 3, 3), block k of row j
being d f_j / d r_{nbr[k, j]} (``jacobian_into``: the same scattered into a reduced
Jacobian).  ``forces(r, rows)`` is dr/dt at ``rows`` (all if None), shape (len(rows), 3).
Only ``rows`` need be computed, and only the stencil's sites of r are read (``DofMap.state``
fills no others).

``structure_key()`` is equal for models with the same sites and stencil (a cache key).

Ordering.  ``band_position()`` (n_sites,) ints: unknowns are ordered by the position of
their site, so that S J A is banded (for a ring: interleave 1, N, 2, N-1, ...).

Symmetry.  ``symmetry_group(symmetry)`` returns (reps, group): the representative sites
and, per group element (identity first), (image site index (n_sites,), coordinate signs
(3,), (a, b)) for the element S1^a S2^b, whose character in the sector (chi1, chi2) is
chi1^a chi2^b.  ``sectors(symmetry)`` lists the distinct sectors, (1, 1) first.

Constraints.  ``pins(constraints)`` returns (mask (n_sites, 3) bool, values (n_sites, 3)):
the coordinates held fixed (frozen z, clamps, contact holds, fixed X) and their values.

Scales.  ``length_scale``, ``force_scale`` (the unit of every residual) and
``rate_scale`` (the unit of every eigenvalue) in the model's units.

Observables.  ``neck_radius(r)`` (X of the figures), ``half_distance(r)`` (r of Fig. 2b),
``pair_force(r)`` (v = dx_1/dt of the fixed-X condition), the contact rule's
``contact_gap(r)`` (>= 0 open, the hold starts when it reaches 0) and
``release_force(r)`` (the hold ends when it rises above 0), ``dG_dp(name, r)`` (the
exact derivative (n_sites, 3) of the forces in a parameter in which they are affine,
e.g. F; None otherwise, and continuation then differences), ``initial_state()``,
``reference_model()`` (the model whose F = 0 steady state every experiment starts
from and the twist clamps refer to), ``profile_2d(r)`` and ``profile_xlabel`` (the
closed curve a figure draws).

Parameters.  ``parameter_scale(name)`` (the natural unit of a parameter, e.g. the force
scale for F), ``parameter_range(name)`` (the default range a study explores) and
``parameter_unit(name)`` (the unit's name in tables).

Contacts.  The rule is ``solvers.contacts``; the model says where contacts happen and what
holds them.  ``contact_geometry(constraints)`` returns a ``ContactGeometry``: the gaps of
the open candidates (arrays, > 0 open, continuous in time through a memory that ``accept``
carries from step to step), the hold each candidate's zero makes (or None: the zero is a
pass, not a contact), the release force of each site or pair hold, the position of each
sliding (bond) hold on its bond and the site hold it becomes at a bond's end, and a check
of the chain's topology (e.g. a self-intersection).  A hold is a constraint: pinned
coordinates (``pins``), coordinates shared by a glued pair (``shares``) or a quadratic
``Link`` (``links``, e.g. a bond held through an axis).  The default geometry is the single
pair candidate of ``contact_gap`` / ``release_force`` held by ``Constraints(hold=True)``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import fields, replace
from typing import Any, ClassVar

import numpy as np


class ParameterError(ValueError):
    """An impossible model parameter (named in the message)."""


MODELS: dict[str, type[Model]] = {}


def register(cls: type[Model]) -> type[Model]:
    """Class decorator: make ``cls`` available as ``model.kind: <cls.kind>``."""
    if cls.kind in MODELS:
        raise ValueError(f"model kind {cls.kind!r} registered twice")
    MODELS[cls.kind] = cls
    return cls


def make_model(kind: str, **params: Any) -> Model:
    """The model of ``kind`` with ``params`` (validated by the class)."""
    try:
        cls = MODELS[kind]
    except KeyError:
        raise ParameterError(f"model.kind must be one of {sorted(MODELS)}, got {kind!r}") from None
    return cls(**params)


class Model(ABC):
    """Base class of every model (see the module docstring for the contract)."""

    kind: ClassVar[str]
    FIELD_DOCS: ClassVar[dict[str, str]] = {}  # one line per parameter: the config reference
    finest_symmetry: ClassVar[str] = "quarter"  # the symmetry whose sectors decompose the spectrum completely
    unused_parameters: ClassVar[frozenset[str]] = frozenset()  # parameters that play no role in this model
    COST: ClassVar[tuple[float, float, float]] = (1.1, 1.0, 1100.0)
    """One steady state's cost (``runner.cost``): seconds at 10^5 particles, the exponent of N, bytes per particle."""

    # --- sites and stencil ------------------------------------------------------------
    @property
    @abstractmethod
    def n_sites(self) -> int: ...

    @abstractmethod
    def neighbours(self) -> np.ndarray: ...

    @abstractmethod
    def forces(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray: ...

    @abstractmethod
    def jacobian_blocks(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray: ...

    def free_motion_into(self, dofs: Any, y: np.ndarray, out: np.ndarray) -> None:
        """S f(A y + b) of ``dofs`` (a ``DofMap``) into out (dofs.n,).  By default ``forces`` at
        ``dofs.particles`` of ``dofs.state(y)``, reduced; a model may fuse the three."""
        out[:] = dofs.reduce_forces(self.forces(dofs.state(y), dofs.particles))

    def jacobian_into(self, r: np.ndarray, dofs: Any, out: np.ndarray, dest: np.ndarray) -> None:
        """S J A of ``dofs`` (a ``DofMap``) at r written in place: CSC entry k at out[dest[k]], the rest 0.

        By default ``jacobian_blocks`` at ``dofs.particles``, scattered; a model may fuse the two.
        """
        dofs.jacobian_into(self.jacobian_blocks(r, dofs.particles), out, dest)

    @abstractmethod
    def band_position(self) -> np.ndarray: ...

    @abstractmethod
    def symmetry_group(self, symmetry: str) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]: ...

    @abstractmethod
    def sectors(self, symmetry: str) -> list[tuple[int, int]]: ...

    @abstractmethod
    def pins(self, constraints: Any) -> tuple[np.ndarray, np.ndarray]: ...

    # --- scales ---------------------------------------------------------------------
    @property
    @abstractmethod
    def length_scale(self) -> float: ...

    @property
    @abstractmethod
    def force_scale(self) -> float: ...

    @property
    @abstractmethod
    def rate_scale(self) -> float: ...

    # --- observables ----------------------------------------------------------------
    @abstractmethod
    def initial_state(self) -> np.ndarray: ...

    @abstractmethod
    def reference_model(self) -> Model: ...

    @abstractmethod
    def neck_radius(self, r: np.ndarray) -> float: ...

    @abstractmethod
    def half_distance(self, r: np.ndarray) -> float: ...

    @abstractmethod
    def pair_force(self, r: np.ndarray) -> float: ...

    @abstractmethod
    def contact_gap(self, r: np.ndarray) -> float: ...

    @abstractmethod
    def release_force(self, r: np.ndarray) -> float: ...

    @abstractmethod
    def dG_dp(self, name: str, r: np.ndarray) -> np.ndarray | None: ...

    @abstractmethod
    def parameter_scale(self, name: str) -> float: ...

    @abstractmethod
    def parameter_range(self, name: str) -> tuple[float, float]: ...

    @abstractmethod
    def parameter_unit(self, name: str) -> str: ...

    @abstractmethod
    def profile_2d(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    profile_xlabel: ClassVar[str] = "$x$"

    def chains(self, r: np.ndarray) -> list[np.ndarray]:
        """The closed chains a figure draws (the whole state for a single chain)."""
        return [r]

    def split_checks(self, r: np.ndarray) -> dict[str, float]:
        """Closed-form checks of a held (split) state ``r``, e.g. the cells' radius (none by default)."""
        return {}

    def closed_forms(self, parameter: str, held: np.ndarray | None = None) -> dict[str, float]:
        """Closed-form values to check the numerics against (none by default).

        ``held``: the model's held (contact) state at the parameter's zero, if a form needs it.
        """
        return {}

    # --- contacts (the rule is ``solvers.contacts``) -----------------------------------
    def contact_geometry(self, constraints: Any) -> ContactGeometry:
        """Where contacts can happen under ``constraints`` (default: the pair of ``contact_gap``)."""
        return PairGeometry(self, constraints)

    def shares(self, constraints: Any) -> tuple[tuple[int, int, int], ...]:
        """Coordinates (site q, component c) that follow site p's unknown: (q, c, p) (a glued pair)."""
        return ()

    def links(self, constraints: Any) -> list:
        """The quadratic constraints (``problem.Link``) of the holds in ``constraints`` (none by default)."""
        return []

    def neck_positions(self, r: np.ndarray, constraints: Any) -> list[float]:
        """Where the holds of ``constraints`` are along the model's axis (none by default)."""
        return []

    def winding(self, r: np.ndarray, constraints: Any = None) -> np.ndarray | None:
        """A topological invariant of the state that the contact rule conserves (None if none)."""
        return None

    # --- optional: bending and the circle's shape modes (``experiments.spectra``) ----------------
    @property
    def bending_modulus(self) -> float | None:
        """The model's continuum bending modulus kappa (theory), None if it has no bending."""
        return None

    def circle_modes(self, r: np.ndarray, q: np.ndarray) -> np.ndarray | None:
        """J(q) (len(q), 2C, 2C): the in-plane Jacobian at the rotationally symmetric state r split by angular
        mode number q, in the local frames (e_r, e_theta) of the model's C rings (``modes.fourier_blocks``);
        None if the model's sites are not rings."""
        return None

    def circle_mode_theory(self, q: np.ndarray, kappa: float) -> dict[str, np.ndarray] | None:
        """The lattice theory of the circle's shape modes q at bending modulus ``kappa``: 'static' (force per
        particle holding the mean radial mode, the rest relaxed: ``modes.static_mode_stiffness``),
        'static_tension' (the same without bending), 'static_continuum' (the continuum ring with tension
        and bending) and 'rate_tension' (the slowest in-plane rate without bending, < 0); None if none."""
        return None

    def structure_key(self) -> tuple:
        """Hashable: equal for two models with the same sites, stencil and symmetry group.

        Override when a parameter changes the stencil (e.g. an optional longer-range term).
        """
        return (type(self), self.n_sites)

    # --- parameters -----------------------------------------------------------------
    def with_(self, **changes: Any) -> Model:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)  # type: ignore[type-var]

    def parameters(self) -> dict[str, Any]:
        """The parameters as a dict (``kind`` included), e.g. for summaries."""
        return {"kind": self.kind, **{f.name: getattr(self, f.name) for f in fields(self)}}  # type: ignore[arg-type]

    @staticmethod
    def _check_finite(**values: float) -> None:
        for name, v in values.items():
            if not math.isfinite(v):
                raise ParameterError(f"{name} must be finite, got {v!r}")


class ContactGeometry(ABC):
    """The model's side of the contact rule for one set of constraints (``solvers.contacts``).

    Candidates are the places a contact can happen while they are open; ``gaps(r)`` gives one
    number per candidate, > 0 while open, continuous in time (``accept(r)`` after every
    accepted step carries any memory, e.g. unwrapped angles).  ``holds`` lists the holds in
    force in the order of ``releases`` and ``slides`` (``solvers.contacts.holds``).
    """

    def __init__(self, model: Model, constraints: Any) -> None:
        self.model, self.constraints = model, constraints

    @abstractmethod
    def gaps(self, r: np.ndarray) -> np.ndarray: ...

    def accept(self, r: np.ndarray) -> None:  # noqa: B027 (optional hook: most geometries keep no memory)
        """Carry the memory to the accepted state r (nothing by default)."""

    @abstractmethod
    def made(self, k: int, r: np.ndarray) -> Any:
        """The hold candidate k's zero makes at r: "pair", a ``problem.Contact``, or None (a pass)."""

    @abstractmethod
    def releases(self, r: np.ndarray, f: np.ndarray, holds: list) -> np.ndarray:
        """One release force per hold ("pair" or site; links are generic): > 0 ends it."""

    def slides(self, r: np.ndarray, holds: list) -> np.ndarray:
        """(len(holds), 2): a sliding hold's distance from its two ends (inf if it does not slide)."""
        return np.full((len(holds), 2), np.inf)

    def slid(self, hold: Any, end: int, r: np.ndarray) -> Any:
        """The hold that a sliding hold becomes when it reaches end 0 or 1."""
        raise NotImplementedError

    def inherit(self, previous: ContactGeometry) -> None:  # noqa: B027 (optional hook)
        """Take over the memory of the candidates that ``previous`` (the geometry before a switch) shares
        with this one: two contacts within one step are then both seen."""

    def let_go(self, hold: Any, r: np.ndarray) -> np.ndarray:
        """The state just after ``hold`` is released: by default r itself.  A geometry whose
        memory cannot tell the side of an element exactly on the obstacle moves it off by a
        negligible distance to the side it was held on."""
        return r

    def reanchor(self, r: np.ndarray, holds: list) -> list:
        """The holds with their memory refreshed from the state r (unchanged by default)."""
        return list(holds)

    def topology_error(self, r: np.ndarray) -> str | None:
        """What is wrong with the state's topology (e.g. a self-intersection), or None."""
        return None


class PairGeometry(ContactGeometry):
    """The default: one candidate, the model's ``contact_gap``, held by ``Constraints(hold=True)``."""

    def gaps(self, r: np.ndarray) -> np.ndarray:
        if self.constraints.hold or self.constraints.fixed_X is not None:
            return np.zeros(0)
        return np.array([self.model.contact_gap(r)])

    def made(self, k: int, r: np.ndarray) -> Any:
        return "pair"

    def releases(self, r: np.ndarray, f: np.ndarray, holds: list) -> np.ndarray:
        return np.array([self.model.release_force(r) for _ in holds])

"""The contact rule, in one place: when holds start, slide and end, and the relax-through-holds loop.

The paper's stand-in for a short-range repulsion without reconnection is a hold: when the
chain reaches the obstacle it is held there until it is pushed off again.  The model says
where contacts can happen and what holds them (``Model.contact_geometry``, a
``ContactGeometry``; see ``model.base``); this module is the rule:

contact   an open candidate's gap g_k (> 0 open) falls to 0.  Its hold is added
          (``ContactGeometry.made``: the paper's pair hold ``Constraints(hold=True)``, or a
          ``problem.Contact``) and the state is put exactly onto it (``snap``).  A zero
          that is not a contact (the planar pair passing each other far apart in y) is a
          pass: the integration goes on.
release   a site or pair hold ends when its release force (``ContactGeometry.releases``,
          the outward component of the free force on it) rises above 0; a sliding hold
          (a ``Link``, the twist's bond through the axis) ends when the free motion pulls
          it off the obstacle, sign x dg/dt > 0 (``Problem.link_speeds``): it is held
          exactly while the free motion would push it through.
slide     a sliding hold whose contact point reaches an end of its element (the bond
          parameter s reaches 0 or 1, ``ContactGeometry.slides``) becomes the hold of that
          end site (``ContactGeometry.slid``), on the side it came from.

For the twist this makes the y axis impenetrable to the whole chain (README, "Contacts"):
the winding of each arc about the axis (``TwistChain.winding``) is conserved.  In the
mirror-symmetric states it is the paper's rule exactly (the forced pair at x = 0, released
when the net force on it points outward).  The fixed-X condition pins the pair and has no
contact rule.

``Tracker`` gives CVODE the event functions (one per kind, the minimum over the candidates
for contacts) and carries the geometry's memory from step to step; ``violation`` tests a
state (e.g. Newton's result) against the rule; ``follow`` relaxes through any number of
switches and is what the steady solver and the movies use.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.problem import Constraints, Problem
from .errors import SolverError

CONTACT, RELEASE, SLIDE = "contact", "release", "slide"
PAIR = "pair"
SWITCHES = (CONTACT, RELEASE, SLIDE)


class TopologyError(SolverError):
    """The state's topology is broken (e.g. the planar ring crosses itself); the message names the particles."""

    def __init__(self, meaning: str) -> None:
        super().__init__("contact rule", None, meaning)


def holds(constraints: Constraints) -> list:
    """The holds in force: PAIR for the paper's pair hold, then the other contacts."""
    return ([PAIR] if constraints.hold else []) + list(constraints.contacts)


def with_holds(constraints: Constraints, hs: list) -> Constraints:
    """``constraints`` with exactly the holds ``hs``."""
    return constraints.with_(hold=PAIR in hs, contacts=tuple(h for h in hs if h != PAIR))


@dataclass
class Switch:
    """A switch of the rule: its kind, which hold or candidate, the new constraints and the state on them."""

    kind: str
    what: object
    constraints: Constraints
    r: np.ndarray
    geometry: object = None  # the geometry before the switch: its memory carries on (``ContactGeometry.inherit``)

    def __str__(self) -> str:  # the status string of the relaxation that stopped at it
        return self.kind


def snap(problem: Problem, r: np.ndarray) -> np.ndarray:
    """r put exactly onto the constraints of ``problem``: pins, glued pairs at their mean, links at g = 0."""
    r = np.array(r, float)
    for q, c, p in problem.model.shares(problem.constraints):
        r[p, c] = r[q, c] = 0.5 * (r[p, c] + r[q, c])
    y = problem.free(r)
    if problem.links is not None:
        L = problem.links
        for _ in range(3):  # Newton on g = 0 along M^-1 G^T (g is quadratic: converges at once)
            G, g = L._G(y)
            D = (G * L.minv) @ G.T
            y = y - L.minv * (G.T @ np.linalg.solve(D, g))
    return problem.full(y)


def snap_onto_hold(model, constraints: Constraints, r: np.ndarray) -> np.ndarray:
    """r put onto the paper's pair hold (a located contact, exactly): ``snap`` with ``hold=True``."""
    return snap(Problem(model, constraints.with_(hold=True, fixed_X=None)), r)


class Tracker:
    """The rule's event functions for one ``Problem`` (CVODE root functions) and the geometry's memory.

    ``values(y)``: [min contact gap per group of candidates (``ContactGeometry.groups``)] +
    [release force per site/pair hold] + [sign dg/dt per link] + [s, 1 - s per sliding hold];
    ``directions``: -1, +1, +1, -1 (the crossing that switches).
    """

    def __init__(self, problem: Problem, r0: np.ndarray) -> None:
        self.problem = problem
        c = problem.constraints
        self.active = c.fixed_X is None
        self.geometry = problem.model.contact_geometry(c)
        previous = getattr(problem, "previous_geometry", None)
        if previous is not None:  # right after a switch: the candidates that stay open keep their memory
            self.geometry.inherit(previous)
        self.holds = holds(c)
        self.static = [h for h in self.holds if h == PAIR or h.kind != "bond"]
        self.sliding = [h for h in self.holds if h != PAIR and h.kind == "bond"]
        self._gaps(problem.full(problem.free(r0) if r0.ndim > 1 else r0))  # starts the memory
        groups = np.asarray(getattr(self.geometry, "groups", np.zeros(self._last_gaps.size, int)), int)
        self.group_index = [np.flatnonzero(groups == g) for g in np.unique(groups)] if groups.size else []
        self.n_gap = len(self.group_index)
        self._gap_order = np.concatenate(self.group_index) if self.group_index else np.zeros(0, int)
        self._gap_starts = np.cumsum([0] + [ix.size for ix in self.group_index[:-1]])
        n_rel, n_link = len(self.static), len(self.sliding)
        self.directions = [-1] * self.n_gap + [1] * (n_rel + n_link) + [-1] * (2 * n_link)

    def _gaps(self, r: np.ndarray) -> np.ndarray:
        g = self.geometry.gaps(r) if self.active else np.zeros(0)
        self._last_gaps = g
        return g

    @property
    def n(self) -> int:
        return len(self.directions)

    def parts(
        self, y: np.ndarray, r: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(gaps per candidate, release per static hold, link speeds, slides (n_link, 2)); r: full(y) if known."""
        if r is None:
            r = self.problem.full(y)
        gaps = self._gaps(r)
        rel = np.zeros(0)
        if self.static:
            f = self.problem.model.forces(r)
            rel = self.geometry.releases(r, f, self.static)
        links = self.problem.link_speeds(y)
        slides = self.geometry.slides(r, self.sliding) if self.sliding else np.zeros((0, 2))
        return gaps, rel, links, slides

    def values(self, y: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        gaps, rel, links, slides = self.parts(y, r)
        head = gaps[self._gap_order]
        if head.size > self.n_gap:  # the minimum per group
            head = np.minimum.reduceat(head, self._gap_starts)
        return head if self.n_gap == self.n else np.concatenate((head, rel, links, slides.ravel()))

    def accept(self, r: np.ndarray) -> None:
        """After an accepted step (r: its full state): carry the memory; a broken topology is an error."""
        if self.active:
            self.geometry.accept(r)
        if getattr(self.geometry, "check_every_step", False):
            self.check(r)

    def check(self, r: np.ndarray) -> None:
        msg = self.geometry.topology_error(r)
        if msg is not None:
            raise TopologyError(msg)

    def switch(self, y: np.ndarray, fired: np.ndarray | None = None, due_only: bool = False) -> Switch | None:
        """The switch the rule makes at y, or None (a pass, or nothing due).

        ``fired``: the indices of the event functions CVODE found a root of (their crossing is
        taken as done even if y sits exactly on it); else every function is tested by sign.
        ``due_only``: at the start of a relaxation, where a candidate exactly on the obstacle
        (just released) is a contact only if its would-be hold is not pushed off at once.
        """
        gaps, rel, links, slides = self.parts(y)
        r = self.problem.full(y)
        hs = list(self.holds)
        n_rel, n_link = rel.size, links.size
        hit = np.zeros(self.n, bool)
        if fired is not None:
            hit[np.asarray(fired, int)] = True
        g_hit, rel_hit = hit[: self.n_gap], hit[self.n_gap : self.n_gap + n_rel]
        link_hit = hit[self.n_gap + n_rel : self.n_gap + n_rel + n_link]
        slide_hit = hit[self.n_gap + n_rel + n_link :].reshape(-1, 2)
        # ends of holds first: a hold pushed off is released, a sliding one at an end passes on
        if rel_hit.any() or (rel.size and rel.max() > 0):
            h = self.static[int(np.argmax(np.where(rel_hit, np.inf, rel)))]
            return self._to(RELEASE, h, [x for x in hs if x is not h], r)
        if link_hit.any() or (links.size and links.max() > 0):
            h = self.sliding[int(np.argmax(np.where(link_hit, np.inf, links)))]
            return self._to(RELEASE, h, [x for x in hs if x is not h], r)
        if slide_hit.any() or (slides.size and slides.min() <= 0):
            k, end = np.unravel_index(int(np.argmin(np.where(slide_hit, -np.inf, slides))), slides.shape)
            h = self.sliding[k]
            new = self.geometry.slid(h, int(end), r)
            return self._to(SLIDE, h, [new if x is h else x for x in hs], r)
        if g_hit.any() or (gaps.size and gaps.min() <= 0):
            if g_hit.any():
                ix = self.group_index[int(np.flatnonzero(g_hit)[0])]
                k = int(ix[np.argmin(gaps[ix])])
            else:
                k = int(np.argmin(gaps))
            made = self.geometry.made(k, r)
            if made is None:
                return None  # a pass: the candidate goes by without touching
            sw = self._to(CONTACT, made, hs + [made], r)
            if due_only and gaps[k] == 0.0 and sw is not None:
                # exactly on the obstacle at the start (just released): a contact only if its hold would stay
                t = Tracker(Problem(self.problem.model, sw.constraints), sw.r)
                _, rel2, links2, _ = t.parts(t.problem.free(sw.r))
                if (rel2.size and rel2.max() > 0) or (links2.size and links2.max() > 0):
                    return None
            return sw
        return None

    def _to(self, kind: str, what, hs: list, r: np.ndarray) -> Switch:
        c = with_holds(self.problem.constraints, hs)
        if kind == RELEASE:
            return Switch(kind, what, c, self.geometry.let_go(what, r), self.geometry)
        return Switch(kind, what, c, snap(Problem(self.problem.model, c), r), self.geometry)

    def reanchored(self, y: np.ndarray) -> Constraints:
        """The constraints with the holds' memory refreshed from the state y."""
        hs = self.geometry.reanchor(self.problem.full(y), self.holds)
        return with_holds(self.problem.constraints, hs)


def violation(problem: Problem, r: np.ndarray, ref: np.ndarray | None = None) -> str | None:
    """'contact', 'release' or 'slide' if the state r breaks the rule, else None.

    ``ref``: a nearby state the memory starts from (e.g. where Newton started); default r.
    """
    if problem.constraints.fixed_X is not None:
        return None
    t = Tracker(problem, np.asarray(r if ref is None else ref, float))
    y = problem.free(r)
    gaps, rel, links, slides = t.parts(y)
    if (rel.size and rel.max() > 0) or (links.size and links.max() > 0):
        return RELEASE
    if slides.size and slides.min() < 0:
        return SLIDE
    if gaps.size and gaps.min() < 0:
        return CONTACT
    if getattr(t.geometry, "check_every_step", False) and t.geometry.topology_error(r) is not None:
        return CONTACT
    return None


def switched(constraints: Constraints, kind: str) -> Constraints:
    """The constraints after the paper's pair contact (hold on) or its release (hold off)."""
    return constraints.with_(hold=kind == CONTACT)


def follow(
    model,
    r0: np.ndarray,
    constraints: Constraints,
    run: Callable[[Problem, np.ndarray], tuple[object, np.ndarray]],
    *,
    max_switches: int = 20,
    on_switch: Callable[[str, Problem, np.ndarray], None] | None = None,
) -> tuple[str, Problem, np.ndarray]:
    """Relax through holds: ``run(problem, r)`` -> (status, r) until its status is no ``Switch``.

    At a ``Switch`` the constraints become the switch's and ``run`` goes on from its state;
    ``on_switch(kind, problem, r)`` is told each switch.  Returns the last (status, problem, r).
    More than ``max_switches`` switches is a ``SolverError``.
    """
    c = constraints
    r = np.asarray(r0, float)
    kinds: list[str] = []
    previous = None
    for _ in range(max_switches + 1):
        problem = Problem(model, c)
        problem.previous_geometry = previous  # two contacts in one step: the second keeps its memory
        status, r = run(problem, r)
        if not isinstance(status, Switch):
            return status, problem, r
        if on_switch is not None:
            on_switch(status.kind, problem, r)
        kinds.append(f"{status.kind} {describe(status.what)}")
        c, r, previous = status.constraints, status.r, status.geometry
    raise SolverError("steady state", None, f"contact switched {max_switches} times: {', '.join(kinds[-6:])}")


def describe(what) -> str:
    """A hold in words, with 1-based particle numbers."""
    if what == PAIR:
        return "pair (i = 1, N/2 + 1)"
    return f"{what.kind} {tuple(s + 1 for s in what.sites)}"

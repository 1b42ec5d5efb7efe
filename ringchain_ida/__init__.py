"""ringchain_ida: the ring-chain membrane model of Sakaguchi & Maeyama, solved with SUNDIALS.

    >>> from ringchain_ida import PlanarChain, steady_state
    >>> s = steady_state(PlanarChain(N=1000, K=64, P=0.01, F=1.0))
    >>> s.X, s.residual

Models are classes with one interface (``ringchain_ida.model.base``): ``PlanarChain``,
``TwistChain`` (and any registered kind, ``make_model(kind, **params)``).
"""

from importlib.metadata import PackageNotFoundError, version

from .model import MODELS, Model, ParameterError, PlanarChain, RingChain, TwistChain, make_model, register, ring_chain
from .model.dofs import DofMap
from .model.geometry import circle
from .model.problem import Constraints, Problem
from .solvers.errors import SolverError
from .solvers.options import SolverOptions
from .solvers.steady import SteadySolver, SteadyState, steady_state

try:
    __version__ = version("ringchain_ida")
except PackageNotFoundError:  # pragma: no cover - source tree without install
    __version__ = "0.0.0+src"

__all__ = [
    "MODELS",
    "Constraints",
    "DofMap",
    "Model",
    "ParameterError",
    "PlanarChain",
    "Problem",
    "RingChain",
    "SolverError",
    "SolverOptions",
    "SteadySolver",
    "SteadyState",
    "TwistChain",
    "circle",
    "make_model",
    "register",
    "ring_chain",
    "steady_state",
    "__version__",
]

"""ringchain_ida: the ring-chain membrane model of Sakaguchi & Maeyama, solved with SUNDIALS.

    >>> from ringchain_ida import RingChain, steady_state
    >>> s = steady_state(RingChain(N=1000, K=64, P=0.01, F=1.0))
    >>> s.X, s.residual
"""

from importlib.metadata import PackageNotFoundError, version

from .model.dofs import DofMap
from .model.forces import forces, jacobian_blocks
from .model.geometry import circle
from .model.params import ParameterError, RingChain
from .model.problem import Constraints, Problem
from .solvers.errors import SolverError
from .solvers.steady import SteadySolver, SteadyState, steady_state

try:
    __version__ = version("ringchain_ida")
except PackageNotFoundError:  # pragma: no cover - source tree without install
    __version__ = "0.0.0+src"

__all__ = [
    "Constraints", "DofMap", "ParameterError", "Problem", "RingChain", "SolverError",
    "SteadySolver", "SteadyState", "circle", "forces", "jacobian_blocks", "steady_state",
    "__version__",
]

"""ringchain_ida: the ring-chain membrane model of Sakaguchi & Maeyama, solved with SUNDIALS.

    >>> from ringchain_ida import PlanarChain, steady_state
    >>> s = steady_state(PlanarChain(N=1000, K=64, P=0.01, F=1.0))
    >>> s.X, s.residual

Models are classes with one interface (``ringchain_ida.model.base``): ``PlanarChain``,
``TwistChain`` (and any registered kind, ``make_model(kind, **params)``).
"""

import importlib
from typing import Any

__version__ = "0.1.0"
"""The package's version: the one source (pyproject.toml reads it), so importing needs no importlib.metadata."""

# The public names and their modules, imported on first use (PEP 562): ``import ringchain_ida`` loads no
# numpy, so ``python -m ringchain_ida`` can set the BLAS thread defaults before numpy starts (``__main__``).
_API = {
    "MODELS": ".model",
    "Model": ".model",
    "ParameterError": ".model",
    "PlanarChain": ".model",
    "RingChain": ".model",
    "TwistChain": ".model",
    "make_model": ".model",
    "register": ".model",
    "ring_chain": ".model",
    "DofMap": ".model.dofs",
    "circle": ".model.geometry",
    "Constraints": ".model.problem",
    "Problem": ".model.problem",
    "SolverError": ".solvers.errors",
    "SolverOptions": ".solvers.options",
    "SteadySolver": ".solvers.steady",
    "SteadyState": ".solvers.steady",
    "steady_state": ".solvers.steady",
}


def __getattr__(name: str) -> Any:
    if name not in _API:
        raise AttributeError(f"module 'ringchain_ida' has no attribute {name!r}")
    value = getattr(importlib.import_module(_API[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))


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

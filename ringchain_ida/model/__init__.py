"""Models: the interface (``base``), the single chain (``chain``) and one module per model kind.

Each model module registers its class (``@register``); importing it here is the one registry line.
"""

from . import bilayer  # noqa: F401  (registers the bilayer kind)
from .base import MODELS, Model, ParameterError, make_model, register
from .bilayer import BilayerChain
from .chain import RingChain
from .planar import PlanarChain
from .twist import TwistChain


def ring_chain(twist: bool = False, **params) -> RingChain:
    """The single ring chain: ``TwistChain`` if ``twist`` else ``PlanarChain`` (a convenience)."""
    return (TwistChain if twist else PlanarChain)(**params)


__all__ = [
    "MODELS",
    "BilayerChain",
    "Model",
    "ParameterError",
    "PlanarChain",
    "RingChain",
    "TwistChain",
    "make_model",
    "register",
    "ring_chain",
]

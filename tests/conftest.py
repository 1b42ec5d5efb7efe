"""Shared fixtures for the model and solver tests.

The N = 1000, F = 1.0 constricted one-cell state (K'' = 0) is used by both the
steady-state and the stability tests, so it is solved once per session.
"""

from __future__ import annotations

import numpy as np
import pytest

from ringchain_ida.model import RingChain, ring_chain
from ringchain_ida.solvers.steady import steady_state


@pytest.fixture(scope="session")
def paper_model_f1() -> RingChain:
    """The paper's parameters (Fig. 2b): N = 1000, K = 64, P = 0.01, with F = 1.0."""
    return ring_chain(N=1000, K=64.0, P=0.01, F=1.0)


@pytest.fixture(scope="session")
def f1_state(paper_model_f1):
    """The symmetric steady state at F = 1.0 reached from the circle (CVODE + KINSOL)."""
    return steady_state(paper_model_f1)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)

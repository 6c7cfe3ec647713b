"""Shared fixtures of plumb's Python tests."""

import importlib.util

import numpy as np
import pytest

HAVE_CONTROL = importlib.util.find_spec("control") is not None
HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None
HAVE_SCIPY = importlib.util.find_spec("scipy") is not None

needs_control = pytest.mark.skipif(not HAVE_CONTROL, reason="python-control not installed")
needs_slycot = pytest.mark.skipif(not (HAVE_CONTROL and HAVE_SLYCOT), reason="slycot not installed")
needs_scipy = pytest.mark.skipif(not HAVE_SCIPY, reason="scipy not installed")


def sigma_max_sweep(sys, w):
    """max over the grid w of sigma_max(C (jw I - A)^-1 B + D), by numpy: an independent lower
    bound on the H-infinity norm."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    best = 0.0
    for wi in w:
        g = C @ np.linalg.solve(1j * wi * np.eye(n) - A, B) + D
        best = max(best, np.linalg.svd(g, compute_uv=False)[0])
    return best


@pytest.fixture(scope="session")
def seed_plant():
    import plumb

    return plumb.synchronised_plant()

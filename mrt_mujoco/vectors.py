"""Vector helpers for the per-step path (``np.linalg.norm`` costs microseconds a call)."""

from __future__ import annotations

import numpy as np


def norms(a: np.ndarray) -> np.ndarray:
    """Euclidean norms along the last axis."""
    return np.sqrt(np.einsum("...i,...i->...", a, a))


def clip_norms(a: np.ndarray, limit: float) -> np.ndarray:
    """``a`` with every vector (last axis) longer than ``limit`` scaled down to it."""
    n = norms(a)[..., None]
    return a * np.minimum(1.0, limit / np.maximum(n, 1e-300))

"""docs/spec.md §6's ordinal classes: one formula for the model (targets) and the training data (pairs).

    class = clamp(floor((value - lo) / width), 0, K - 1), computed in float64

value in rad (rotation, lo -5.6°, width 0.1°, K 112) or m (translation, lo 0, width 0.01 m, K 270).
numpy only, so that the cache reader does not need torch; model.py wraps it for tensors.
"""
import numpy as np


def classes_from_values(values, lo: float, width: float, k: int) -> np.ndarray:
    """[...] float -> [...] int64 class indices in 0 .. K-1."""
    v = np.asarray(values, dtype=np.float64)
    return np.clip(np.floor((v - lo) / width), 0, k - 1).astype(np.int64)

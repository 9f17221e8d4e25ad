"""Entropy of a relocation distribution and the expected information gain of a question.

A relocation distribution here is, per movable object, a categorical over its candidate slots at
the question's horizon (the current slot meaning "stays"); objects are treated as independent, so
its entropy is the sum of theirs. Bits, so that an object question is worth at most 1.
"""

from __future__ import annotations

import numpy as np


def entropy(dist: np.ndarray) -> np.ndarray:
    """Σ over the last two axes (objects, slots) of -p log2 p: (..., M, S) -> (...)."""
    p = np.clip(np.asarray(dist, dtype=np.float64), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(p > 0, -p * np.log2(p), 0.0)
    return h.sum(axis=(-1, -2))


def expected_gain(h_prior: float, p_answer: np.ndarray, h_posterior: np.ndarray) -> float:
    """Σ_u p(u) (H(p) − H(p | u)). Answers the caller did not condition on (probability mass
    missing from p_answer) are taken to leave the entropy as it is."""
    p_answer = np.asarray(p_answer, dtype=np.float64)
    return float(np.sum(p_answer * (h_prior - np.asarray(h_posterior, dtype=np.float64))))

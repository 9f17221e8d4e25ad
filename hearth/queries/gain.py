"""Entropy of a relocation distribution and the expected information gain of a question.

A relocation distribution here is, per movable object, a categorical over its candidate slots at
the question's horizon (the current slot meaning "stays"); objects are treated as independent, so
its entropy is the sum of theirs, in bits.

The gain is Σ_u p(u) (H(p̄) − H(p | u)) with p̄ = Σ_u p(u) p(· | u), the belief the answers
average back to: the mutual information of the answer and each object's relocation, summed over
the objects (each object's share is at most H(u), one bit for a yes/no answer). Under a Bayesian
update p̄ is the belief before the answer, p, and this is METHOD.md's Σ_u p(u) (H(p) − H(p | u)).
Hearth's conditioning is not exactly Bayesian (the answer blended into the latent, the other
objects' odds moved by likelihood ratios counted on training days: hearth.queries.likelihood), so
its posteriors do not average back to p; with H(p) in their place, a question whose answer is
nearly certain was valued almost as highly as an open one (2.9 against 3.1 bits on the asked
questions of the four scored blocks), though its answer improved the predictions a third as much.
"""

from __future__ import annotations

import numpy as np


def entropy(dist: np.ndarray) -> np.ndarray:
    """Σ over the last two axes (objects, slots) of -p log2 p: (..., M, S) -> (...)."""
    p = np.clip(np.asarray(dist, dtype=np.float64), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(p > 0, -p * np.log2(p), 0.0)
    return h.sum(axis=(-1, -2))


def expected_gain(prior: np.ndarray, p_answer, posteriors) -> float:
    """Σ_u p(u) (H(p̄) − H(p | u)), p̄ = Σ_u p(u) p(· | u), for `prior` (M, S) and one (M, S)
    posterior per answer in `p_answer`. Answers the caller did not condition on (probability mass
    missing from p_answer) are taken to leave the belief as it is (`prior`)."""
    w = np.asarray(p_answer, dtype=np.float64)
    dists = np.concatenate([np.asarray(posteriors, dtype=np.float64).reshape((len(w),) + np.shape(prior)),
                            np.asarray(prior, dtype=np.float64)[None]])
    w = np.append(w, max(0.0, 1.0 - w.sum()))
    mean = np.tensordot(w, dists, axes=1)
    return float(entropy(mean) - w @ entropy(dists))

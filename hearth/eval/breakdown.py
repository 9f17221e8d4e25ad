"""Breakdowns of the counts: by consistency group (EVALUATION.md), by activity, by object.

Counts are kept as one tensor C[A, W, M, 3] per household (true activity at the reference ×
window × movable object × [TP, FP, FN]); every breakdown is a sum over some of its axes.
"""

from __future__ import annotations

import numpy as np

from hearth.data import Day, Household

GROUPS = ("consistent", "moderate", "inconsistent", "never_moved")
CONSISTENT_BELOW, INCONSISTENT_ABOVE = 0.5, 1.0  # hours of start-time standard deviation


def object_consistency(household: Household, train_days: list[Day],
                       rule: str = "least_consistent") -> tuple[np.ndarray, np.ndarray]:
    """(group index per movable object, σ hours per object; nan if it never moves during a rated activity).

    An object belongs to the activities during which it moves on training days (a move between
    ticks k-1 and k happens during activity[k-1]) and takes the least consistent (largest σ) of
    them (EVALUATION.md). rule="most_frequent" instead takes the activity it moves during most
    often (on HOMER+ this gives a split nearer the paper's 39/31/30 % of moves). Labels without a
    σ (idle, unknown) are ignored.
    """
    if rule not in ("least_consistent", "most_frequent"):
        raise ValueError(f"unknown consistency rule {rule!r}")
    M = len(household.movable)
    sigma_of = np.full(len(household.activities), np.nan)
    for a, s in household.activity_stdev_hours.items():
        if a in household.activity_index:
            sigma_of[household.activity_index[a]] = s
    moves = np.zeros((M, len(household.activities)))  # moves of each object during each activity
    for day in train_days:
        loc = day.location[:, household.movable]
        k, m = np.nonzero(loc[1:] != loc[:-1])  # move between tick k and k+1, during activity[k]
        np.add.at(moves, (m, day.activity[k]), 1)
    moves[:, np.isnan(sigma_of)] = 0
    rated = moves.sum(axis=1) > 0
    if rule == "least_consistent":
        chosen = np.where(moves > 0, sigma_of[None, :], -np.inf).max(axis=1)
    else:
        chosen = sigma_of[moves.argmax(axis=1)]
    sigma = np.where(rated, chosen, np.nan)
    group = np.full(M, GROUPS.index("never_moved"))
    with np.errstate(invalid="ignore"):
        group[sigma < CONSISTENT_BELOW] = GROUPS.index("consistent")
        group[(sigma >= CONSISTENT_BELOW) & (sigma <= INCONSISTENT_ABOVE)] = GROUPS.index("moderate")
        group[sigma > INCONSISTENT_ABOVE] = GROUPS.index("inconsistent")
    return group, sigma


def by_group(C: np.ndarray, group: np.ndarray) -> dict[str, np.ndarray]:
    """{group name: (W, 3) counts} from C[A, W, M, 3]."""
    per_object = C.sum(axis=0)  # (W, M, 3)
    return {g: per_object[:, group == i].sum(axis=1) for i, g in enumerate(GROUPS)}


def by_activity(C: np.ndarray, household: Household) -> dict[str, np.ndarray]:
    """{activity at the reference: (W, 3)} for activities that occur."""
    per = C.sum(axis=2)  # (A, W, 3)
    return {household.activities[a]: per[a] for a in range(len(per)) if per[a].any()}


def by_object(C: np.ndarray, household: Household) -> dict[str, np.ndarray]:
    """{object name: (W, 3)} for every movable object."""
    per = C.sum(axis=0)  # (W, M, 3)
    return {name: per[:, m] for m, name in enumerate(household.names(household.movable))}

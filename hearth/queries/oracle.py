"""The oracle of EVALUATION.md: answers from the ground truth of the same day (scoring only)."""

from __future__ import annotations

from hearth.data import Day, Household

from .questions import HORIZON, NO_NEW_ACTIVITY, OBJECT


def oracle_answer(household: Household, day: Day, ref: int, kind: str, about: str | None = None) -> str:
    """Activity: the first label in activity[r … r+2] that is neither idle nor activity[r-1], else
    "none". Object: "yes" iff its location at some tick r+1 … r+3 differs from location[r]."""
    if kind == OBJECT:
        node = household.node_index[about]
        loc = day.location[:, node]
        return "yes" if any(loc[ref + k] != loc[ref] for k in range(1, HORIZON + 1)) else "no"
    idle = household.activity_index.get("idle")
    prev = day.activity[ref - 1] if ref > 0 else None
    for a in day.activity[ref:ref + HORIZON]:
        if a != idle and a != prev:
            return household.activities[int(a)]
    return NO_NEW_ACTIVITY

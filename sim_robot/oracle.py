"""Answers to the resident's questions, from the day's plan (EVALUATION.md, queries section).

The resident answers from what they intend to do (the day's rows), not from the world: a robot
that has already fetched the bowl does not change whether they will use it.
"""

from __future__ import annotations

from hearth.data import IDLE, Day, Household

NO_NEW_ACTIVITY = None


def next_activity(day: Day, household: Household, r: int) -> str | None:
    """"What will you do next?" at reference tick r: the first label in activity[r … r+2] that is
    neither idle nor activity[r-1]; None for "no new activity"."""
    prev = day.activity[r - 1] if r >= 1 else None
    for k in range(r, min(r + 3, day.n_ticks)):
        a = int(day.activity[k])
        if household.activities[a] != IDLE and a != prev:
            return household.activities[a]
    return NO_NEW_ACTIVITY


def will_use(day: Day, obj: int, r: int, window: int = 3) -> bool:
    """"Will you use obj in the next 30 minutes?": yes iff its location at some tick r+1 … r+window
    differs from its location at r."""
    now = day.location[r][obj]
    return any(day.location[k][obj] != now for k in range(r + 1, min(r + window + 1, day.n_ticks)))

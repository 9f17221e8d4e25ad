"""Activity availability (EVALUATION.md): each observed label becomes `unknown` with prob. 1 - p/100.

The generator is seeded by (seed, stream, household, day), so a day is masked the same way whatever
order days are scored in, and the masks are nested: a label hidden at p % is hidden at every lower
p too (one uniform draw per tick, hidden when draw >= p/100). `stream` keeps the training days'
masks independent of the test days' (the release numbers both 000…).
"""

from __future__ import annotations

import zlib

import numpy as np

from hearth.data import Day, Household

AVAILABILITIES = (0, 25, 50, 75, 100)


def _generator(seed: int, stream: str, household: str, day: str) -> np.random.Generator:
    key = [int(seed), zlib.crc32(stream.encode()), zlib.crc32(household.encode()), zlib.crc32(day.encode())]
    return np.random.default_rng(key)


def mask_day(household: Household, day: Day, availability: float, seed: int = 0, stream: str = "test") -> Day:
    """The day as a predictor sees it at `availability` % (location untouched)."""
    if not 0 <= availability <= 100:
        raise ValueError(f"availability must be in 0…100 %, got {availability}")
    draw = _generator(seed, stream, household.name, day.name).random(day.n_ticks)
    hidden = draw >= availability / 100.0
    return day.with_activity(np.where(hidden, household.unknown_id, day.activity))


def mask_days(household: Household, days: list[Day], availability: float, seed: int = 0,
              stream: str = "test") -> list[Day]:
    return [mask_day(household, d, availability, seed, stream) for d in days]

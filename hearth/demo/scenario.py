"""Which household and which days a demo lives: observation days (learnt from) and assistance days
(lived in the simulated home with the robot helping), each on its own calendar date.

- `builtin`: Hearth's own household; days are drawn by the routine generator (hearth.data.generator)
  with the demo's seed: days 0..N-1 are observed, days N..N+M-1 are lived in the simulator, which
  draws the same days from the same seed (`hearth run sim --household builtin --day K --seed S`).
- `A`, `B`, `C`: HOMER+ households from the data folder: the first N training days (000-059) are
  observed, the validation days 060-064 are lived (never observed).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from pathlib import Path

from hearth.data import DataError, Day, Household, load_days, load_household

HOMER_HOUSEHOLDS = ("A", "B", "C")
HOMER_TRAIN_DAYS = 60  # day_000 … day_059 train, day_060 … day_064 validate (shared/homer_plus README)
FIRST_DATE = "2026-01-05"


class ScenarioError(ValueError):
    """A household or day count the demo cannot use; the message says what would work."""


@dataclass(frozen=True)
class DemoDay:
    phase: str  # "observe" or "assist"
    sim_day: str  # what `hearth run sim --day` takes: a generated day's index or a HOMER+ day name
    date: str  # ISO calendar date it is lived on (household stamps are ns since the epoch)
    day: Day  # the resident's plan: activity and where every object is, per 10-minute tick

    @property
    def label(self) -> str:
        return f"day {self.day.name} ({self.date})"

    @property
    def epoch_day(self) -> int:
        """Days since 1970-01-01: the day number the services derive from household stamps."""
        return (dt.date.fromisoformat(self.date) - dt.date(1970, 1, 1)).days


@dataclass(frozen=True)
class Scenario:
    name: str  # "builtin", "A", "B" or "C"
    household: Household
    household_dir: Path  # folder with household.json: the vocabulary every service is given
    sim_household: str  # `hearth run sim --household`: "builtin" or the HOMER+ folder
    seed: int
    observe: tuple[DemoDay, ...]
    assist: tuple[DemoDay, ...]


def _dates(first: str, n: int, offset: int = 0) -> list[str]:
    d0 = dt.date.fromisoformat(first)
    return [(d0 + dt.timedelta(days=offset + i)).isoformat() for i in range(n)]


def build(household: str, observe_days: int, assist_days: int, *, seed: int = 0,
          data_root: str | Path = "../shared/homer_plus", out: str | Path = "demo_out",
          first_date: str = FIRST_DATE) -> Scenario:
    """The scenario of one demo run; for `builtin` the household (and its observed days, in the
    HOMER+ format) is written to `out/household/` so that the services can read its vocabulary."""
    if observe_days < 1:
        raise ScenarioError(f"--observe-days must be at least 1 (the predictor needs a day to learn from), got {observe_days}")
    if assist_days < 1:
        raise ScenarioError(f"--assist-days must be at least 1, got {assist_days}")
    if household == "builtin":
        return _builtin(observe_days, assist_days, seed, Path(out), first_date)
    if household.upper() in HOMER_HOUSEHOLDS:
        return _homer(household.upper(), observe_days, assist_days, seed, Path(data_root), first_date)
    raise ScenarioError(f"unknown household {household!r}: use builtin or one of {', '.join(HOMER_HOUSEHOLDS)}")


def _builtin(n_obs: int, n_assist: int, seed: int, out: Path, first_date: str) -> Scenario:
    from hearth.data.generator import RoutineGenerator, load_definition, start_time_stats, write_folder

    definition = load_definition()
    gen = RoutineGenerator(definition, seed=seed)
    days = [gen.day(k).day for k in range(n_obs + n_assist)]
    household = start_time_stats(definition.household, days[:n_obs])
    folder = write_folder(out / "household", household, days[:n_obs])
    dates = _dates(first_date, n_obs + n_assist)
    observe = tuple(DemoDay("observe", str(k), dates[k], days[k]) for k in range(n_obs))
    assist = tuple(DemoDay("assist", str(k), dates[k], days[k]) for k in range(n_obs, n_obs + n_assist))
    return Scenario("builtin", household, folder, "builtin", seed, observe, assist)


def _homer(name: str, n_obs: int, n_assist: int, seed: int, root: Path, first_date: str) -> Scenario:
    folder = root / f"household{name}"
    if not (folder / "household.json").is_file():
        raise ScenarioError(f"HOMER+ household {name}: no {folder}/household.json (pass --data DIR, the folder "
                            f"that holds householdA/B/C)")
    try:
        household = load_household(folder)
        days = load_days(folder, household)
    except DataError as e:
        raise ScenarioError(f"HOMER+ household {name}: {e}") from None
    train, held_out = days[:HOMER_TRAIN_DAYS], days[HOMER_TRAIN_DAYS:]
    if n_obs > len(train):
        raise ScenarioError(f"household {name} has {len(train)} training days to observe, asked for {n_obs}")
    if n_assist > len(held_out):
        raise ScenarioError(f"household {name} has {len(held_out)} held-out days (day_060…) to live, "
                            f"asked for {n_assist}")
    # The observed days are the most recent training days, lived just before the assistance days.
    observed = train[len(train) - n_obs:]
    dates = _dates(first_date, n_obs + n_assist)
    observe = tuple(DemoDay("observe", d.name, dates[i], d) for i, d in enumerate(observed))
    assist = tuple(DemoDay("assist", d.name, dates[n_obs + i], d) for i, d in enumerate(held_out[:n_assist]))
    return Scenario(name, household, folder, str(folder), seed, observe, assist)

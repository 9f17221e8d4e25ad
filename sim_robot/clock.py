"""The household clock: household time runs faster than wall time; every output is stamped with it.

Household time is kept as seconds since the household's midnight (06:00 = 21600 s). `stamp_ns`
puts it on a calendar: nanoseconds since the Unix epoch at `date` (one date per simulated day),
so that recordings of successive days sort and replay in order.
"""

from __future__ import annotations

import datetime as dt
import time
from dataclasses import dataclass


@dataclass
class ClockConfig:
    date: str = "2026-01-05"  # calendar date of the simulated day (UTC midnight is its 00:00)
    start_minute: int = 360  # the day starts at 06:00 ...
    end_minute: int = 1440  # ... and ends at 24:00
    speed: float | None = None  # household seconds per wall second; None = as fast as it computes


class HouseholdClock:
    def __init__(self, config: ClockConfig | None = None):
        self.config = config or ClockConfig()
        d = dt.date.fromisoformat(self.config.date)
        self.base_ns = int(dt.datetime(d.year, d.month, d.day, tzinfo=dt.timezone.utc).timestamp()) * 1_000_000_000
        self.seconds = self.config.start_minute * 60.0
        self._wall0 = time.monotonic()
        self._sim0 = self.seconds

    @property
    def end_seconds(self) -> float:
        return self.config.end_minute * 60.0

    @property
    def minute(self) -> float:
        return self.seconds / 60.0

    @property
    def stamp_ns(self) -> int:
        return self.base_ns + int(round(self.seconds * 1e9))

    def stamp_at(self, seconds: float) -> int:
        return self.base_ns + int(round(seconds * 1e9))

    def tick(self, dt_minutes: int = 10) -> int:
        """Index of the 10-minute tick now in progress (0 at 06:00)."""
        return int((self.seconds / 60.0 - self.config.start_minute) // dt_minutes)

    @property
    def done(self) -> bool:
        return self.seconds >= self.end_seconds - 1e-9

    def advance(self, dt_s: float) -> None:
        """Move household time on by dt_s; when paced, wait until wall time has caught up."""
        self.seconds = min(self.seconds + dt_s, self.end_seconds)
        if self.config.speed:
            due = self._wall0 + (self.seconds - self._sim0) / self.config.speed
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)

    def hhmm(self) -> str:
        m = int(self.minute)
        return f"{m // 60:02d}:{m % 60:02d}"

"""activity: raw recogniser labels in, one household activity label per tick out (see README.md)."""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

from hearth.bus import keys
from hearth.msgs import ActivityObservation, Clock, RawActivityLabel
from hearth.runtime import ConfigError, Service, ServiceConfig, option, resolve_path

from services.activity.logic import UNKNOWN, ActivityLogic, VocabularyMapper, build_smoother


@dataclass
class ActivityConfig(ServiceConfig):
    household: str = option("../shared/homer_plus/householdA",
                            "HOMER+ household folder (or its household.json) giving the activity vocabulary")
    vocabulary: list[str] = option([], "activity labels; when set, used instead of the household's")
    aliases: dict[str, str] = option({}, 'recogniser text -> label, e.g. {"tv": "watching_tv"}')
    smoother: str = option("confident", "flicker filter: confident (a confidently recognised change at once, "
                                        "else the majority of the window), majority or passthrough")
    window: int = option(3, "ticks in the majority window")
    switch_share: float = option(0.5, "confident: vote share a tick's label needs to be published at once")
    switch_support: float = option(0.5, "confident: summed raw confidence behind it needed too")
    min_confidence: float = option(0.2, "raw labels below this confidence are ignored")
    clock_source: str = option("sim", "service whose hearth/<home>/<it>/clock drives the ticks")


def _vocabulary(config: ActivityConfig) -> list[str]:
    if config.vocabulary:
        return list(config.vocabulary)
    from hearth.data import DataError, load_household

    path = resolve_path(config.household)
    try:
        household = load_household(path.parent if path.name == "household.json" else path)
    except DataError as e:
        raise ConfigError(f"activity vocabulary: {e} (set household or vocabulary)") from None
    return list(household.activities)


class ActivityService(Service):
    """Maps raw recogniser labels to the household vocabulary and smooths them, one label per tick."""

    name = "activity"
    Config = ActivityConfig

    def __init__(self, bus, config: ActivityConfig):
        super().__init__(bus, config)
        try:
            self.logic = ActivityLogic(VocabularyMapper(_vocabulary(config), config.aliases),
                                       build_smoother(config.smoother, window=config.window,
                                                      switch_share=config.switch_share,
                                                      switch_support=config.switch_support),
                                       config.min_confidence)
        except ValueError as e:
            raise ConfigError(f"activity: {e}") from None
        self._lock = threading.Lock()  # raw labels and clock ticks may arrive on different threads

    def start(self) -> None:
        self.publisher = self.bus.publisher(keys.activity_label(self.home), ActivityObservation)
        self.bus.subscribe(keys.raw_activity_any(self.home), RawActivityLabel, self.on_raw)
        self.bus.subscribe(keys.clock(self.home, self.config.clock_source), Clock, self.on_clock)

    def on_raw(self, key: str, msg: RawActivityLabel) -> None:
        recogniser = key.split("/")[2]  # hearth/<home>/<recogniser>/raw_activity
        with self._lock:
            self.logic.observe(msg.label, msg.confidence, recogniser, int(msg.header.stamp_ns))
            self.counters.update(self.logic.counts)
            self.logic.counts.clear()

    def on_clock(self, key: str, clock: Clock) -> None:
        """The clock of tick k ends tick k-1's interval: publish tick k-1's label (what the resident did
        in the 10 minutes that just ended, from the raw labels stamped in them). Tick 0 starts a day."""
        stamp = int(clock.header.stamp_ns)
        with self._lock:
            if clock.tick <= 0:
                self.logic.new_day(stamp or None)
                out = None
            else:
                out = self.logic.tick(stamp or None)
            self.counters.update(self.logic.counts)
            self.logic.counts.clear()
        if out is None:
            return
        self.publisher.put(ActivityObservation(header=self.header(clock.header.stamp_ns), label=out.label,
                                               confidence=out.confidence, source=out.source, tick=clock.tick - 1))
        self.counters["labels_published"] += 1

    def detail(self) -> str:
        return f"smoother={self.config.smoother} vocabulary={len(self.logic.mapper.vocabulary)} labels"


SERVICE = ActivityService

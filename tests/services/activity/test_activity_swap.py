"""Three implementations of the activity contract (smoother = passthrough / majority / confident) swap by config:
the same recogniser, clock and consumer code run against either, unchanged. In memory here;
through a real router with `hearth run activity` processes in tests/integration."""

import time

import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import ActivityObservation, Clock, RawActivityLabel
from hearth.runtime import ConfigError, ServiceRunner, load

from services.activity.service import ActivityService

VOCAB = ["unknown", "breakfast", "watching_tv", "reading", "nap"]
# What two recognisers say per tick: "Watching TV" with a one-tick "nap" blip, then a real change;
# "TV" and "Juggling" are not in the vocabulary.
SCRIPT = [("Watching TV", "TV"), ("watching tv", None), ("Nap", "nap"), ("Watching TV", None),
          ("watching_tv", "TV"), ("Reading", "reading"), ("reading", None), ("reading", "reading"),
          (None, None), ("Juggling", None)]


def drive(bus, home: str) -> list[ActivityObservation]:
    """The recogniser + clock + consumer side of the contract; knows nothing of the implementation."""
    out = []
    bus.subscribe(keys.activity_label(home), ActivityObservation, lambda k, m: out.append(m))
    drive_publish(bus, home)
    return out


TICK_NS = 600_000_000_000
DAY0_NS = 20_000 * 1440 * 60_000_000_000  # a household day's midnight; tick k is 06:00 + k * 10 min


def tick_ns(k: int) -> int:
    return DAY0_NS + 360 * 60_000_000_000 + k * TICK_NS


def drive_publish(bus, home: str) -> None:
    """Clock of tick 0 (the day starts), then per tick k: the raw labels stamped inside its
    interval, and the clock of tick k+1, which closes it."""
    bus.publish(keys.clock(home), Clock(header={"stamp_ns": tick_ns(0)}, tick=0))
    for tick, (cam, wear) in enumerate(SCRIPT):
        if cam:
            bus.publish(keys.raw_activity(home, "cam"), RawActivityLabel(
                header={"stamp_ns": tick_ns(tick) + 60_000_000_000}, label=cam, confidence=0.9))
        if wear:
            bus.publish(keys.raw_activity(home, "wear"), RawActivityLabel(
                header={"stamp_ns": tick_ns(tick) + 300_000_000_000}, label=wear, confidence=0.6))
        bus.publish(keys.clock(home), Clock(header={"stamp_ns": tick_ns(tick + 1)}, tick=tick + 1))


def check_contract(out: list[ActivityObservation], home: str) -> None:
    assert [m.tick for m in out] == list(range(len(SCRIPT)))  # one label per tick, in order
    for m in out:
        assert m.label in VOCAB
        assert 0.0 <= m.confidence <= 1.0
        assert m.header.source == "activity" and m.header.home_id == home
        assert m.header.stamp_ns == tick_ns(m.tick + 1)  # published at the clock that closes the tick


def run(smoother: str):
    net, home = InMemoryNetwork(), "flat"
    flags = {"home": home, "vocabulary": VOCAB, "smoother": smoother}
    cfg = load(ActivityService.Config, "activity", env={}, flags=flags)
    runner = ServiceRunner(ActivityService, cfg, InMemoryBus(home, "activity", net))
    runner.start()
    try:
        out = drive(InMemoryBus(home, "sim", net), home)
        check_contract(out, home)
        return [m.label for m in out], runner.health()
    finally:
        runner.stop()


@pytest.mark.parametrize("smoother", ["passthrough", "majority", "confident"])
def test_each_implementation_meets_the_contract(smoother):
    labels, health = run(smoother)
    assert health.counters["labels_published"] == len(SCRIPT)
    assert health.counters["raw_unmapped"] == 3 and health.counters["ticks_silent"] == 1


PASSTHROUGH = ["watching_tv", "watching_tv", "nap", "watching_tv", "watching_tv", "reading", "reading",
               "reading", "unknown", "unknown"]
MAJORITY = ["watching_tv", "watching_tv", "watching_tv", "watching_tv", "watching_tv", "watching_tv",
            "reading", "reading", "reading", "unknown"]

# both recognisers sure of "nap" (0.9 + 0.6): a confident change, published on its own tick; silence
# holds the label (the majority of the last 3 ticks), an unmapped label ("Juggling") does not
CONFIDENT = ["watching_tv", "watching_tv", "nap", "watching_tv", "watching_tv", "reading", "reading",
             "reading", "reading", "unknown"]


def test_swapping_changes_behaviour_not_wiring():
    assert run("passthrough")[0] == PASSTHROUGH
    assert run("majority")[0] == MAJORITY
    assert run("confident")[0] == CONFIDENT


@pytest.mark.parametrize("smoother, expected", [("passthrough", PASSTHROUGH), ("majority", MAJORITY),
                                                ("confident", CONFIDENT)])
def test_swap_through_a_real_router(zenoh_router, hearth_process, smoother, expected):
    """The same, with the service as its own process (`hearth run activity`) behind a real router."""
    from hearth.bus import ZenohBus

    home = f"swap-{smoother}"
    svc = hearth_process(["run", "activity", "--router", zenoh_router.endpoint, "--home", home,
                          "--smoother", smoother, "--vocabulary", ",".join(VOCAB), "--health-period-s", "0.2"])
    svc.wait_for("activity ready")
    with ZenohBus(home, "sim", router=zenoh_router.endpoint) as bus:
        out = []
        bus.subscribe(keys.activity_label(home), ActivityObservation, lambda k, m: out.append(m))
        for key, t in ((keys.raw_activity(home, "cam"), RawActivityLabel), (keys.raw_activity(home, "wear"),
                       RawActivityLabel), (keys.clock(home), Clock)):
            assert bus.publisher(key, t).wait_for_subscribers(10)
        time.sleep(0.2)  # our subscription has to reach the service too (no matching API for that side)
        drive_publish(bus, home)
        deadline = time.monotonic() + 10
        while len(out) < len(SCRIPT) and time.monotonic() < deadline:
            time.sleep(0.02)
    check_contract(out, home)
    assert [m.label for m in out] == expected
    assert svc.stop() == 0 and "activity stopping" in svc.output


def test_bad_config_is_a_clear_error():
    cfg = load(ActivityService.Config, "activity", env={}, flags={"vocabulary": VOCAB, "smoother": "median"})
    with pytest.raises(ConfigError, match="unknown smoother 'median'"):
        ActivityService(InMemoryBus("h", "activity"), cfg)
    cfg = load(ActivityService.Config, "activity", env={}, flags={"household": "/nonexistent/household"})
    with pytest.raises(ConfigError, match="not found.*set household or vocabulary"):
        ActivityService(InMemoryBus("h", "activity"), cfg)

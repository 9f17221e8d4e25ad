"""The hub-cloud link cut and restored, through real routers: a LinkProxy stands for the WAN.

Hub-side publishers keep a cache (ZenohBus(cache=N)); cloud-side subscribers recover gaps
(ZenohBus(recover=True)). What was published during the outage reaches the cloud afterwards, in
order; what the cache could not hold is counted in stats.missed and logged, never silent.
"""

import logging
import time

import pytest

from hearth.bus import ZenohBus, keys
from hearth.msgs import ActivityObservation
from hearth.runtime.processes import free_port

HOME = "lk"
pytestmark = pytest.mark.timeout(120)


@pytest.fixture
def linked(hearth_process, link_proxy):
    """(hub endpoint, cloud endpoint, proxy): a hub router linked to a cloud router through the proxy."""
    cloud_port, hub_ep = free_port(), f"tcp/127.0.0.1:{free_port()}"
    cloud = hearth_process(["router", "--config", "deploy/zenoh/cloud.json5", "--listen", f"tcp/127.0.0.1:{cloud_port}"])
    cloud.wait_for("router ready")
    link = link_proxy(cloud_port)
    hub = hearth_process(["router", "--config", "deploy/zenoh/hub.json5", "--listen", hub_ep,
                          "--connect", link.endpoint])
    hub.wait_for("router ready")
    return hub_ep, f"tcp/127.0.0.1:{cloud_port}", link


def _label(tick: int) -> ActivityObservation:
    return ActivityObservation(tick=tick, label="breakfast", confidence=1.0)


def _outage(linked, wait_until, cache: int, before: int, during: int):
    hub_ep, cloud_ep, link = linked
    with ZenohBus(HOME, "activity", router=hub_ep, cache=cache) as hub, \
            ZenohBus(HOME, "trainer", router=cloud_ep, recover=True) as cloud:
        got, link_up = [], []
        cloud.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: got.append(m.tick))
        cloud.watch_liveliness(keys.alive(HOME, "activity"), lambda k, alive: link_up.append(alive))
        hub.liveliness_token(keys.alive(HOME, "activity"))
        pub = hub.publisher(keys.activity_label(HOME), ActivityObservation)
        assert pub.wait_for_subscribers(15) and wait_until(lambda: link_up == [True], 10)
        for t in range(before):
            pub.put(_label(t))
        assert wait_until(lambda: len(got) == before, 10)
        link.cut()
        assert wait_until(lambda: link_up[-1] is False, 10), "the cloud did not notice the cut"
        for t in range(before, before + during):
            pub.put(_label(t))  # the hub goes on publishing: nothing blocks on the missing cloud
        time.sleep(0.5)
        assert len(got) == before  # nothing got through the cut link
        link.restore()
        assert wait_until(lambda: link_up[-1] is True, 20), "the link did not come back"
        wait_until(lambda: len(got) + cloud.stats.missed >= before + during, 15)
        time.sleep(1.0)  # a late duplicate would show here
        return got, cloud.stats.missed


def test_outage_is_recovered_from_the_publisher_cache(linked, wait_until):
    got, missed = _outage(linked, wait_until, cache=100, before=10, during=40)
    assert got == list(range(50)) and missed == 0


def test_outage_longer_than_the_cache_is_reported(linked, wait_until, caplog):
    with caplog.at_level(logging.WARNING, logger="hearth.bus"):
        got, missed = _outage(linked, wait_until, cache=5, before=10, during=40)
    assert got[:10] == list(range(10)) and got == sorted(got) and len(set(got)) == len(got)
    assert len(got) < 50 and missed == 50 - len(got), (got, missed)  # every loss counted
    assert any("lost" in r.getMessage() and "activity/label" in r.getMessage() for r in caplog.records)

import dataclasses
import threading
import time

import pytest

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import Clock, HealthStatus, ServiceHealth
from hearth.runtime import Service, ServiceConfig, ServiceRunner, option, run_service
from hearth.runtime import registry


@dataclasses.dataclass
class CountConfig(ServiceConfig):
    topic_source: str = option("sim", "whose clock to count")


class CountService(Service):
    """Counts clock ticks."""

    name = "count"
    Config = CountConfig

    def start(self):
        self.bus.subscribe(keys.clock(self.home, self.config.topic_source), Clock, self.on_clock)
        self.stopped = False

    def on_clock(self, key, msg):
        if msg.tick < 0:
            raise ValueError("negative tick")
        self.counters["ticks"] += 1

    def stop(self):
        self.stopped = True


@pytest.fixture
def net():
    return InMemoryNetwork()


def test_runner_lifecycle(net):
    cfg = CountConfig(home="h")
    watcher = InMemoryBus("h", "watcher", net)
    health, alive = [], []
    watcher.subscribe(keys.health_any("h"), ServiceHealth, lambda k, m: health.append(m))
    watcher.watch_liveliness(keys.alive_any("h"), lambda k, a: alive.append((k, a)))
    bus = InMemoryBus("h", "count", net)
    runner = ServiceRunner(CountService, cfg, bus)
    runner.start()
    assert health[0].status == HealthStatus.HEALTH_STATUS_STARTING
    assert alive == [("hearth/h/alive/count", True)]
    for t in (0, 1, -1):
        watcher.publish(keys.clock("h"), Clock(tick=t))
    watcher.publish_raw(keys.clock("h"), b"\xff", "hearth.v1.Clock")
    h = runner.publish_health()
    assert (h.status, h.received, h.bad_messages, h.handler_errors) == (HealthStatus.HEALTH_STATUS_DEGRADED, 3, 1, 1)
    assert h.counters["ticks"] == 2 and h.service == "count" and h.pid > 0
    assert runner.publish_health().status == HealthStatus.HEALTH_STATUS_OK  # nothing new went wrong
    runner.stop()
    assert health[-1].status == HealthStatus.HEALTH_STATUS_STOPPING
    assert alive[-1] == ("hearth/h/alive/count", False) and runner.service.stopped


def test_run_service_until_stopped(net):
    stop = threading.Event()
    watcher = InMemoryBus("h", "watcher", net)
    health = []
    watcher.subscribe(keys.health("h", "count"), ServiceHealth, lambda k, m: health.append(m.status))
    bus = InMemoryBus("h", "count", net)
    t = threading.Thread(target=run_service, args=(CountService, CountConfig(home="h", health_period_s=0.02)),
                         kwargs={"bus": bus, "stop": stop})
    t.start()
    try:
        time.sleep(0.2)
    finally:
        stop.set()
        t.join(5)
    assert not t.is_alive() and bus.closed
    assert health[0] == HealthStatus.HEALTH_STATUS_STARTING and health[-1] == HealthStatus.HEALTH_STATUS_STOPPING
    assert health.count(HealthStatus.HEALTH_STATUS_OK) >= 3


def test_registry_finds_services_by_folder():
    assert "activity" in registry.available()
    assert registry.load("activity").name == "activity"
    with pytest.raises(registry.UnknownService, match="no service 'nope'; available: .*activity"):
        registry.load("nope")
    with pytest.raises(registry.UnknownService, match="service name"):
        registry.load("../etc")
    assert registry.summary("activity").startswith("activity:")

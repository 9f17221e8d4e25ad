"""The base every service derives from, and the runner that gives it a bus, liveliness and health.

    class EchoService(Service):
        name = "echo"
        Config = EchoConfig                 # a ServiceConfig dataclass
        def start(self):                    # declare subscriptions / queryables
            self.bus.subscribe(..., self.on_msg)

    SERVICE = EchoService                   # in services/echo/service.py: `hearth run echo` finds it

The runner (`ServiceRunner`, or `run_service` for the whole lifetime) opens the bus, calls
start(), then declares the liveliness token hearth/<home>/alive/<name> (so alive means ready),
publishes ServiceHealth on hearth/<home>/<name>/health every health_period_s, and on SIGTERM /
SIGINT (or stop()) calls the service's stop(), publishes a last STOPPING health and closes the bus.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from abc import ABC, abstractmethod
from collections import Counter
from pathlib import Path
from typing import ClassVar

from hearth.bus import Bus, keys
from hearth.msgs import Header, HealthStatus, ServiceHealth
from hearth.runtime.config import ServiceConfig, describe

REPO_ROOT = Path(__file__).resolve().parents[2]


def resolve_path(path: str | Path) -> Path:
    """A relative path as given if it exists from the working directory, else from the repo root."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    return REPO_ROOT / p


class Service(ABC):
    name: ClassVar[str]
    Config: ClassVar[type[ServiceConfig]] = ServiceConfig

    def __init__(self, bus: Bus | None, config: ServiceConfig):
        """Validate the config (raise ConfigError) and build the logic; do not use the bus here:
        `hearth run` constructs the service before connecting (bad config fails fast, with no
        router needed) and hands it the bus just before start()."""
        self.bus, self.config = bus, config
        self.home = config.home
        self.log = logging.getLogger(f"hearth.{self.name}")
        self.counters: Counter[str] = Counter()  # reported in ServiceHealth.counters

    @abstractmethod
    def start(self) -> None:
        """Declare subscriptions, queryables and publishers. Called once, before liveliness."""

    def stop(self) -> None:
        """Release what start() took beyond the bus (threads, files). The bus closes afterwards."""

    def detail(self) -> str:
        """A short note for ServiceHealth.detail."""
        return ""

    def key(self, topic: str) -> str:
        """hearth/<home>/<this service>/<topic>."""
        return keys.topic(self.home, self.name, topic)

    def header(self, stamp_ns: int) -> Header:
        """A Header stamped in household time; the publisher fills seq."""
        return Header(stamp_ns=int(stamp_ns), source=self.name, home_id=self.home)


class ServiceRunner:
    """Drives one service on a bus: start, periodic health, stop. Usable in-process with InMemoryBus."""

    def __init__(self, service_cls: type[Service], config: ServiceConfig, bus: Bus,
                 service: Service | None = None):
        self.service = service or service_cls(bus, config)
        self.service.bus = bus
        self.bus, self.config, self.name = bus, config, service_cls.name
        self._started = time.monotonic()
        self._last_problems = 0
        self._token = None

    def start(self) -> None:
        self.publish_health(HealthStatus.HEALTH_STATUS_STARTING)
        self.service.start()
        self._token = self.bus.liveliness_token(keys.alive(self.config.home, self.name))
        self.service.log.info("%s ready (pid %d): %s", self.name, os.getpid(), describe(self.config))

    def health(self, status: int | None = None) -> ServiceHealth:
        stats = self.bus.stats.snapshot()
        problems = stats["bad_messages"] + stats["handler_errors"]
        if status is None:
            status = (HealthStatus.HEALTH_STATUS_DEGRADED if problems > self._last_problems
                      else HealthStatus.HEALTH_STATUS_OK)
        self._last_problems = problems
        return ServiceHealth(
            header=Header(stamp_ns=time.time_ns(), source=self.name, home_id=self.config.home),
            service=self.name, status=status, uptime_s=time.monotonic() - self._started, pid=os.getpid(),
            received=stats["received"], published=stats["published"], bad_messages=stats["bad_messages"],
            handler_errors=stats["handler_errors"],
            counters={**self.service.counters, **({"bus_missed": stats["missed"]} if stats["missed"] else {}),
                      **({"bus_queries": stats["queries"]} if stats.get("queries") else {})},
            detail=self.service.detail())

    def publish_health(self, status: int | None = None) -> ServiceHealth:
        msg = self.health(status)
        self.bus.publish(keys.health(self.config.home, self.name), msg)
        return msg

    def run_until(self, stop: threading.Event) -> None:
        """Publish health every period until `stop` is set."""
        while not stop.wait(self.config.health_period_s):
            self.publish_health()

    def stop(self) -> None:
        self.service.log.info("%s stopping", self.name)
        try:
            self.publish_health(HealthStatus.HEALTH_STATUS_STOPPING)
        finally:
            if self._token is not None:
                self._token.close()
            self.service.stop()


def run_service(service_cls: type[Service], config: ServiceConfig, *, bus: Bus | None = None,
                stop: threading.Event | None = None) -> int:
    """A service's whole life in this process; returns the exit status. Installs SIGTERM/SIGINT
    handlers (main thread only) that end it cleanly."""
    stop = stop or threading.Event()
    service = service_cls(None, config)  # config errors surface here, before any connection
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda signum, _frame: stop.set())
    if bus is None:
        from hearth.bus import ZenohBus
        bus = ZenohBus(config.home, service_cls.name, router=config.router,
                       config_file=resolve_path(config.zenoh_config), cache=config.publish_cache,
                       recover=config.recover)
    with bus:
        runner = ServiceRunner(service_cls, config, bus, service)
        runner.start()
        try:
            runner.run_until(stop)
        finally:
            runner.stop()
    return 0

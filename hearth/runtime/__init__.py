"""The service runtime: typed config, logging, liveliness, health, clean shutdown, discovery.

    # services/echo/service.py   (plus logic.py: pure code; README.md: the contract)
    @dataclass
    class EchoConfig(ServiceConfig):                 # home, router, zenoh_config, health_period_s, log_level,
                                                     # publish_cache, recover (link-outage recovery)
        gain: float = option(1.0, "what it does")    # -> --gain, HEARTH_ECHO_GAIN, `gain:` in --config FILE

    class EchoService(Service):
        name, Config = "echo", EchoConfig
        def start(self):                             # self.bus, self.config, self.home, self.counters, self.log
            self.out = self.bus.publisher(self.key("out"), Clock)
            self.bus.subscribe(keys.clock(self.home), Clock, self.on_clock)

    SERVICE = EchoService                            # `hearth run echo` finds it by this name

Tests drive a service in-process: `ServiceRunner(EchoService, EchoConfig(home="t"), InMemoryBus("t", "echo", net))`
with .start(), .publish_health(), .stop().
"""

from hearth.runtime.config import ConfigError, ServiceConfig, add_flags, flags_from, load, option
from hearth.runtime.logs import setup_logging
from hearth.runtime.service import Service, ServiceRunner, resolve_path, run_service

__all__ = ["ConfigError", "Service", "ServiceConfig", "ServiceRunner", "add_flags", "flags_from", "load",
           "option", "resolve_path", "run_service", "setup_logging"]

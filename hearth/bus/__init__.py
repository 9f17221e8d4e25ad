"""The message bus: the only part of Hearth that talks to Zenoh.

    from hearth.bus import ZenohBus, InMemoryBus, keys
    with ZenohBus(home, "myservice", router="tcp/127.0.0.1:7447") as bus:
        bus.publish(keys.topic(home, "myservice", "thing"), msg)         # declared publisher, reused
        bus.subscribe(keys.activity_label(home), ActivityObservation, on_label)   # cb(key, msg)
        bus.serve(keys.predict(home), PredictionRequest, handle)         # queryable: req -> reply
        bus.request(keys.predict(home), PredictionRequest(), Prediction, timeout=2.0)
        bus.liveliness_token(keys.alive(home, "myservice"))
        bus.watch_liveliness(keys.alive_any(home), on_change)            # cb(key, alive: bool)
        bus.alive(keys.alive_any(home))                                  # set of keys alive now

Riding out a link outage (hub-cloud): ZenohBus(..., cache=N) keeps each publisher's last N samples,
ZenohBus(..., recover=True) subscribers fetch what they missed from those caches after the link
returns and count what they cannot get back in bus.stats.missed (logged too).

Bad payloads are counted in bus.stats (bad_messages) and dropped with a log line; handler
exceptions are counted (handler_errors) and logged; neither reaches the bus thread.
"""

from hearth.bus import keys
from hearth.bus.base import Bus, BusError, BusTimeout, Handle, Publisher, RemoteError, Sample
from hearth.bus.codec import BusStats, decode, schema_of
from hearth.bus.keys import InvalidKey
from hearth.bus.memory import InMemoryBus, InMemoryNetwork

__all__ = ["Bus", "BusError", "BusStats", "BusTimeout", "Handle", "InMemoryBus", "InMemoryNetwork",
           "InvalidKey", "Publisher", "RemoteError", "Router", "Sample", "ZenohBus", "decode", "keys",
           "schema_of"]


def __getattr__(name: str):
    # zenoh loads only when a Zenoh bus or router is asked for (InMemoryBus users never pay for it).
    if name in ("ZenohBus", "Router", "load_config", "DEFAULT_ROUTER"):
        from hearth.bus import zenoh_bus
        return getattr(zenoh_bus, name)
    raise AttributeError(f"module 'hearth.bus' has no attribute {name!r}")

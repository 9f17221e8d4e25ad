"""Garbage bytes sent to a subscriber of every message type: logged and counted, never a crash."""

import logging
import time

import pytest
from google.protobuf.message import DecodeError
from hypothesis import HealthCheck, given, settings, strategies as st

from hearth.bus import InMemoryBus, InMemoryNetwork, keys
from hearth.msgs import MESSAGE_TYPES

TYPES = sorted(MESSAGE_TYPES)
# Payloads every protobuf parser must refuse: a truncated varint, a field with wire type 7,
# a length prefix longer than the payload, a group start without end.
CORRUPT = [b"\xff", b"\x0f", b"\x12\x7f\x01", b"\x0b", b"\x08\x80\x80\x80\x80\x80\x80\x80\x80\x80\x80\x01"]


def parses(msg_type, data: bytes) -> bool:
    try:
        msg_type.FromString(data)
        return True
    except DecodeError:
        return False


@pytest.fixture(scope="module")
def memory_pair():
    net = InMemoryNetwork()
    with InMemoryBus("g", "src", net) as src, InMemoryBus("g", "dst", net) as dst:
        yield src, dst


@pytest.mark.parametrize("name", TYPES)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=64))
def test_random_bytes_to_every_type_in_memory(memory_pair, name, data):
    src, dst = memory_pair
    msg_type = MESSAGE_TYPES[name]
    key = keys.topic("g", "fuzz", name.rsplit(".", 1)[1])
    got = []
    handle = dst.subscribe(key, msg_type, lambda k, m: got.append(m))
    try:
        before = dst.stats.bad_messages
        src.publish_raw(key, data, name)
        # delivered exactly when protobuf accepts the bytes; otherwise counted, and nothing raised
        assert len(got) == (1 if parses(msg_type, data) else 0)
        assert dst.stats.bad_messages - before == (0 if got else 1)
    finally:
        handle.close()


def test_corrupt_payloads_through_the_router(zenoh_router, caplog):
    from hearth.bus import ZenohBus

    with ZenohBus("g", "src", router=zenoh_router.endpoint) as src, \
            ZenohBus("g", "dst", router=zenoh_router.endpoint) as dst:
        got = {name: [] for name in TYPES}
        for name in TYPES:
            key = keys.topic("g", "fuzz", name.rsplit(".", 1)[1])
            dst.subscribe(key, MESSAGE_TYPES[name], lambda k, m, n=name: got[n].append(m))
        for name in TYPES:  # until src knows of dst's subscriptions, zenoh sends nothing
            assert src.publisher(keys.topic("g", "fuzz", name.rsplit(".", 1)[1]),
                                 MESSAGE_TYPES[name]).wait_for_subscribers(10)
        with caplog.at_level(logging.WARNING, logger="hearth.bus"):
            for name in TYPES:
                key = keys.topic("g", "fuzz", name.rsplit(".", 1)[1])
                for payload in CORRUPT:
                    src.publish_raw(key, payload, name)
                src.publish_raw(key, b"\x00" * 3, "hearth.v1.NotThisType")  # valid-looking, wrong schema
                src.publish_raw(key, MESSAGE_TYPES[name]().SerializeToString(), name)  # one good one
            expected_bad = len(TYPES) * (len(CORRUPT) + 1)
            deadline = time.monotonic() + 10
            while (dst.stats.bad_messages < expected_bad or any(len(v) < 1 for v in got.values())) \
                    and time.monotonic() < deadline:
                time.sleep(0.02)
        assert dst.stats.bad_messages == expected_bad
        assert all(len(v) == 1 for v in got.values()), {k: len(v) for k, v in got.items()}
        assert dst.stats.handler_errors == 0
        warnings = [r for r in caplog.records if "dropped bad message" in r.getMessage()]
        assert len(warnings) >= len(TYPES) and "hearth/g/fuzz/" in warnings[0].getMessage()

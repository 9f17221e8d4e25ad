"""The same behaviour from InMemoryBus and from ZenohBus through a real router process."""

import time

import pytest

from hearth.bus import BusError, BusTimeout, InMemoryBus, InMemoryNetwork, RemoteError, keys
from hearth.msgs import ActivityObservation, Clock, PredictionRequest, Prediction, RawActivityLabel

HOME = "t"


@pytest.fixture(params=["memory", "zenoh"])
def pair(request):
    """Two buses (services "a" and "b") that can reach each other."""
    if request.param == "memory":
        net = InMemoryNetwork()
        a, b = InMemoryBus(HOME, "a", net), InMemoryBus(HOME, "b", net)
    else:
        from hearth.bus import ZenohBus
        router = request.getfixturevalue("zenoh_router")
        a, b = ZenohBus(HOME, "a", router=router.endpoint), ZenohBus(HOME, "b", router=router.endpoint)
    with a, b:
        yield a, b


def test_pubsub_in_order_with_header_filled(pair, wait_until):
    a, b = pair
    got = []
    b.subscribe(keys.topic_any(HOME, "clock"), Clock, lambda k, m: got.append((k, m)))
    pub = a.publisher(keys.clock(HOME), Clock)
    assert pub.wait_for_subscribers(5)
    assert a.publisher(keys.clock(HOME), Clock) is pub  # declared once, reused
    for t in range(200):
        pub.put(Clock(tick=t))
    assert wait_until(lambda: len(got) == 200)
    assert [m.tick for _, m in got] == list(range(200))
    assert [m.header.seq for _, m in got] == list(range(1, 201))
    key, first = got[0]
    assert key == "hearth/t/sim/clock" and first.header.source == "a" and first.header.home_id == HOME
    assert a.stats.published == 200 and b.stats.received == 200


def test_order_kept_across_two_subscriptions(pair, wait_until):
    a, b = pair
    seen = []
    b.subscribe(keys.raw_activity_any(HOME), RawActivityLabel, lambda k, m: seen.append("raw"))
    b.subscribe(keys.clock(HOME), Clock, lambda k, m: seen.append("clock"))
    raw, clock = a.publisher(keys.raw_activity(HOME, "x"), RawActivityLabel), a.publisher(keys.clock(HOME), Clock)
    assert raw.wait_for_subscribers(5) and clock.wait_for_subscribers(5)
    for t in range(300):
        raw.put(RawActivityLabel(label="x"))
        clock.put(Clock(tick=t))
    assert wait_until(lambda: len(seen) == 600)
    assert seen == ["raw", "clock"] * 300


def test_one_key_one_type(pair):
    a, _ = pair
    a.publisher(keys.clock(HOME), Clock)
    with pytest.raises(BusError, match="already publishes hearth.v1.Clock"):
        a.publish(keys.clock(HOME), RawActivityLabel())


def test_request_reply_and_errors(pair, wait_until):
    a, b = pair

    def predict(req: PredictionRequest) -> Prediction:
        if list(req.windows) == [99]:
            raise ValueError("window 99 does not exist")
        return Prediction(model_id="echo", tick=len(req.windows))

    b.serve(keys.predict(HOME), PredictionRequest, predict)
    assert wait_until(lambda: _answers(a), 5)
    reply = a.request(keys.predict(HOME), PredictionRequest(windows=[1, 2, 3]), Prediction, timeout=2)
    assert reply.model_id == "echo" and reply.tick == 3
    with pytest.raises(RemoteError, match="window 99 does not exist"):
        a.request(keys.predict(HOME), PredictionRequest(windows=[99]), Prediction, timeout=2)
    with pytest.raises(RemoteError, match="bad request"):
        a.request(keys.predict(HOME), Clock(tick=1), Prediction, timeout=2)  # wrong request type
    assert b.stats.bad_messages == 1 and b.stats.handler_errors == 1
    t0 = time.monotonic()
    with pytest.raises(BusTimeout):
        a.request(keys.ask(HOME), PredictionRequest(), Prediction, timeout=0.5)
    assert time.monotonic() - t0 < 3


def test_a_reply_being_made_when_the_server_closes_still_goes_out(pair, wait_until):
    """Closing a bus (a tool done after its last question) waits for the handler it is running and
    sends that reply, rather than closing the session under it."""
    import threading

    a, b = pair
    handling = threading.Event()

    def slow(req: PredictionRequest) -> Prediction:
        if list(req.windows) == [7]:
            handling.set()
            time.sleep(0.3)  # the server closes meanwhile
        return Prediction(model_id="last", tick=len(req.windows))

    b.serve(keys.predict(HOME), PredictionRequest, slow)
    assert wait_until(lambda: _answers(a), 5)
    got = []
    asker = threading.Thread(target=lambda: got.append(
        a.request(keys.predict(HOME), PredictionRequest(windows=[7]), Prediction, timeout=5)))
    asker.start()
    assert handling.wait(5)
    b.close()
    asker.join(10)
    assert got and got[0].model_id == "last"


def _answers(bus) -> bool:
    try:
        bus.request(keys.predict(HOME), PredictionRequest(), Prediction, timeout=0.5)
        return True
    except BusTimeout:
        return False


def test_liveliness_token_watch_and_query(pair, wait_until):
    a, b = pair
    changes = []
    b.watch_liveliness(keys.alive_any(HOME), lambda k, alive: changes.append((k, alive)))
    token = a.liveliness_token(keys.alive(HOME, "a"))
    assert wait_until(lambda: (keys.alive(HOME, "a"), True) in changes)
    assert keys.alive(HOME, "a") in b.alive(keys.alive_any(HOME))
    token.close()
    token.close()  # idempotent
    assert wait_until(lambda: (keys.alive(HOME, "a"), False) in changes)
    assert keys.alive(HOME, "a") not in b.alive(keys.alive_any(HOME))
    # history: a watcher declared later still hears about tokens already alive
    a.liveliness_token(keys.alive(HOME, "late"))
    later = []
    wait_until(lambda: keys.alive(HOME, "late") in b.alive(keys.alive_any(HOME)))
    b.watch_liveliness(keys.alive_any(HOME), lambda k, alive: later.append((k, alive)))
    assert wait_until(lambda: (keys.alive(HOME, "late"), True) in later)


def test_handler_exceptions_are_counted_not_raised(pair, wait_until):
    a, b = pair
    good = []

    def handler(key, msg):
        if msg.tick == 1:
            raise RuntimeError("boom")
        good.append(msg.tick)

    b.subscribe(keys.clock(HOME), Clock, handler)
    pub = a.publisher(keys.clock(HOME), Clock)
    assert pub.wait_for_subscribers(5)
    for t in range(3):
        pub.put(Clock(tick=t))
    assert wait_until(lambda: len(good) == 2)
    assert good == [0, 2] and b.stats.handler_errors == 1


def test_close_is_idempotent_and_final(pair):
    a, _ = pair
    a.close()
    a.close()
    assert a.closed
    with pytest.raises(BusError, match="closed"):
        a.publish(keys.clock(HOME), Clock())


def test_wrong_schema_is_rejected(pair, wait_until):
    a, b = pair
    got = []
    b.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: got.append(m))
    pub = a.publisher(keys.activity_label(HOME), Clock)  # a Clock where an observation is expected
    assert pub.wait_for_subscribers(5)
    pub.put(Clock(tick=3))
    assert wait_until(lambda: b.stats.bad_messages == 1)
    assert got == [] and b.stats.bad_by_key[keys.activity_label(HOME)] == 1

"""The predictor's hub-cloud traffic, always asked for by the hub (get / reply), so the cloud never
publishes into a home: checkpoint shipping and cloud inference with a local fallback.

    hearth/<home>/cloud_predictor/checkpoint   hearth.v1.ModelCheckpoint -> ModelCheckpoint   (cloud serves)
    hearth/<home>/cloud_predictor/predict      hearth.v1.PredictionRequest -> Prediction       (cloud serves)

Cloud side (`serve_cloud: true`): `CheckpointServer` keeps the latest fitted model as a shipped
checkpoint (services/predictor/shipping.py); the predict queryable answers for the tick named by
the request's header.stamp_ns from what the cloud predictor has heard itself.
Hub side: `CheckpointPoller` asks every `checkpoint_poll_s`, verifies and hands the model to the
service to swap in; `CloudInference` asks the cloud for each tick's prediction on its own thread and
falls back to the hub's own model on a timeout, an error or a cut link.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from pathlib import Path

from hearth.bus import BusError, BusTimeout, RemoteError, keys
from hearth.data import Household
from hearth.msgs import Header, Prediction, PredictionRequest
from hearth.msgs.v1.prediction_pb2 import ModelCheckpoint
from services.predictor.shipping import Checkpoint

log = logging.getLogger("hearth.predictor.cloud")
SERVICE = "cloud_predictor"  # the key segment of what the cloud predictor serves to hubs


def checkpoint_key(home: str) -> str:
    return keys.topic(home, SERVICE, "checkpoint")


def predict_key(home: str) -> str:
    return keys.topic(home, SERVICE, "predict")


def to_message(ck: Checkpoint, *, with_payload: bool = True) -> ModelCheckpoint:
    return ModelCheckpoint(header=Header(stamp_ns=ck.made_ns), schema=ck.schema, model=ck.model, version=ck.version,
                           sha256=ck.sha256, format=ck.format, vocabulary=ck.vocabulary, trained_on=ck.trained_on,
                           payload=ck.payload if with_payload else b"")


def from_message(msg: ModelCheckpoint) -> Checkpoint:
    return Checkpoint(model=msg.model, version=msg.version, payload=bytes(msg.payload), format=msg.format,
                      vocabulary=msg.vocabulary, trained_on=list(msg.trained_on), sha256=msg.sha256 or "-",
                      schema=msg.schema, made_ns=msg.header.stamp_ns)


def save_envelope(path: Path, msg: ModelCheckpoint) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(msg.SerializeToString())
    tmp.replace(path)


def load_envelope(path: Path) -> ModelCheckpoint | None:
    if not path.exists():
        return None
    msg = ModelCheckpoint()
    msg.ParseFromString(path.read_bytes())
    return msg


def check_prediction(reply: Prediction, household: Household) -> str:
    """Why a cloud prediction may not be published in the home ("" if it may): it must speak of this
    household's movable objects and nodes, windows 1..6, probabilities in [0, 1]. The executor still
    decides what the robot does; this keeps a wrong or hostile cloud from naming anything else."""
    movable = {household.nodes[int(i)].name for i in household.movable}
    nodes, acts = set(household.node_index), set(household.activities)
    ok = lambda p: 0.0 <= p <= 1.0  # noqa: E731  (NaN fails too)
    for w in reply.windows:
        if not 1 <= w.window <= 6:
            return f"window {w.window}"
        for o in w.objects:
            if o.object not in movable or not ok(o.move_prob):
                return f"object {o.object!r} (p {o.move_prob})"
            if any(d.parent not in nodes or not ok(d.prob) for d in o.destinations):
                return f"destinations of {o.object!r}"
        for r in w.relocations:
            if r.object not in movable or r.destination not in nodes or not ok(r.prob):
                return f"relocation {r.object!r} -> {r.destination!r}"
    if any(a.label not in acts or not ok(a.prob) for a in reply.next_activity):
        return "next_activity"
    return ""


class CheckpointServer:
    """Cloud side: the latest model as a checkpoint, for hubs to fetch."""

    def __init__(self):
        self._lock = threading.Lock()
        self._latest: ModelCheckpoint | None = None

    def offer(self, ck: Checkpoint) -> None:
        with self._lock:
            self._latest = to_message(ck)
        log.info("offering %s v%d (%s, %d kB, %d days) to the hub", ck.model, ck.version, ck.sha256[:12],
                 len(ck.payload) // 1024, len(ck.trained_on))

    @property
    def latest(self) -> ModelCheckpoint | None:
        return self._latest

    def on_request(self, req: ModelCheckpoint) -> ModelCheckpoint:
        with self._lock:
            latest = self._latest
        if latest is None:
            raise RuntimeError("no model fitted yet")
        if req.sha256 and req.sha256 == latest.sha256:  # the hub has it (or refused it): no payload
            out = ModelCheckpoint()
            out.CopyFrom(latest)
            out.payload = b""
            return out
        return latest


class CheckpointPoller:
    """Hub side: every `period_s` ask the cloud for its latest checkpoint; a new one goes to
    `accept(msg)` (which verifies and installs it, or raises to refuse it). Runs on its own thread;
    nothing here ever raises into the service."""

    def __init__(self, bus, home: str, period_s: float, timeout_s: float, accept, counters, have: str = ""):
        self.bus, self.key, self.period_s, self.timeout_s = bus, checkpoint_key(home), period_s, timeout_s
        self.accept, self.counters, self.have = accept, counters, have
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="checkpoint-poller", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=self.timeout_s + 2)

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            self.poll_once()

    def poll_once(self) -> bool:
        """One ask; True if a new checkpoint was installed."""
        t0 = time.monotonic()
        try:
            reply = self.bus.request(self.key, ModelCheckpoint(sha256=self.have), ModelCheckpoint, timeout=self.timeout_s)
        except RemoteError as e:  # the cloud has no model yet (or zenoh's own timeout error)
            late = time.monotonic() - t0 >= 0.9 * self.timeout_s
            self.counters["checkpoint_polls_failed" if late else "checkpoint_polls_empty"] += 1
            log.debug("checkpoint poll: %s", e)
            return False
        except BusError as e:  # cut link, no cloud predictor, closed bus
            self.counters["checkpoint_polls_failed"] += 1
            log.debug("checkpoint poll failed: %s", e)
            return False
        self.counters["checkpoint_polls"] += 1
        if reply.sha256 == self.have or not reply.payload:
            return False
        self.have = reply.sha256  # a refused one is not fetched again; the next model the cloud fits is
        self.counters["checkpoints_received"] += 1
        try:
            self.accept(reply)
        except Exception as e:  # refused or failed to install: the model in use stays
            self.counters["checkpoints_refused"] += 1
            log.warning("cloud checkpoint %s v%d (%s) refused, keeping the current model: %s", reply.model,
                        reply.version, reply.sha256[:12], e)
            return False
        return True


class CloudInference:
    """Hub side: each tick's prediction from the cloud predictor, on a thread of its own (the bus
    thread never waits on the link). `publish(msg, at, since)` sends the cloud's reply as the
    hub's prediction; on any failure `local(at, since)` predicts on the hub instead, so every tick
    gets exactly one prediction. After a failure the cloud is not asked for `retry_s` seconds."""

    RETRY_S = 0.01  # between asks while the cloud has not heard the tick yet

    def __init__(self, bus, home: str, stamp_of, publish, local, counters, timeout_s: float, retry_s: float,
                 check=lambda reply: None):
        self.bus, self.key, self.stamp_of, self.check = bus, predict_key(home), stamp_of, check
        self.publish, self.local, self.counters = publish, local, counters
        self.timeout_s, self.retry_s = timeout_s, retry_s
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._skip_until = 0.0
        self._thread = threading.Thread(target=self._run, name="cloud-inference", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._queue.put(None)
        self._thread.join(timeout=self.timeout_s + 2)

    def submit(self, at: tuple[int, int], since: float) -> None:
        self._queue.put((at, since))

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            try:
                self._one(*item)
            except Exception:  # a bug here must not end predictions
                log.exception("cloud inference failed")

    def _one(self, at: tuple[int, int], since: float) -> None:
        reply, why = None, "retry_wait"
        if time.monotonic() >= self._skip_until:
            reply, why = self.ask(at)
        if reply is not None:
            self.counters["predictions_cloud"] += 1
            self.publish(reply, at, since)
            return
        self.counters[f"cloud_{why}"] += 1
        if why != "retry_wait":
            self._skip_until = time.monotonic() + self.retry_s
        self.local(at, since)

    def ask(self, at: tuple[int, int]) -> tuple[Prediction | None, str]:
        """(the cloud's prediction for tick `at`, "") or (None, why not)."""
        stamp = self.stamp_of(*at)
        t0 = time.monotonic()
        deadline = t0 + self.timeout_s
        while True:
            left = deadline - time.monotonic()
            try:
                reply = self.bus.request(self.key, PredictionRequest(header=Header(stamp_ns=stamp)), Prediction,
                                         timeout=max(left, 0.01))
            except BusError as e:  # no reply (a quick one: no route to a cloud predictor), an error reply
                timed_out = time.monotonic() - t0 >= 0.9 * self.timeout_s
                log.debug("cloud prediction for %s: %s", at, e)
                return None, "timeouts" if timed_out else "unreachable" if isinstance(e, BusTimeout) else "errors"
            if reply.tick != at[1] or reply.header.stamp_ns != stamp:
                return None, "errors"
            if reply.model_id:
                why = self.check(reply)
                if why:
                    log.warning("cloud prediction for tick %s not used: %s", at, why)
                    return None, "invalid"
                return reply, ""
            # the cloud has not heard this tick yet (its copy of the scene graph crosses the link
            # while the hub asks): ask again until the timeout
            if time.monotonic() + self.RETRY_S >= deadline:
                return None, "unready"
            time.sleep(self.RETRY_S)

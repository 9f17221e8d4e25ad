"""Predictor service: scene graphs + activity labels in, a Prediction per household tick out.

Thin wiring over services/predictor/logic.py (see README.md for the contract). Training runs in a
separate (spawned) process so that the bus thread keeps its latency while a model fits.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import torch

from hearth.bus import keys
from hearth.data import DataError, load_days, load_household
from hearth.model import WINDOWS
from hearth.model import names as model_names
from hearth.msgs import (ActivityObservation, ActivityProb, DestinationProb, ObjectForecast, Prediction,
                         PredictionRequest, Relocation, SceneGraph, WindowPrediction)
from hearth.msgs.v1.prediction_pb2 import ModelCheckpoint
from hearth.runtime import ConfigError, Service, ServiceConfig, option, resolve_path
from services.predictor import cloud, shipping
from services.predictor.logic import (PredictorConfig, PredictorLogic, TickPrediction, TrainJob, day_and_tick,
                                      stamp_of)
from services.predictor.state import StateStore

SHIPPED_FILE = "cloud_checkpoint.bin"  # in state_dir: the last cloud checkpoint installed (hearth.v1.ModelCheckpoint)


@dataclass
class PredictorServiceConfig(ServiceConfig):
    household: str = option("../shared/homer_plus/householdA",
                            "folder with the household.json whose vocabulary the home uses")
    model: str = option("lookup", "predictor by registry name: persistence, lookup, markov, fremen, stot, slatepro")
    model_options: dict = option({}, "keyword arguments for the model (JSON mapping)")
    checkpoint: str = option("", "a fitted model (stot/slatepro checkpoint) to load instead of observing and training")
    train_folder: str = option("", "a HOMER+-format folder to fit on at start (skips the observation phase)")
    train_days: int = option(0, "how many days of train_folder to fit on (0 = all); the last val_days validate")
    observe_days: int = option(3, "observed days before the first fit")
    val_days: int = option(1, "of the fitting days, the most recent ones kept for validation")
    retrain_every_days: int = option(0, "refit after this many more observed days (0 = never)")
    label_wait_s: float = option(0.25, "wall seconds to wait for the previous tick's label before predicting without it")
    min_publish_prob: float = option(0.05, "moves less likely than this are left out of a Prediction")
    tune: bool = option(True, "choose the model's settings and thresholds by cross-validation on the fitting "
                              "days (baselines; stot/slatepro tune thresholds on their validation days anyway)")
    scene_graph_source: str = option("mapping", "service whose hearth/<home>/<it>/scene_graph is the home's state")
    compute_threads: int = option(1, "threads for the model's numeric work (torch intra-op); on a shared 2-core hub "
                                     "1 is fastest: spinning workers made SLaTe-PRO 10-100x slower")
    questions: dict = option({}, "ask the resident (hearth.queries, through the dialogue service) with these "
                                 "QueryConfig options, e.g. {\"threshold\": 1.0, \"daily_budget\": 20}; {} = never ask")
    ask_timeout_s: float = option(35.0, "wall seconds to wait for the dialogue service's answer")
    state_dir: str = option("", "folder to keep observed days, the fitted model and today's log in, so a restart "
                                "rejoins where it left off ('' = keep nothing)")
    # hub <-> cloud (services/predictor/cloud.py): always asked for by the hub, never pushed by the cloud
    serve_cloud: bool = option(False, "cloud role: serve each fitted model as a checkpoint on "
                                      "hearth/<home>/cloud_predictor/checkpoint and per-tick predictions on "
                                      "hearth/<home>/cloud_predictor/predict for the hub to fetch")
    checkpoint_poll_s: float = option(0.0, "hub role: ask the cloud predictor for a new checkpoint every this many "
                                           "seconds, verify it and swap it in (0 = never)")
    checkpoint_timeout_s: float = option(30.0, "wall seconds to wait for a checkpoint reply (it carries the model)")
    checkpoint_gate_days: int = option(0, "use a cloud checkpoint only if its mean F1 on the hub's last N observed "
                                          "days is no worse than the model in use (0 = no score check)")
    inference: str = option("local", "local: predict on the hub; cloud: ask the cloud predictor each tick and "
                                     "predict on the hub when it does not answer within cloud_timeout_s")
    cloud_timeout_s: float = option(0.25, "wall seconds to wait for the cloud's prediction of a tick")
    cloud_retry_s: float = option(30.0, "after the cloud failed to answer, predict on the hub for this long "
                                        "before asking it again")


class PredictorService(Service):
    name = "predictor"
    Config = PredictorServiceConfig

    def __init__(self, bus, config: PredictorServiceConfig):
        super().__init__(bus, config)
        cfg = config
        path = resolve_path(cfg.household)
        try:
            self.household = load_household(path.parent if path.name == "household.json" else path)
        except DataError as e:
            raise ConfigError(f"predictor household: {e}") from None
        if cfg.compute_threads < 1:
            raise ConfigError(f"predictor: compute_threads must be >= 1, got {cfg.compute_threads}")
        torch.set_num_threads(cfg.compute_threads)  # process-wide; hearth.model has torch loaded already
        if cfg.model not in model_names():
            raise ConfigError(f"predictor: unknown model {cfg.model!r}; known: {', '.join(model_names())}")
        if cfg.inference not in ("local", "cloud"):
            raise ConfigError(f"predictor: inference must be 'local' or 'cloud', got {cfg.inference!r}")
        if cfg.checkpoint_poll_s < 0 or cfg.checkpoint_timeout_s <= 0 or cfg.cloud_timeout_s <= 0:
            raise ConfigError("predictor: checkpoint_poll_s must be >= 0, checkpoint_timeout_s and "
                              "cloud_timeout_s > 0")
        try:
            self.logic = PredictorLogic(self.household, PredictorConfig(
                model=cfg.model, model_options=dict(cfg.model_options), checkpoint=cfg.checkpoint,
                observe_days=cfg.observe_days, val_days=cfg.val_days, retrain_every_days=cfg.retrain_every_days,
                min_publish_prob=cfg.min_publish_prob, tune=cfg.tune),
                store=StateStore(resolve_path(cfg.state_dir)) if cfg.state_dir else None)
        except (RuntimeError, OSError, ValueError) as e:  # includes the checkpoint loader's own errors
            raise ConfigError(f"predictor checkpoint {cfg.checkpoint!r}: {e}") from None
        if cfg.questions:
            from services.dialogue.asking import asker

            try:
                self.logic.questions = asker(self.household, dict(cfg.questions), days=lambda: self.logic.days)
            except (TypeError, ValueError) as e:
                raise ConfigError(f"predictor questions: {e}") from None

    def start(self) -> None:
        cfg = self.config
        self._lock = threading.RLock()  # bus callbacks, the label timer and the training callback
        self._pending: dict[tuple[int, int], tuple[float, threading.Timer]] = {}  # ticks waiting for a label
        self._done: set[tuple[int, int]] = set()
        self._latest: tuple[Prediction, TickPrediction] | None = None
        self._pool: ProcessPoolExecutor | None = None
        self._out = self.bus.publisher(keys.prediction(self.home), Prediction)
        self._fitting_on: list[str] = []  # names of the days the running fit uses (for its checkpoint)
        self._shipped: ModelCheckpoint | None = None  # the cloud checkpoint in use (payload dropped)
        self._server = self._poller = self._cloud = None
        if cfg.serve_cloud:
            self._server = cloud.CheckpointServer()
            if self.logic.model is not None:  # restored or loaded at start
                self._offer(self.logic.model, [d.name for d in self.logic.days])
        if cfg.checkpoint_poll_s > 0:
            self._restore_shipped()
        if cfg.train_folder and self.logic.model is None:  # not when a restart restored the fitted model
            self._start_training(self._offline_job())
        self.bus.subscribe(keys.scene_graph(self.home, cfg.scene_graph_source), SceneGraph, self.on_graph)
        self.bus.subscribe(keys.activity_label(self.home), ActivityObservation, self.on_label)
        self.bus.serve(keys.predict(self.home), PredictionRequest, self.on_request)
        if self._server is not None:
            self.bus.serve(cloud.checkpoint_key(self.home), ModelCheckpoint, self._server.on_request)
            self.bus.serve(cloud.predict_key(self.home), PredictionRequest, self.on_cloud_request)
        if cfg.checkpoint_poll_s > 0:
            self._poller = cloud.CheckpointPoller(self.bus, self.home, cfg.checkpoint_poll_s, cfg.checkpoint_timeout_s,
                                                  self._accept_checkpoint, self.counters,
                                                  have=self._shipped.sha256 if self._shipped else "")
            self._poller.start()
        if cfg.inference == "cloud":
            self._cloud = cloud.CloudInference(self.bus, self.home, lambda d, t: stamp_of(self.household, d, t),
                                               self._publish_cloud, self._predict_fallback, self.counters,
                                               cfg.cloud_timeout_s, cfg.cloud_retry_s,
                                               check=lambda reply: cloud.check_prediction(reply, self.household))
            self._cloud.start()

    def stop(self) -> None:
        for part in (getattr(self, "_poller", None), getattr(self, "_cloud", None)):
            if part is not None:
                part.stop()
        with self._lock:
            for _, timer in self._pending.values():
                timer.cancel()
            self._pending.clear()
        if self._pool is not None:  # a fit still running is abandoned: end its worker, do not wait for it
            workers = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for w in workers:
                w.terminate()

    def detail(self) -> str:
        shipped = (f", cloud checkpoint {self._shipped.model} v{self._shipped.version}"
                   if getattr(self, "_shipped", None) is not None else "")
        inference = ", inference cloud" if self.config.inference == "cloud" else ""
        return (f"{self.logic.phase}, model {self.logic.model_name or self.config.model}, {len(self.logic.days)} days"
                f"{shipped}{inference}")

    # -- training --------------------------------------------------------------------------------
    def _offline_job(self) -> TrainJob:
        cfg = self.config
        days = load_days(resolve_path(cfg.train_folder), self.household)
        days = days[: cfg.train_days] if cfg.train_days > 0 else days
        self.log.info("fitting %s on %d days of %s", cfg.model, len(days), cfg.train_folder)
        return self.logic.job_on(days)

    def _start_training(self, job: TrainJob) -> None:
        if self._pool is None:  # spawn: a forked child of a zenoh process hangs (FACTS.md)
            self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_training_worker)
        self.counters["fits_started"] += 1
        self._fitting_on = [d.name for d in job.train_days + job.val_days]
        self._pool.submit(job).add_done_callback(self._trained)

    def _trained(self, future: Future) -> None:
        with self._lock:
            if self._pool is not None:  # fits are rare: let the idle worker process go
                self._pool.shutdown(wait=False)
                self._pool = None
            if future.cancelled():
                return
            error = future.exception()
            if error is not None:
                self.counters["fits_failed"] += 1
                self.logic.training_failed(error)
            else:
                self.counters["fits_done"] += 1
                self.logic.install(future.result())
                model, days = self.logic.model, self._fitting_on
        if self._server is not None and not future.cancelled() and future.exception() is None:
            self._offer(model, days)  # outside the lock: encoding takes a few ms

    # -- inputs ----------------------------------------------------------------------------------
    def _when(self, stamp_ns: int) -> tuple[int, int] | None:
        at = day_and_tick(self.household, stamp_ns)
        if at is None:
            self.counters["off_grid"] += 1
        return at

    def on_graph(self, key: str, msg: SceneGraph) -> None:
        arrived = time.perf_counter()
        at = self._when(msg.header.stamp_ns)
        if at is None:
            return
        with self._lock:
            self.logic.observe_graph(*at, {r.object: r.parent for r in msg.relations})
            self.counters["graphs"] += 1
            self._sync_dropped()
            job = None if self._shipped is not None else self.logic.train_job()  # the cloud trains for us
            if job is not None:
                self._start_training(job)
            for older in sorted(k for k in self._pending if k < at):  # a later tick came: no more waiting
                self._label_timeout(older)
            self._predict_or_wait(at, arrived)
            self.logic.persist()  # after publishing: off the latency path

    def _predict_or_wait(self, at: tuple[int, int], arrived: float) -> None:
        day, tick = at
        if not self._can_predict(tick) or at in self._done:
            return
        log_ = self.logic.log
        if tick == 0 or (log_ is not None and log_.label_seen[tick - 1]):
            self._predict(at, arrived)
        elif at not in self._pending:  # wait a moment for the label of tick-1
            timer = threading.Timer(self.config.label_wait_s, self._label_timeout, args=(at,))
            timer.daemon = True
            self._pending[at] = (arrived, timer)
            timer.start()

    def on_label(self, key: str, msg: ActivityObservation) -> None:
        arrived = time.perf_counter()
        day = self._day_of(msg.header.stamp_ns)  # the label's own tick field names the interval
        with self._lock:
            self.logic.observe_label(day, int(msg.tick), msg.label)
            self.counters["labels"] += 1
            self._sync_dropped()
            waiting = self._pending.pop((day, int(msg.tick) + 1), None)
            if waiting is not None:
                waiting[1].cancel()
                self._predict((day, int(msg.tick) + 1), arrived)

    def _sync_dropped(self) -> None:
        for why, n in self.logic.dropped.items():
            if n:
                self.counters[f"dropped_{why}"] = n

    def _day_of(self, stamp_ns: int) -> int:
        """The household day a stamp belongs to: the night up to start_minute closes the day before."""
        day, minute = divmod(int(stamp_ns) // 60_000_000_000, 1440)
        return day - 1 if minute < self.household.start_minute else day

    def _label_timeout(self, at: tuple[int, int]) -> None:
        with self._lock:
            waiting = self._pending.pop(at, None)
            if waiting is not None:
                waiting[1].cancel()
                self.counters["predicted_without_label"] += 1
                self._predict(at, waiting[0])

    # -- outputs ---------------------------------------------------------------------------------
    def _can_predict(self, tick: int) -> bool:
        if self.config.inference == "cloud":  # the cloud may have a model while the hub has none yet
            return 1 <= tick <= self.household.n_ticks - 1 - WINDOWS
        return self.logic.can_predict(tick)

    def _predict(self, at: tuple[int, int], since: float) -> None:
        if self._cloud is None:
            self._predict_local(at, since)
            return
        if self.logic.log is None or self.logic.log.day != at[0] or at in self._done:
            return
        self._done = {d for d in self._done if d[0] == at[0]} | {at}
        self._cloud.submit(at, since)  # the cloud-inference thread publishes (the cloud's or the hub's)

    def _predict_local(self, at: tuple[int, int], since: float) -> None:
        day, tick = at
        if self.logic.log is None or self.logic.log.day != day:
            return
        pred = self.logic.predict(day, tick)
        if pred is None:
            return
        self._done = {d for d in self._done if d[0] == day} | {at}
        msg = to_message(pred, stamp_of(self.household, day, tick), self.header)
        msg.latency_ns = int((time.perf_counter() - since) * 1e9)
        self._latest = (msg, pred)
        self._out.put(msg)
        self.counters["predictions"] += 1
        if pred.question is not None:
            self.counters["questions_chosen"] += 1
            from services.dialogue.asking import ask_in_background

            ask_in_background(self, pred, stamp_of(self.household, day, tick))

    # -- hub <-> cloud (services/predictor/cloud.py) ------------------------------------------------
    def _predict_fallback(self, at: tuple[int, int], since: float) -> None:
        """The cloud did not answer for this tick: predict it here."""
        with self._lock:
            before = self.counters["predictions"]
            self._predict_local(at, since)
            if self.counters["predictions"] > before:
                self.counters["predictions_local"] += 1
            else:
                self.counters["predictions_missed"] += 1  # no model on the hub yet

    def _publish_cloud(self, reply: Prediction, at: tuple[int, int], since: float) -> None:
        with self._lock:
            msg = Prediction()
            msg.CopyFrom(reply)
            msg.header.CopyFrom(self.header(stamp_of(self.household, *at)))
            msg.model_id = f"cloud:{reply.model_id}"
            msg.latency_ns = int((time.perf_counter() - since) * 1e9)
            self._latest = (msg, None)
            self._out.put(msg)
            self.counters["predictions"] += 1

    def on_cloud_request(self, req: PredictionRequest) -> Prediction:
        """Cloud side: the prediction of the tick req.header.stamp_ns names, from what this predictor
        heard itself; one without model_id when it has not heard that tick (yet) or has no model."""
        at = day_and_tick(self.household, req.header.stamp_ns)
        if at is None:
            raise ValueError(f"stamp {req.header.stamp_ns} is not on a household tick")
        day, tick = at
        with self._lock:
            self.counters["cloud_requests"] += 1
            if self._latest is not None and self._latest[0].header.stamp_ns == req.header.stamp_ns:
                return self._latest[0]
            log_ = self.logic.log
            pred = None
            if log_ is not None and log_.day == day and log_.graph_seen[tick]:
                pred = self.logic.predict(day, tick)
            if pred is None:  # not heard that tick (yet), or no model: "none", not an error
                self.counters["cloud_requests_unready"] += 1
                return Prediction(header=self.header(req.header.stamp_ns), tick=tick)
            return to_message(pred, stamp_of(self.household, day, tick), self.header)

    def _offer(self, model, days: list[str]) -> None:
        try:
            self._server.offer(shipping.make(model, self.household, time.time_ns(), days, made_ns=time.time_ns()))
        except Exception as e:  # a model that cannot be shipped still serves here
            self.counters["checkpoints_unshippable"] += 1
            self.log.warning("fitted %s cannot be shipped: %s", getattr(model, "name", model), e)

    def _accept_checkpoint(self, msg: ModelCheckpoint, *, gate: bool = True) -> None:
        """Verify a cloud checkpoint and swap it in; raises (CheckpointRefused, OSError) to refuse it."""
        cfg, ck = self.config, cloud.from_message(msg)
        n = cfg.checkpoint_gate_days if gate else 0
        with self._lock:
            days = list(self.logic.days[-n:]) if n > 0 else list(self.logic.days[-1:])
            current = self.logic.model
        model, note = shipping.verify(ck, self.household, check_days=days, current=current, gate=n > 0)
        if cfg.state_dir:  # before the swap: a restart comes back with what is in use
            cloud.save_envelope(resolve_path(cfg.state_dir) / SHIPPED_FILE, msg)
        light = ModelCheckpoint()
        light.CopyFrom(msg)
        light.payload = b""
        with self._lock:
            self.logic.install(model)
            self._shipped = light
        self.counters["checkpoints_installed"] += 1
        lag = (time.time_ns() - ck.made_ns) / 1e6 if ck.made_ns else 0.0
        self.counters["checkpoint_lag_ms"] = int(lag)
        self.log.info("cloud checkpoint %s v%d (%s, fitted on %d days) installed %.0f ms after it was made%s",
                      ck.model, ck.version, ck.sha256[:12], len(ck.trained_on), lag, f"; {note}" if note else "")

    def _restore_shipped(self) -> None:
        """At start: the cloud checkpoint installed before a restart, checked again."""
        if not self.config.state_dir:
            return
        path = resolve_path(self.config.state_dir) / SHIPPED_FILE
        try:
            msg = cloud.load_envelope(path)
            if msg is not None:
                self._accept_checkpoint(msg, gate=False)
                self.counters["checkpoints_restored"] += 1
        except Exception as e:  # a bad file: the hub goes on with what it has, and fetches again
            self.counters["checkpoints_refused"] += 1
            self.log.warning("saved cloud checkpoint %s not used: %s", path, e)

    def on_request(self, req: PredictionRequest) -> Prediction:
        with self._lock:
            if self._latest is None:
                raise RuntimeError(f"no prediction yet: {self.logic.phase} "
                                   f"({len(self.logic.days)}/{self.logic.config.observe_days} days observed)")
            msg, _ = self._latest
        if not req.windows:
            return msg
        out = Prediction()
        out.CopyFrom(msg)
        del out.windows[:]
        out.windows.extend(w for w in msg.windows if w.window in set(req.windows))
        return out


def _training_worker() -> None:
    """In the fitting process: lower priority, and die with the service (a SIGKILLed service must
    not leave an orphaned fit behind; Linux PR_SET_PDEATHSIG, elsewhere only the nice)."""
    os.nice(10)
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def to_message(pred: TickPrediction, stamp_ns: int, header) -> Prediction:
    """TickPrediction -> hearth.v1.Prediction (one destination per object and window)."""
    windows = []
    for w, moves in enumerate(pred.windows, start=1):
        windows.append(WindowPrediction(
            window=w,
            objects=[ObjectForecast(object=m.obj, move_prob=m.prob,
                                    destinations=[DestinationProb(parent=m.dest, prob=m.prob)]) for m in moves],
            relocations=[Relocation(object=m.obj, destination=m.dest, prob=m.prob) for m in moves if m.chosen]))
    return Prediction(header=header(stamp_ns), model_id=pred.model, tick=pred.tick, windows=windows,
                      next_activity=[ActivityProb(label=a, prob=float(np.float32(p))) for a, p in pred.next_activity])


SERVICE = PredictorService

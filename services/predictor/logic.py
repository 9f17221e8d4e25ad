"""Predictor service logic: observe days, train a model by name, predict at every household tick.

Pure domain code (no bus, no protobuf): service.py decodes messages into the plain values used here
and encodes `TickPrediction` back. Two phases:

- observation: scene graphs and activity labels are collected per household tick into a `DayLog`;
  a finished day becomes a `Day`. Once `observe_days` days are in, a model chosen by name
  (`hearth.model.build(name)`) is fitted on them (`TrainJob`, picklable so the service can run it
  in another process), or a shipped checkpoint is loaded instead and observation is skipped. A refit
  (`retrain_every_days`) trains afresh on the observed days: `Predictor.fit` has no warm start, so
  there is no fine-tuning of a checkpoint's weights.
- assistance: at every tick r a prediction from the *partial* day: only `location[0..r]` and
  `activity[0..r-1]` are real; every later tick repeats `location[r]` and reads `unknown`, so the
  model cannot see the future (EVALUATION.md "what may be seen").

Questions to the resident: `QuestionPolicy` is the extension point for hearth.queries (issue 5); the
service sets `hearth.queries.Asker` when its `questions` option is given. With no policy set (the
default) the predictor never asks.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from hearth.data import UNKNOWN, Day, Household
from hearth.model import WINDOWS, Predictor, Relocations, build

from .state import StateStore

log = logging.getLogger(__name__)

NOT_SEEN = -1  # a node's parent not observed at a tick


@dataclass
class PredictorConfig:
    model: str = "lookup"  # registry name, see hearth.model.names(): baselines, "stot", "slatepro"
    model_options: dict = field(default_factory=dict)  # keyword arguments of build(model, **options)
    checkpoint: str = ""  # path of a shipped checkpoint; when set, no observation phase
    observe_days: int = 3  # complete days to collect before the first fit
    val_days: int = 1  # of those, the most recent ones held out as validation (early stopping)
    retrain_every_days: int = 0  # refit after this many further days; 0 = fit once
    keep_days: int = 60  # most recent observed days kept for (re)training
    tune: bool = True  # settings + per-window thresholds by cross-validation on the fitting days (cheap models)
    min_publish_prob: float = 0.05  # moves less likely than this are left out of the published prediction
    top_activities: int = 5  # next-activity entries published (most likely first)


# ---------------------------------------------------------------------------------------------
# The household clock: ticks 0..T-1 from start_minute, dt_minutes apart (24:00 is the last tick).

def tick_of_minute(household: Household, minute: int) -> int | None:
    """Tick index of a minute of day (0..1440), or None if it is not on the tick grid of the day."""
    if minute == 0:
        minute = 1440  # midnight closes the day that began at start_minute
    k, rem = divmod(minute - household.start_minute, household.dt_minutes)
    return k if rem == 0 and 0 <= k < household.n_ticks else None


def day_and_tick(household: Household, stamp_ns: int) -> tuple[int, int] | None:
    """(day number, tick) of a household-time stamp (ns since day 0, 00:00); None between days.

    Midnight (minute 0 of day d+1) is tick T-1 of day d.
    """
    total_min, rem = divmod(int(stamp_ns), 60_000_000_000)
    if rem:
        return None
    day, minute = divmod(total_min, 1440)
    if minute == 0:
        day -= 1
    k = tick_of_minute(household, minute)
    return None if k is None else (day, k)


def stamp_of(household: Household, day: int, tick: int) -> int:
    """Household-time stamp (ns) of a tick of a day; the inverse of `day_and_tick`."""
    minute = household.start_minute + tick * household.dt_minutes
    return (day * 1440 + minute) * 60_000_000_000


# ---------------------------------------------------------------------------------------------
# One day being observed.

class DayLog:
    """Scene graphs and labels of one day as they arrive, by tick; fills gaps without looking ahead.

    A node not seen at tick k keeps its parent of tick k-1 (at tick 0: `prior`, e.g. the end of
    the previous day); a label not seen is `unknown` (as a masked label is).
    """

    def __init__(self, household: Household, day: int, prior: np.ndarray):
        T, N = household.n_ticks, household.n_nodes
        assert prior.shape == (N,), f"prior {prior.shape}, household has {N} nodes"
        self.household, self.day = household, day
        self.prior = prior.astype(np.int64)
        self.observed = np.full((T, N), NOT_SEEN, dtype=np.int64)
        self.activity = np.full(T, household.unknown_id, dtype=np.int64)
        self.graph_seen = np.zeros(T, dtype=bool)
        self.label_seen = np.zeros(T, dtype=bool)

    def add_graph(self, tick: int, parents: Mapping[int, int]) -> None:
        for child, parent in parents.items():
            self.observed[tick, child] = parent
        self.graph_seen[tick] = True

    def add_label(self, tick: int, activity: int) -> None:
        self.activity[tick] = activity
        self.label_seen[tick] = True

    def filled_location(self, upto: int) -> np.ndarray:
        """(upto+1, N) locations of ticks 0..upto, gaps carried forward from earlier ticks only."""
        rows = np.empty((upto + 1, self.household.n_nodes), dtype=np.int64)
        prev = self.prior
        for k in range(upto + 1):
            obs = self.observed[k]
            prev = np.where(obs == NOT_SEEN, prev, obs)
            rows[k] = prev
        return rows

    def partial(self, ref: int) -> Day:
        """The day as known at tick `ref`: location[0..ref], activity[0..ref-1]; the future is padding."""
        T = self.household.n_ticks
        known = self.filled_location(ref)
        location = np.concatenate([known, np.repeat(known[-1:], T - ref - 1, axis=0)])
        activity = np.full(T, self.household.unknown_id, dtype=np.int64)
        activity[:ref] = self.activity[:ref]
        return _frozen_day(self.household, f"{self.day:03d}", location, activity)

    def complete(self) -> Day:
        """The whole day (for training), gaps filled forward."""
        T = self.household.n_ticks
        return _frozen_day(self.household, f"{self.day:03d}", self.filled_location(T - 1), self.activity.copy())

    @property
    def last_location(self) -> np.ndarray:
        return self.filled_location(self.household.n_ticks - 1)[-1]

    _ARRAYS = ("prior", "observed", "activity", "graph_seen", "label_seen")

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"day": np.array(self.day), **{k: getattr(self, k) for k in self._ARRAYS}}

    @classmethod
    def from_arrays(cls, household: Household, arrays: dict) -> "DayLog":
        log_ = cls(household, int(arrays["day"]), np.asarray(arrays["prior"]))
        for k in cls._ARRAYS:
            if np.shape(arrays[k]) != np.shape(getattr(log_, k)):
                raise ValueError(f"saved day log: {k} has shape {np.shape(arrays[k])}, expected "
                                 f"{np.shape(getattr(log_, k))} (another household?)")
            setattr(log_, k, np.array(arrays[k], dtype=getattr(log_, k).dtype))
        return log_


def _frozen_day(household: Household, name: str, location: np.ndarray, activity: np.ndarray) -> Day:
    minutes = household.start_minute + household.dt_minutes * np.arange(household.n_ticks, dtype=np.int64)
    for a in (minutes, location, activity):
        a.setflags(write=False)
    return Day(name, minutes, activity, location)


# ---------------------------------------------------------------------------------------------
# Training, as a picklable job (the service runs it in a separate process: FACTS.md, GIL).

@dataclass
class TrainJob:
    model: str
    options: dict
    household: Household
    train_days: list[Day]
    val_days: list[Day]
    tune: bool = False

    def __call__(self) -> Predictor:
        predictor = build(self.model, **self.options)
        days = self.train_days + self.val_days
        # Cheap models: settings and thresholds by k-fold cross-validation over all the fitting days
        # (the evaluator's routine). Costly ones (cv_folds = 1: stot, slatepro) tune their thresholds
        # on the validation days inside fit() already.
        if self.tune and getattr(predictor, "cv_folds", 5) > 1 and len(days) >= 2:
            from hearth.eval.tuning import fit_tuned

            return fit_tuned(self.model, self.household, days, fixed=self.options or None).predictor
        predictor.fit(self.household, self.train_days, self.val_days)
        return predictor


def load_checkpoint(model: str, path: str, options: dict | None = None) -> Predictor:
    """A shipped, already fitted predictor: `build(model, checkpoint=path)` (the neural models
    `stot` and `slatepro` load their checkpoints that way; count baselines have none)."""
    try:
        return build(model, **(options or {}), checkpoint=path)
    except TypeError as e:
        raise ValueError(f"model {model!r} does not load checkpoints ({e})") from None


# ---------------------------------------------------------------------------------------------
# The extension point for questions (hearth.queries, issue 5).

@dataclass
class Question:
    kind: str  # "activity" or "object" (EVALUATION.md, queries)
    about: str | None  # object name for object questions
    gain: float  # expected information gain that made it worth asking
    text: str  # plain sentence for the resident


class QuestionPolicy(Protocol):
    """Decides whether a question is worth asking at a reference and folds the answer back in.

    Implemented by hearth.queries once it exists; the service then sends `choose`'s question to
    the dialogue service (`hearth/<home>/dialogue/ask`) and publishes `condition`'s result instead
    of the unconditioned prediction. Until then `PredictorLogic.questions` is None and no question
    is ever asked.
    """

    def choose(self, model: Predictor, household: Household, day: Day, ref: int,
               rel: Relocations) -> Question | None: ...

    def condition(self, model: Predictor, household: Household, day: Day, ref: int,
                  question: Question, answer: str) -> Relocations: ...


# ---------------------------------------------------------------------------------------------
# What is published each tick.

@dataclass(frozen=True)
class Move:
    obj: str
    dest: str
    prob: float
    chosen: bool  # in the model's predicted set (prob >= its tuned threshold for the window)


@dataclass
class TickPrediction:
    day: int
    tick: int
    minute: int
    model: str
    windows: list[list[Move]]  # windows[w-1]: likely first moves within w ticks, most likely first
    next_activity: list[tuple[str, float]]  # most likely first; empty if the model has none
    question: Question | None = None

    def chosen(self, window: int) -> list[Move]:
        return [m for m in self.windows[window - 1] if m.chosen]


class PredictorLogic:
    """Observation, training hand-off and per-tick prediction for one household."""

    def __init__(self, household: Household, config: PredictorConfig | None = None,
                 prior: np.ndarray | None = None, questions: QuestionPolicy | None = None,
                 store: StateStore | None = None):
        self.household = household
        self.config = config or PredictorConfig()
        self.questions = questions
        if prior is None:  # nothing known yet: every node in the root until a scene graph says otherwise
            root = household.node_index.get("home", 0)
            prior = np.full(household.n_nodes, root, dtype=np.int64)
        self._prior = np.asarray(prior, dtype=np.int64)
        self.days: list[Day] = []  # finished days, oldest first
        self.log: DayLog | None = None
        self.model: Predictor | None = None
        self.model_name = ""
        self._days_at_fit = 0
        self._last_finished = -1  # day number of the last finished day; its late messages are dropped
        self._training = False
        self.dropped: dict[str, int] = {"unknown_node": 0, "unknown_label": 0, "bad_tick": 0, "late": 0}
        self.store = None  # set after restoring, so that restoring does not write back what it read
        if self.config.checkpoint:
            self.install(load_checkpoint(self.config.model, self.config.checkpoint, self.config.model_options))
        if store is not None:
            self._restore(store)
            self.store = store

    def _restore(self, store: StateStore) -> None:
        """Pick up the days, the model and the day in progress a previous run left in `store`."""
        saved = store.load(self.household)
        if saved.days:
            self.days = [d for _, d in saved.days][-self.config.keep_days:]
            self._last_finished = saved.days[-1][0]
            self._prior = self.days[-1].location[-1].copy()
        if saved.model is not None and self.model is None:
            if saved.model_name == self.config.model:
                self.install(saved.model)
                self._days_at_fit = len(self.days)
            else:
                log.info("saved model %s is not the configured %s: it will be refitted", saved.model_name,
                         self.config.model)
        if saved.today is not None and int(saved.today["day"]) > self._last_finished:
            self.log = DayLog.from_arrays(self.household, saved.today)
        log.info("restored %d days, model %s, day in progress: %s", len(self.days), self.model_name or "none",
                 self.log.day if self.log else "none")

    def persist(self) -> None:
        """Save the day in progress (call off the latency path, e.g. after publishing)."""
        if self.store is not None and self.log is not None:
            self.store.save_today(self.log.to_arrays())

    # -- observation ---------------------------------------------------------------------------
    @property
    def phase(self) -> str:
        return "assisting" if self.model else ("training" if self._training else "observing")

    def _log_for(self, day: int, tick: int) -> DayLog | None:
        """The log of `day`, finishing the current one if a later day begins; None for a past day."""
        if not 0 <= tick < self.household.n_ticks:
            self.dropped["bad_tick"] += 1
            return None
        if day <= self._last_finished or (self.log is not None and day < self.log.day):
            self.dropped["late"] += 1
            return None
        if self.log is not None and day > self.log.day:
            self._finish_day()
        if self.log is None:
            self.log = DayLog(self.household, day, self._prior)
        return self.log

    def _finish_day(self) -> None:
        done = self.log
        self.days.append(done.complete())
        if self.store is not None:
            self.store.save_day(done.day, self.days[-1], self.household)
        self.days = self.days[-self.config.keep_days:]
        self._prior = done.last_location
        self._last_finished = done.day
        self.log = None
        log.info("day %03d observed (%d graphs, %d labels); %d days kept", done.day,
                 done.graph_seen.sum(), done.label_seen.sum(), len(self.days))

    def observe_graph(self, day: int, tick: int, parents: Mapping[str, str]) -> None:
        """A scene graph {node name: parent name} at a tick; unknown names are counted and dropped."""
        log_ = self._log_for(day, tick)
        if log_ is None:
            return
        index, ids = self.household.node_index, {}
        for child, parent in parents.items():
            if child in index and parent in index:
                ids[index[child]] = index[parent]
            else:
                self.dropped["unknown_node"] += 1
        log_.add_graph(tick, ids)
        if tick == self.household.n_ticks - 1:
            self._finish_day()

    def observe_label(self, day: int, tick: int, label: str) -> None:
        """The activity label of the interval starting at `tick`; out-of-vocabulary reads `unknown`."""
        log_ = self._log_for(day, tick)
        if log_ is None:
            return
        if label not in self.household.activity_index:
            self.dropped["unknown_label"] += 1
            label = UNKNOWN
        log_.add_label(tick, self.household.activity_index[label])

    # -- training ------------------------------------------------------------------------------
    def train_job(self) -> TrainJob | None:
        """A fit to run now, if enough new days are in and none is running; mark it running."""
        cfg, n = self.config, len(self.days)
        if self._training or n < cfg.observe_days:
            return None
        if self.model is not None and (cfg.retrain_every_days <= 0 or n - self._days_at_fit < cfg.retrain_every_days):
            return None
        self._days_at_fit = n
        return self.job_on(self.days)

    def job_on(self, days: list[Day]) -> TrainJob:
        """A fit on `days` (the most recent `val_days` of them validate); marks training as running."""
        n_val = min(self.config.val_days, len(days) - 1)
        self._training = True
        return TrainJob(self.config.model, dict(self.config.model_options), self.household,
                        days[: len(days) - n_val], days[len(days) - n_val:], tune=self.config.tune)

    def install(self, model: Predictor) -> None:
        """Swap in a fitted model (from a TrainJob or a checkpoint); the next prediction uses it."""
        self.model, self.model_name, self._training = model, getattr(model, "name", type(model).__name__), False
        if hasattr(model, "warm_up"):  # one-time costs (a traced rollout) now, not on the next tick
            model.warm_up(self.household)
        if self.store is not None:
            self.store.save_model(self.model_name, model)
        log.info("model %s installed", self.model_name)

    def training_failed(self, error: BaseException) -> None:
        self._training = False
        log.error("training %s failed: %s", self.config.model, error)

    def fit_now(self) -> bool:
        """Train synchronously if a fit is due (tests, small baselines); True if a model was installed."""
        job = self.train_job()
        if job is None:
            return False
        try:
            self.install(job())
        except Exception as e:  # a failed fit leaves the previous model (or none) in place
            self.training_failed(e)
            raise
        return True

    # -- assistance ----------------------------------------------------------------------------
    def can_predict(self, tick: int) -> bool:
        """References 1..T-1-WINDOWS, as the models are trained and scored (r + 6 <= last tick)."""
        return self.model is not None and 1 <= tick <= self.household.n_ticks - 1 - WINDOWS

    def partial_day(self, day: int, tick: int) -> Day:
        log_ = self.log if self.log is not None and self.log.day == day else None
        if log_ is None:
            raise ValueError(f"no observations of day {day} (current: {self.log.day if self.log else None})")
        return log_.partial(tick)

    def predict(self, day: int, tick: int) -> TickPrediction | None:
        """The prediction at tick `tick` of `day` from what has been observed; None if not possible."""
        if not self.can_predict(tick) or self.log is None or self.log.day != day:
            return None
        partial = self.log.partial(tick)
        rel = self.model.predict_day(self.household, partial, np.array([tick]))
        question = None
        if self.questions is not None:
            question = self.questions.choose(self.model, self.household, partial, tick, rel)
        return self._to_prediction(day, tick, rel, question)

    def answered(self, day: int, tick: int, question: Question, answer: str) -> TickPrediction | None:
        """The prediction at `tick` given the resident's answer to `question` (hearth.queries); None
        when it cannot be used (no policy, another day by now, an answer that cannot be read): the
        prediction already published stands."""
        if self.questions is None or self.model is None or self.log is None or self.log.day != day:
            return None
        partial = self.log.partial(tick)
        try:
            rel = self.questions.condition(self.model, self.household, partial, tick, question, answer)
        except Exception as e:  # conditioning must never take the predictor down
            log.warning("conditioning on answer %r to %r failed: %s", answer, question.text, e)
            return None
        if rel is None:
            log.info("answer %r to %r not usable: prediction kept", answer, question.text)
            return None
        return self._to_prediction(day, tick, rel, question)

    def _to_prediction(self, day: int, tick: int, rel: Relocations, question: Question | None) -> TickPrediction:
        h, cfg = self.household, self.config
        chosen = self.model.decide(rel)[0]
        movable_names = h.names(h.movable)
        windows = []
        for w in range(WINDOWS):
            prob, dest = rel.prob[0, w], rel.dest[0, w]
            order = np.argsort(-prob, kind="stable")
            windows.append([Move(movable_names[m], h.nodes[int(dest[m])].name, float(prob[m]), bool(chosen[w, m]))
                            for m in order if prob[m] >= cfg.min_publish_prob or chosen[w, m]])
        nxt: list[tuple[str, float]] = []
        if rel.next_activity is not None:
            dist = np.asarray(rel.next_activity[0], dtype=np.float64)
            order = np.argsort(-dist, kind="stable")[: cfg.top_activities]
            nxt = [(h.activities[a], float(dist[a])) for a in order]
        minute = h.start_minute + tick * h.dt_minutes
        return TickPrediction(day, tick, minute, self.model_name, windows, nxt, question)

    def observe_day(self, day: int, source: Day) -> None:
        """Feed a whole recorded day tick by tick (observation from data, e.g. HOMER+ training days)."""
        for k in range(source.n_ticks):
            self.observe_label(day, k, self.household.activities[source.activity[k]])
            self.observe_graph(day, k, names_of(self.household, source.location[k]))


def names_of(household: Household, row: Iterable[int]) -> dict[str, str]:
    """{node name: parent name} of one scene-graph row of parent indices."""
    nodes = household.nodes
    return {nodes[i].name: nodes[int(p)].name for i, p in enumerate(row)}

"""Encoding households and days as tensors: the vocabulary, time code, candidate parents, priors.

Everything a model reads of a day goes through `encode_day`, which uses only what EVALUATION.md
allows at each tick t (location[0..t], activity[0..t-1], the clock); the one exception is
`DayTensors.target_act`, the unmasked labels that training uses as targets, never as inputs.

Candidates: each movable object m may only go to the parents it had on training days (`cand[m]`,
at most K of them) or to slot K, "elsewhere" (a place never seen for it). Restricting the decoder to
these slots is what makes the model fast (K ≤ 5 on HOMER+ instead of N = 81).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch

from hearth.data import Day, Household
from hearth.model.context import label_features, place_features
from hearth.model.base import WINDOWS

TIME_PERIODS = (10, 30, 60, 180, 360, 720, 1440)  # minutes; METHOD.md's 14-value time code
MAX_SINCE_MOVE = 36  # ticks; "time since last move" is capped (6 hours)
IGNORE = -100  # cross-entropy ignore_index: no target (beyond the end of the day)


def time_code(minutes) -> torch.Tensor:
    """(..., 14) sin and cos of the minute of day at the periods of METHOD.md."""
    m = torch.as_tensor(minutes, dtype=torch.float32)[..., None]
    angles = 2 * torch.pi * m / torch.tensor(TIME_PERIODS, dtype=torch.float32)
    return torch.cat([torch.sin(angles), torch.cos(angles)], dim=-1)


@dataclass
class Vocabulary:
    """What a model knows about its household: names, movable objects, candidate parents."""

    household: str
    node_names: list[str]
    activities: list[str]
    movable: np.ndarray  # (M,) node indices
    cand: np.ndarray  # (M, K) node index of candidate slot k, -1 where padded
    n_ticks: int = 109

    @classmethod
    def build(cls, household: Household, train_days: list[Day]) -> "Vocabulary":
        mv = household.movable
        loc = np.concatenate([d.location[:, mv] for d in train_days])  # (sum T, M)
        sets = [sorted(set(loc[:, j].tolist())) for j in range(len(mv))]
        K = max(len(s) for s in sets)
        cand = np.full((len(mv), K), -1, dtype=np.int64)
        for j, s in enumerate(sets):
            cand[j, : len(s)] = s
        return cls(household.name, [n.name for n in household.nodes], list(household.activities),
                   mv.copy(), cand, household.n_ticks)

    def check(self, household: Household) -> None:
        """Refuse a household whose vocabulary differs from the one this model was trained on."""
        names = [n.name for n in household.nodes]
        if names != self.node_names or list(household.activities) != self.activities:
            raise ValueError(f"model was trained on household {self.household!r}; "
                             f"{household.name!r} has other nodes or activities")

    @property
    def n_nodes(self) -> int:
        return len(self.node_names)

    @property
    def n_slots(self) -> int:  # K candidates + "elsewhere"
        return self.cand.shape[1] + 1

    def to_dict(self) -> dict:
        return {"household": self.household, "node_names": self.node_names, "activities": self.activities,
                "movable": self.movable.tolist(), "cand": self.cand.tolist(), "n_ticks": self.n_ticks}

    @classmethod
    def from_dict(cls, d: dict) -> "Vocabulary":
        return cls(d["household"], list(d["node_names"]), list(d["activities"]),
                   np.asarray(d["movable"], dtype=np.int64), np.asarray(d["cand"], dtype=np.int64),
                   int(d.get("n_ticks", 109)))

    def slots(self, location: np.ndarray) -> np.ndarray:
        """(T, M) candidate slot of every movable object's parent; K where it is none of them."""
        loc = location[:, self.movable]  # (T, M)
        hit = loc[:, :, None] == self.cand[None]  # (T, M, K)
        return np.where(hit.any(-1), hit.argmax(-1), self.cand.shape[1])


def future_slots(slot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, W, M) targets from a day's slots: `marg[t, k-1]` the slot at t+k, `first[t, k-1]` the
    first slot other than slot[t] within t+1 … t+k (slot[t] if none); IGNORE beyond the day."""
    T, M = slot.shape
    marg = np.full((T, WINDOWS, M), IGNORE, dtype=np.int64)
    first = np.full((T, WINDOWS, M), IGNORE, dtype=np.int64)
    for t in range(T - 1):
        cur = slot[t]
        f = cur.copy()
        moved = np.zeros(M, dtype=bool)
        for k in range(1, min(WINDOWS, T - 1 - t) + 1):
            nxt = slot[t + k]
            new = ~moved & (nxt != cur)
            f = np.where(new, nxt, f)
            moved |= new
            marg[t, k - 1], first[t, k - 1] = nxt, f
    return marg, first



class CountPrior:
    """Count tables from training days: where object m, in slot s at tick t, is k ticks later
    ("marg") and where it first goes within k ticks ("first", the slot s itself if it stays).

    `time[kind, m, s, t, k, d]`: counts over ticks within ±window of t; `act[kind, m, s, a, k, d]`:
    counts given the last finished activity a. A training day is given its leave-one-out prior (its
    own counts subtracted), so that the model cannot learn to trust a table that has seen the answer.
    """

    KINDS = ("marg", "first")

    def __init__(self, vocab: Vocabulary, window: int = 1, alpha: float = 1.0):
        self.vocab, self.window, self.alpha = vocab, window, alpha
        M, S, T, A = len(vocab.movable), vocab.n_slots, vocab.n_ticks, len(vocab.activities)
        self.time = np.zeros((2, M, S, T, WINDOWS, S), dtype=np.float32)
        self.act = np.zeros((2, M, S, A, WINDOWS, S), dtype=np.float32)

    def _counts(self, day: Day):
        slot = self.vocab.slots(day.location)  # (T, M)
        T, M = slot.shape
        time, act = np.zeros_like(self.time), np.zeros_like(self.act)
        last = np.concatenate([[0], day.activity[:-1]])  # the last finished label at tick t
        for kind, target in enumerate(future_slots(slot)):  # (T, W, M)
            t, k, m = np.nonzero(target != IGNORE)
            src, dst = slot[t, m], target[t, k, m]
            np.add.at(time, (kind, m, src, t, k, dst), 1.0)
            np.add.at(act, (kind, m, src, last[t], k, dst), 1.0)
        return self._smooth(time), act

    def _smooth(self, time: np.ndarray) -> np.ndarray:
        out = time.copy()
        for s in range(1, self.window + 1):
            out[:, :, :, s:] += time[:, :, :, :-s]
            out[:, :, :, :-s] += time[:, :, :, s:]
        return out

    def fit(self, days: list[Day]) -> "CountPrior":
        for d in days:
            time, act = self._counts(d)
            self.time += time
            self.act += act
        return self

    def features(self, day: Day, slot: np.ndarray, leave_out: bool, ticks: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Per reference tick t, step k, object m, for each kind: [log p(slot), log(1 + n)]. Returns
        the time-table features and the last-activity-table features (read with the day's labels;
        `DayTensors.prior` blanks them where the label is masked), each (T, W, M, 2(S+1)); with
        `ticks`, only those rows are filled (the rest zero: online prediction reads one tick)."""
        time, act = self.time, self.act
        if leave_out:
            own_time, own_act = self._counts(day)
            time, act = time - own_time, act - own_act
        T, M = slot.shape
        S = self.vocab.n_slots
        t, m = (np.arange(T) if ticks is None else np.asarray(ticks)), np.arange(M)
        last = np.concatenate([[0], day.activity[:-1]])[t]
        slot = slot[t]
        stay = np.eye(S, dtype=np.float32)[slot][:, :, None, :]  # (T', M, 1, S)
        out = []
        for table, index in ((time, t[:, None]), (act, last[:, None])):
            parts = []
            for kind in range(2):
                c = np.maximum(table[kind][m[None, :], slot, index], 0.0)  # (T, M, W, S)
                n = c.sum(-1, keepdims=True)
                p = (c + self.alpha * stay) / (n + self.alpha)
                parts += [np.log(p + 1e-4), np.log1p(n)]
            out.append(np.concatenate(parts, -1).transpose(0, 2, 1, 3).astype(np.float32))
        if ticks is not None:
            rows, out = out, [np.zeros((T,) + f.shape[1:], np.float32) for f in out]
            for full, f in zip(out, rows):
                full[t] = f
        return out[0], out[1]

    def blank(self, slot: np.ndarray, ticks: np.ndarray | None = None) -> np.ndarray:
        """(T, W, M, 2(S+1)) the last-activity features when the label is unknown: no counts, stay
        (with `ticks`, only those rows; the rest zero)."""
        S = self.vocab.n_slots
        rows = slot if ticks is None else slot[ticks]
        stay = np.eye(S, dtype=np.float32)[rows][:, None, :, :]
        one = np.concatenate([np.log(stay + 1e-4), np.zeros(stay.shape[:-1] + (1,), np.float32)], -1)
        f = np.concatenate([one, one], -1)
        f = np.broadcast_to(f, (rows.shape[0], WINDOWS) + f.shape[2:])
        if ticks is None:
            return f.astype(np.float32)
        out = np.zeros((slot.shape[0],) + f.shape[1:], np.float32)
        out[ticks] = f
        return out

    def state_dict(self) -> dict:
        return {"time": torch.from_numpy(self.time), "act": torch.from_numpy(self.act),
                "window": self.window, "alpha": self.alpha}

    @classmethod
    def from_state(cls, vocab: Vocabulary, d: dict) -> "CountPrior":
        p = cls(vocab, int(d["window"]), float(d["alpha"]))
        p.time, p.act = d["time"].numpy(), d["act"].numpy()
        return p


@dataclass
class DayTensors:
    """One day as the models read it. T ticks, N nodes, M movable, S slots, W windows."""

    name: str
    loc: torch.Tensor  # (T, N) long, parent node of every node
    slot: torch.Tensor  # (T, M) long, candidate slot of every movable object
    act: torch.Tensor  # (T,) long, observed (possibly masked) labels: inputs
    minutes: torch.Tensor  # (T,) long
    since_move: torch.Tensor  # (T, M) float in [0, 1], ticks since the object last moved / cap
    prior_time: torch.Tensor  # (T, W, M, 2(S+1)) count priors given slot and time of day
    prior_act_full: torch.Tensor  # (T, W, M, 2(S+1)) count priors given slot and the true last label
    prior_blank: torch.Tensor  # (T, W, M, 2(S+1)) the same when the last label is unknown
    ctx_place: torch.Tensor  # (T, 3M) day-so-far features from the locations (hearth.model.context)
    ctx_object: torch.Tensor  # (T, M, 2+S) per-object day-so-far features
    ctx_label: torch.Tensor  # (T, 5A+2) day-so-far features from the observed labels
    # training targets only, never inputs:
    target_act: torch.Tensor  # (T,) long, unmasked labels
    target_marg: torch.Tensor  # (T, W, M) slot at t+k (IGNORE past the end)
    target_first: torch.Tensor  # (T, W, M) first new slot within t+1 … t+k, or slot[t]

    @property
    def prior(self) -> torch.Tensor:
        """(T, W, M, 4(S+1)): [time marg, time first, act marg, act first], each [log p (S), log(1+n)],
        the last-activity ones blanked where activity[t-1] is not observed."""
        return self.prior_at(torch.arange(self.loc.shape[0]))

    def prior_at(self, ticks: torch.Tensor) -> torch.Tensor:
        """`prior` at some ticks only (B, W, M, 4(S+1))."""
        known = (self.act[(ticks - 1).clamp(min=0)] != 0) & (ticks > 0)  # activity[t-1] seen
        act = torch.where(known[:, None, None, None], self.prior_act_full[ticks], self.prior_blank[ticks])
        return torch.cat([self.prior_time[ticks], act], -1).float()

    def context_at(self, ticks: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Day-so-far features at some ticks: global (B, 3M + 5A + 2), per object (B, M, 2+S)."""
        return torch.cat([self.ctx_place[ticks], self.ctx_label[ticks]], -1), self.ctx_object[ticks]

    def observe(self, observed: np.ndarray) -> "DayTensors":
        """The same day with other observed labels (masking); priors and label features follow."""
        observed = np.asarray(observed)
        return replace(self, act=torch.as_tensor(observed, dtype=torch.long),
                       ctx_label=torch.from_numpy(label_features(observed, (self.ctx_label.shape[1] - 2) // 5)))


def since_last_move(location: np.ndarray) -> np.ndarray:
    """(T, M') ticks since each column last changed, counted causally and capped."""
    T = location.shape[0]
    ticks = np.arange(T)[:, None]
    moved = np.zeros(location.shape, dtype=bool)
    moved[1:] = location[1:] != location[:-1]
    last = np.maximum.accumulate(np.where(moved, ticks, 0), axis=0)  # tick of the latest move (0: none)
    return (np.minimum(ticks - last, MAX_SINCE_MOVE) / MAX_SINCE_MOVE).astype(np.float32)


def encode_day(vocab: Vocabulary, prior: CountPrior, day: Day, observed: np.ndarray | None = None,
               leave_out: bool = False, refs: np.ndarray | None = None) -> DayTensors:
    """`observed`: the labels the model may read (masked to unknown where unavailable);
    `leave_out`: the day is one of the prior's training days (use its leave-one-out prior);
    `refs`: only predict at these ticks (priors there only, no training targets, and the day cut
    after the last of them, since every input at a tick reads that tick and earlier ones only:
    fast online, where the day so far is short)."""
    observed = day.activity if observed is None else np.asarray(observed)
    if refs is not None:
        n = int(np.max(refs)) + 1
        day, observed = Day(day.name, day.minutes[:n], day.activity[:n], day.location[:n]), observed[:n]
    slot = vocab.slots(day.location)
    p_time, p_act = prior.features(day, slot, leave_out, refs)
    if refs is None:
        marg, first = future_slots(slot)
    else:
        marg = first = np.full((slot.shape[0], WINDOWS, slot.shape[1]), IGNORE, dtype=np.int64)
    place, per_object = place_features(slot, vocab.n_slots)

    def store(a: np.ndarray) -> torch.Tensor:
        if refs is None:
            return torch.from_numpy(a).half()
        a[refs] = a[refs].astype(np.float16)  # the same rounding, on the rows that are read only
        return torch.from_numpy(a)

    return DayTensors(
        name=day.name,
        loc=torch.from_numpy(np.array(day.location, dtype=np.int64)),
        slot=torch.from_numpy(slot.astype(np.int64)),
        act=torch.from_numpy(np.array(observed, dtype=np.int64)),
        minutes=torch.from_numpy(np.array(day.minutes, dtype=np.int64)),
        since_move=torch.from_numpy(since_last_move(day.location[:, vocab.movable])),
        # stored in half precision (log-probabilities and log-counts need no more): a third of the
        # memory of the training days; online (refs) the conversion is not worth its time
        prior_time=store(p_time), prior_act_full=store(p_act), prior_blank=store(prior.blank(slot, refs)),
        ctx_place=torch.from_numpy(place), ctx_object=torch.from_numpy(per_object),
        ctx_label=torch.from_numpy(label_features(observed, len(vocab.activities))),
        target_act=torch.from_numpy(np.array(day.activity, dtype=np.int64)),
        target_marg=torch.from_numpy(marg), target_first=torch.from_numpy(first),
    )


def mask_labels(activity: np.ndarray, availability: float, rng: np.random.Generator, unknown: int = 0):
    """Each label independently replaced by `unknown` with probability 1 - availability."""
    keep = rng.random(len(activity)) < availability
    return np.where(keep, activity, unknown)

"""Training loop shared by SLaTe-PRO and STOT: masking per epoch, validation F1, early stopping.

A network here is an nn.Module with `losses(day_tensors, generator) -> {name: loss}`,
`total_loss(losses)` and `predict(day_tensors, refs) -> (marginals, activity probabilities)`.
Validation days are the training days' own hold-out (never the days you report).
"""

from __future__ import annotations

import copy
import logging
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from hearth.data import Day, Household
from hearth.model.base import WINDOWS
from hearth.model.features import CountPrior, DayTensors, Vocabulary, encode_day, mask_labels
from hearth.model.inference import THRESHOLD_RULES, first_move_relocations, next_activity, relocations, tune_thresholds

log = logging.getLogger(__name__)

AVAILABILITY_LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)
HEADLINE_WINDOW = 3  # 30 minutes
LR_SCHEDULES = ("constant", "cosine")


@dataclass
class TrainConfig:
    epochs: int = 30  # at most; early stopping may end sooner (15 capped B and C while still improving)
    lr: float = 2e-3
    lr_schedule: str = "constant"  # or "cosine": decayed per step to 0 over `epochs` (early stopping may end sooner)
    weight_decay: float = 0.0
    patience: int = 6  # epochs without a better validation F1 before stopping
    validate_from: int = 10  # the first epoch scored on the hold-out (and the last is always): in every
    # run so far hold-out F1 rose through the first ten epochs (best epochs 15-29), so scoring them
    # only cost time (3-6 CPU-s an epoch)
    seed: int = 0
    availability: float | None = None  # fixed label availability, or None: drawn per day per epoch
    val_availability: tuple = (0.0, 1.0)  # early stopping: the mean hold-out F1 over these
    threshold_availability: tuple = AVAILABILITY_LEVELS  # decision thresholds and blend: hold-out pooled over these
    threshold_rule: str = "half_best"  # how the pooled hold-out gives each window's threshold (inference.decision_threshold)
    grad_clip: float = 1.0
    ema_decay: float = 0.99  # > 0: validate and keep a moving average of the weights (per step; 0: the last step's)
    threads: int = 1  # on 2 shared cores one thread was 3x faster than two (no spinning workers)
    max_minutes: float | None = None  # optional wall-clock budget (makes a run depend on machine load)

    def __post_init__(self):
        if self.validate_from < 0:
            raise ValueError(f"validate_from must be at least 0, got {self.validate_from}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"lr_schedule must be one of {LR_SCHEDULES}, got {self.lr_schedule!r}")
        if not 0.0 <= self.ema_decay < 1.0:
            raise ValueError(f"ema_decay must be in [0, 1), got {self.ema_decay}")
        if self.threshold_rule not in THRESHOLD_RULES:
            raise ValueError(f"threshold_rule must be one of {THRESHOLD_RULES}, got {self.threshold_rule!r}")

    def to_dict(self) -> dict:
        return asdict(self)


def ground_truth_and_refs(household: Household, day: Day) -> tuple[np.ndarray, np.ndarray]:
    """References 1 … T-7 and their ground truth (R, W, M), counted as EVALUATION.md says."""
    from hearth.eval.metrics import ground_truth, reference_ticks  # lazy: hearth.eval imports models

    refs = reference_ticks(day.n_ticks)
    return refs, ground_truth(household, day, refs)


BLEND_GRID = (0.0, 0.2, 0.4, 0.6)


def prior_probabilities(dt: DayTensors, refs: torch.Tensor, kind: int) -> torch.Tensor:
    """(R, W, M, S) the count priors' own distribution (kind 0: location, 1: first move): the time
    table's, averaged with the last-activity table's where that label is observed."""
    S = dt.prior_time.shape[-1] // 2 - 1
    blocks = dt.prior_at(refs).unflatten(-1, (4, S + 1))[..., :S].exp()  # (R, W, M, 4, S)
    time, act = blocks[..., kind, :], blocks[..., 2 + kind, :]
    known = (dt.act[refs - 1] != 0)[:, None, None, None]
    p = torch.where(known, (time + act) / 2, time)
    return p / p.sum(-1, keepdim=True)


def predict_tensors(net: nn.Module, vocab: Vocabulary, dt: DayTensors, refs: np.ndarray, idle: int,
                    blend: float = 0.0, cache=None, out: dict | None = None):
    """Relocations (and next activity, where the network models labels) at every reference.

    `blend` > 0 mixes the network's distribution with the count priors' (an ensemble with a lookup
    table; the weight is chosen on the hold-out days). `out`: the network's `predict` for these
    references, when it was already run (several blends of one network)."""
    refs_t = torch.as_tensor(refs, dtype=torch.long)
    out = net.predict(dt, refs_t, cache) if out is None else out
    nxt = next_activity(out["act"], dt.act[refs_t - 1], idle) if "act" in out else None
    first = net.cfg.relocation == "first_move"
    q = out["first" if first else "marg"]
    if blend > 0:
        q = (1 - blend) * q + blend * prior_probabilities(dt, refs_t, 1 if first else 0)
    if first:
        return first_move_relocations(q, dt.slot[refs_t], vocab.cand, refs, nxt)
    return relocations(q, dt.slot[refs_t], vocab.cand, refs, nxt)


class ValidationSet:
    """Validation days encoded once per availability (seeded masks), with their ground truth."""

    def __init__(self, household: Household, vocab: Vocabulary, prior: CountPrior, days: list[Day], levels,
                 seed: int):
        self.vocab, self.levels = vocab, tuple(levels)
        self.refs = {d.name: ground_truth_and_refs(household, d)[0] for d in days}
        self.truth = {d.name: ground_truth_and_refs(household, d)[1] for d in days}
        rng = np.random.default_rng(seed + 7919)
        self.encoded = {}
        for p in self.levels:
            self.encoded[p] = [encode_day(vocab, prior, d, mask_labels(d.activity, p, rng)) for d in days]
        self.days = days

    def network_outputs(self, net: nn.Module) -> dict:
        """{level: [the network's `predict` of each day]}: what every blend of it shares."""
        net.eval()
        with torch.no_grad():
            out = {p: [_kept(net.predict(dt, torch.as_tensor(self.refs[dt.name], dtype=torch.long)), net)
                       for dt in self.encoded[p]] for p in self.levels}
        net.train()
        return out

    def predictions(self, net: nn.Module, idle: int, blend: float = 0.0, outputs: dict | None = None) -> dict:
        """{level: [Relocations of each day]}; `outputs` from `network_outputs` spare the network."""
        net.eval()
        out = {p: [predict_tensors(net, self.vocab, dt, self.refs[dt.name], idle, blend,
                                   out=outputs[p][i] if outputs is not None else None)
                   for i, dt in enumerate(self.encoded[p])] for p in self.levels}
        net.train()
        return out

    def score(self, net: nn.Module, idle: int, blend: float = 0.0, rule: str = "best",
              outputs: dict | None = None) -> tuple[float, dict, np.ndarray]:
        """(mean headline F1 over levels at thresholds tuned on these days, {level: F1}, thresholds
        from all levels pooled by `rule`)."""
        preds = self.predictions(net, idle, blend, outputs)
        truths = [self.truth[d.name] for d in self.days]
        per = {}
        for p, rels in preds.items():
            _, f = tune_thresholds(rels, truths)
            per[p] = float(f[HEADLINE_WINDOW - 1])
        pooled = [r for p in self.levels for r in preds[p]]
        th, _ = tune_thresholds(pooled, truths * len(self.levels), rule)
        return float(np.mean(list(per.values()))), per, th


def blend_grid(net: nn.Module) -> tuple:
    """Blend weights to try: only a model that reads the count priors is blended with them (STOT as
    published does not see them, nor the labels the last-activity table is indexed by)."""
    return BLEND_GRID if getattr(net.cfg, "use_prior", False) else (0.0,)


def choose_blend(net: nn.Module, val: ValidationSet, idle: int, grid=BLEND_GRID, rule: str = "best") -> dict:
    """The prior blend weight with the best hold-out F1, and its thresholds (by `rule`). The network
    runs once per day and level; each weight only mixes its output with the priors'."""
    trials = []
    outputs = val.network_outputs(net) if len(grid) > 1 else None
    for b in grid:
        f1, per, th = val.score(net, idle, b, rule, outputs)
        trials.append({"blend": b, "val_f1": f1, "val_f1_by_availability": per, "thresholds": th})
    best = max(trials, key=lambda t: t["val_f1"])
    return {"blend": best["blend"], "thresholds": best["thresholds"], "val_f1": best["val_f1"],
            "blend_trials": [{k: v for k, v in t.items() if k != "thresholds"} for t in trials]}


def _kept(out: dict, net: nn.Module) -> dict:
    """The heads of a `predict` output that `predict_tensors` reads (the rest would only hold memory)."""
    first = net.cfg.relocation == "first_move"
    return {k: v for k, v in out.items() if k == "act" or k == ("first" if first else "marg")}


def split_validation(train_days: list[Day], val_days: list[Day], fraction: float = 0.1):
    """Use the given validation days, or hold out the last `fraction` of the training days."""
    if val_days:
        return train_days, val_days
    n = max(1, int(round(len(train_days) * fraction)))
    return train_days[:-n], train_days[-n:]


def train(net: nn.Module, vocab: Vocabulary, prior: CountPrior, household: Household, train_days: list[Day],
          val_days: list[Day], cfg: TrainConfig, progress: bool = True) -> dict:
    """Train `net` in place (best validation state restored); returns history and thresholds."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    idle = household.activity_index.get("idle", 0)
    encoded = [encode_day(vocab, prior, d, leave_out=True) for d in train_days]
    val = ValidationSet(household, vocab, prior, val_days, cfg.val_availability, cfg.seed)
    # foreach kernels (here and in clipping, averaging): bitwise the per-tensor loop, fewer calls
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, foreach=True)
    ema = WeightAverage(net, cfg.ema_decay) if cfg.ema_decay > 0 else None
    schedule = (torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs * len(encoded))
                if cfg.lr_schedule == "cosine" else None)
    best = {"f1": -1.0, "epoch": -1, "state": copy.deepcopy(net.state_dict()), "thresholds": np.full(WINDOWS, 0.5)}
    history = []
    start, cpu_start = time.monotonic(), time.process_time()
    bar = _progress(progress)
    task = bar.add_task("train", total=cfg.epochs * len(encoded), info="") if bar else None
    try:
        for epoch in range(cfg.epochs):
            sums: dict[str, float] = {}
            for i in rng.permutation(len(encoded)):
                p = cfg.availability if cfg.availability is not None else rng.choice(AVAILABILITY_LEVELS)
                dt = encoded[i].observe(mask_labels(train_days[i].activity, p, rng))
                losses = net.losses(dt, gen)
                total = net.total_loss(losses)
                opt.zero_grad()
                total.backward()
                nn.utils.clip_grad_norm_(net.parameters(), cfg.grad_clip, foreach=True)
                opt.step()
                if schedule is not None:
                    schedule.step()
                if ema is not None:
                    ema.update(net)
                for k, v in losses.items():
                    sums[k] = sums.get(k, 0.0) + float(v.detach()) / len(encoded)
                if bar:
                    bar.advance(task)
            over_budget = cfg.max_minutes is not None and (time.monotonic() - start) / 60 > cfg.max_minutes
            entry = {"epoch": epoch, "losses": sums, "val_f1": None, "lr": opt.param_groups[0]["lr"]}  # at its end
            if epoch >= cfg.validate_from or epoch == cfg.epochs - 1 or over_budget:
                scored = ema.net if ema is not None else net
                f1, per, th = val.score(scored, idle)
                entry.update(val_f1=f1, val_f1_by_availability=per)
                if f1 > best["f1"]:
                    best.update(f1=f1, epoch=epoch, state=copy.deepcopy(scored.state_dict()), thresholds=th)
                msg = (f"epoch {epoch} val F1 {f1:.3f} ({', '.join(f'{int(p*100)}%={v:.3f}' for p, v in per.items())})"
                       f" best {best['f1']:.3f}@{best['epoch']}")
            else:
                msg = f"epoch {epoch} (hold-out scored from epoch {cfg.validate_from})"
            entry["seconds"] = time.monotonic() - start
            history.append(entry)
            info = " ".join(f"{k}={v:.3f}" for k, v in sums.items())
            if bar:
                bar.update(task, info=f"{msg} | {info}")
                bar.console.print(msg)
            log.info("%s | %s", msg, info)
            if best["epoch"] >= 0 and epoch - best["epoch"] >= cfg.patience:
                break
            if over_budget:
                log.warning("stopping at the %.1f-minute budget", cfg.max_minutes)
                break
    finally:
        if bar:
            bar.stop()
    net.load_state_dict(best["state"])
    if tuple(cfg.threshold_availability) != tuple(cfg.val_availability):
        val = ValidationSet(household, vocab, prior, val_days, cfg.threshold_availability, cfg.seed)
    blend = choose_blend(net, val, idle, blend_grid(net), cfg.threshold_rule)
    return {"history": history, "best_epoch": best["epoch"], "best_val_f1": blend["val_f1"],
            "network_val_f1": best["f1"], "thresholds": blend["thresholds"], "blend": blend["blend"],
            "blend_trials": blend["blend_trials"], "seconds": time.monotonic() - start,
            "cpu_seconds": time.process_time() - cpu_start}


class WeightAverage:
    """An exponential moving average of a network's parameters, updated after every optimiser step
    (Polyak averaging: a smoother point than the last step's weights, at no cost at inference)."""

    def __init__(self, net: nn.Module, decay: float):
        self.net, self.decay = copy.deepcopy(net), decay

    @torch.no_grad()
    def update(self, net: nn.Module) -> None:
        torch._foreach_lerp_(list(self.net.parameters()), list(net.parameters()), 1.0 - self.decay)


def _progress(enabled: bool):
    if not enabled:
        return None
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("{task.fields[info]}"), transient=False)
    bar.start()
    return bar

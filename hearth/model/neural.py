"""The Predictor face of the neural models: fit, predict_day, save and load checkpoints.

`SlateProPredictor` ("slatepro") and `StotPredictor` ("stot") differ only in the network and its
config; vocabulary, count priors, training, thresholds and checkpoints are shared here.
"""

from __future__ import annotations

import resource
from dataclasses import fields
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from hearth.data import Day, Household
from hearth.model import checkpoint
from hearth.model.base import Predictor, Relocations, register
from hearth.model.features import CountPrior, Vocabulary, encode_day
from hearth.model.slatepro import LatentCache, SlatePro, SlateProConfig
from hearth.model.stot import Stot, StotConfig
from hearth.model.training import (TrainConfig, ValidationSet, blend_grid, choose_blend, predict_tensors,
                                   split_validation, train)


def _from_dict(cls, d: dict | None):
    d = dict(d or {})
    known = {f.name for f in fields(cls)}
    unknown = set(d) - known
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown options {sorted(unknown)}; known: {sorted(known)}")
    return cls(**d)


class NeuralPredictor(Predictor):
    net_class: ClassVar[type]
    config_class: ClassVar[type]
    cv_folds = 1  # hearth.eval.tuning: one hold-out split of the training days (training is costly)

    def __init__(self, config: dict | None = None, train_config: dict | None = None, progress: bool = False,
                 checkpoint: str | None = None):
        super().__init__()
        self.config = _from_dict(self.config_class, config)
        self.train_config = _from_dict(TrainConfig, train_config)
        self.progress = progress
        self.net = self.vocab = self.prior = None
        self.blend = 0.0  # weight of the count priors' own distribution (chosen on hold-out days)
        self.latents = LatentCache()  # encoded ticks, for the online predictor's one-tick calls
        self.summary: dict = {}
        if checkpoint:
            self._load_into(checkpoint)

    # ---- training ----
    def fit(self, household: Household, train_days: list[Day], val_days: list[Day]) -> None:
        """Train on `train_days`; early stopping and thresholds on `val_days` (or, when none are
        given, on the last 10 % of the training days). Priors count the training days only."""
        train_days, val_days = split_validation(train_days, val_days)
        torch.manual_seed(self.train_config.seed)
        self.vocab = Vocabulary.build(household, train_days + val_days)
        self.prior = CountPrior(self.vocab).fit(train_days)
        self.net = self.net_class(self.config, self.vocab)
        self.latents.clear()
        result = train(self.net, self.vocab, self.prior, household, train_days, val_days, self.train_config,
                       self.progress)
        self.thresholds = np.asarray(result["thresholds"], dtype=np.float64)
        self.blend = float(result["blend"])
        self.summary = {k: result[k] for k in ("best_epoch", "best_val_f1", "network_val_f1", "blend_trials",
                                               "seconds", "cpu_seconds")}
        self.summary["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
        self.summary["history"] = result["history"]
        self.summary["train_days"] = [d.name for d in train_days]
        self.summary["val_days"] = [d.name for d in val_days]
        self.net.eval()

    def retune(self, household: Household, holdout_days: list[Day]) -> dict:
        """Choose the prior blend and thresholds again on hold-out days (the network is unchanged);
        the same step that ends `fit`."""
        val = ValidationSet(household, self.vocab, self.prior, holdout_days, self.train_config.threshold_availability,
                            self.train_config.seed)
        out = choose_blend(self.net, val, household.activity_index.get("idle", 0), blend_grid(self.net),
                           self.train_config.threshold_rule)
        self.net.eval()
        self.thresholds, self.blend = np.asarray(out["thresholds"], dtype=np.float64), float(out["blend"])
        self.summary.update(best_val_f1=out["val_f1"], blend_trials=out["blend_trials"])
        return out

    # ---- inference ----
    def predict_day(self, household: Household, day: Day, refs: np.ndarray) -> Relocations:
        if self.net is None:
            raise RuntimeError(f"{self.name}: not trained; fit() or load a checkpoint first")
        self.vocab.check(household)
        refs = np.asarray(refs)
        dt = encode_day(self.vocab, self.prior, day, refs=refs)
        idle = household.activity_index.get("idle", 0)
        return predict_tensors(self.net, self.vocab, dt, refs, idle, self.blend, self.latents)

    def warm_up(self, household: Household) -> None:
        """One prediction on a made-up day, so that one-time costs (tracing the one-reference
        rollout: about a second) are paid at installation rather than on a live tick."""
        T = household.n_ticks
        day = Day("warm-up", household.start_minute + household.dt_minutes * np.arange(T), np.zeros(T, np.int64),
                  np.zeros((T, household.n_nodes), np.int64))
        self.predict_day(household, day, np.array([T // 2]))
        self.latents.clear()

    # ---- checkpoints ----
    def save(self, path: str | Path) -> Path:
        return checkpoint.save(path, {
            "model": self.name, "config": self.config.to_dict(), "train_config": self.train_config.to_dict(),
            "vocab": self.vocab.to_dict(), "prior": self.prior.state_dict(), "state_dict": self.net.state_dict(),
            "thresholds": self.thresholds, "blend": self.blend, "summary": {k: v for k, v in self.summary.items() if k != "history"},
        })

    @classmethod
    def load(cls, path: str | Path) -> "NeuralPredictor":
        """The predictor a checkpoint holds (as `hearth eval --checkpoint` calls it)."""
        return cls(checkpoint=str(path))

    def _load_into(self, path: str | Path) -> None:
        d = checkpoint.load(path)
        if d["model"] != self.name:
            raise checkpoint.CheckpointError(f"{path}: a {d['model']!r} checkpoint, not {self.name!r}")
        config = dict(d["config"])
        if self.name == "slatepro":
            config.setdefault("use_context", False)  # checkpoints from before the context head
        self.config = _from_dict(self.config_class, config)
        self.train_config = _from_dict(TrainConfig, {"ema_decay": 0.0, **d["train_config"]})  # before the average
        self.vocab = Vocabulary.from_dict(d["vocab"])
        self.prior = CountPrior.from_state(self.vocab, d["prior"])
        self.net = self.net_class(self.config, self.vocab)
        self.net.load_state_dict(d["state_dict"])
        self.net.eval()
        self.latents.clear()
        self.thresholds = np.asarray(d["thresholds"], dtype=np.float64)
        self.blend = float(d.get("blend", 0.0))
        self.summary = dict(d.get("summary", {}))


@register
class SlateProPredictor(NeuralPredictor):
    name = "slatepro"
    net_class, config_class = SlatePro, SlateProConfig


@register
class StotPredictor(NeuralPredictor):
    name = "stot"
    net_class, config_class = Stot, StotConfig


def load_predictor(path: str | Path) -> NeuralPredictor:
    """Whichever neural predictor the checkpoint holds."""
    name = checkpoint.load(path)["model"]
    cls = {"slatepro": SlateProPredictor, "stot": StotPredictor}.get(name)
    if cls is None:
        raise checkpoint.CheckpointError(f"{path}: unknown model {name!r}")
    return cls(checkpoint=str(path))

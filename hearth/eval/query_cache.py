"""What a cached day of query results depends on, as one content hash (hearth.eval.queries).

A cached day is reused only when everything that made it is the same: the model's content (for
the neural predictors the weights, configuration, vocabulary, count priors, decision thresholds
and prior blend, i.e. what a checkpoint holds, whatever file it came from; for any other predictor
its pickled state), the query configuration, the training days answers are counted on, the day's
own data, and the source of the code that computes it (hearth.queries, hearth.model, the masking
and ground truth). A predictor whose content cannot be hashed is never cached.
"""

from __future__ import annotations

import functools
import hashlib
import json
import pickle
from dataclasses import asdict
from pathlib import Path

import numpy as np

from hearth.data import Day, Household

_HEARTH = Path(__file__).resolve().parents[1]
_CODE = ("queries", "model", "eval/queries.py", "eval/masking.py", "eval/metrics.py")


def _update(h, value) -> None:
    """Feed a nested value of plain types, numpy arrays and torch tensors to the hash."""
    import torch

    if isinstance(value, torch.Tensor):
        value = value.detach().cpu().numpy()
    if isinstance(value, np.ndarray):
        h.update(f"{value.dtype}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, dict):
        for k in sorted(value, key=str):
            h.update(str(k).encode())
            _update(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(f"[{len(value)}".encode())
        for v in value:
            _update(h, v)
    else:
        h.update(json.dumps(value, default=str).encode())


def model_hash(predictor) -> str | None:
    """Content hash of a fitted predictor; None when it cannot be hashed (then nothing is cached)."""
    h = hashlib.sha256()
    net = getattr(predictor, "net", None)
    if net is not None and hasattr(predictor, "vocab"):
        _update(h, {"name": predictor.name, "config": predictor.config.to_dict(), "vocab": predictor.vocab.to_dict(),
                    "prior": predictor.prior.state_dict(), "state_dict": net.state_dict(),
                    "thresholds": np.asarray(predictor.thresholds, dtype=np.float64),
                    "blend": float(getattr(predictor, "blend", 0.0) or 0.0)})
        return h.hexdigest()
    try:
        h.update(pickle.dumps(predictor))
    except Exception:  # noqa: BLE001 — anything unpicklable is simply not cached
        return None
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_hash() -> str:
    """Of the source as this process first read it (an edit while a run goes on does not relabel it)."""
    h = hashlib.sha256()
    for part in _CODE:
        p = _HEARTH / part
        for f in sorted(p.rglob("*.py")) if p.is_dir() else [p]:
            h.update(str(f.relative_to(_HEARTH)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def run_key(predictor, config, answer_days: list[Day] | None, extra: dict | None = None) -> str | None:
    """Hash of everything a day's result depends on except the day itself; None: do not cache."""
    m = model_hash(predictor)
    if m is None:
        return None
    h = hashlib.sha256()
    _update(h, {"model": m, "code": code_hash(), "config": asdict(config), "extra": extra or {},
                "answer_days": [(d.name, day_hash(d)) for d in answer_days or []]})
    return h.hexdigest()


def day_hash(day: Day) -> str:
    h = hashlib.sha256()
    _update(h, [day.name, day.minutes, day.activity, day.location])
    return h.hexdigest()


def day_path(cache: Path, run: str, household: Household, day: Day, availability: float, seed: int) -> Path:
    h = hashlib.sha256(f"{run}{day_hash(day)}".encode()).hexdigest()[:20]
    return cache / f"{household.name}_{day.name}_a{availability:g}_s{seed}_{h}.pkl"

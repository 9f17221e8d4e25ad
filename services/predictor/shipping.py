"""Fitted predictors as bytes that can cross the hub-cloud link, and the hub's checks before use.

No bus, no protobuf: services/predictor/cloud.py turns a `Checkpoint` into hearth.v1.ModelCheckpoint.

Two payload formats, both loadable without running code from the sender (no pickle: a checkpoint
comes from another machine, and the hub must not let the cloud command it):
- "hearth-checkpoint": the neural models' own file (hearth/model/checkpoint.py, read with torch's
  weights_only loader), loaded with `build(model, checkpoint=path)`;
- "arrays": count baselines (lookup, markov, fremen, persistence): their attributes as an .npz of
  plain arrays (read with allow_pickle=False) plus a JSON tree naming them; the only objects it may
  rebuild are the registered predictor class and `States`.
"""

from __future__ import annotations

import hashlib
import io
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hearth.data import Day, Household
from hearth.model import Predictor, build, names
from hearth.model.baselines.common import States

SCHEMA = 1
NEURAL, ARRAYS = "hearth-checkpoint", "arrays"
_OBJECTS = {"States": States}  # the only classes an "arrays" payload may rebuild (besides the model)


class CheckpointRefused(ValueError):
    """A shipped checkpoint the hub will not use; the message says why."""


@dataclass
class Checkpoint:
    model: str
    version: int
    payload: bytes
    format: str
    vocabulary: str
    trained_on: list[str] = field(default_factory=list)
    sha256: str = ""
    schema: int = SCHEMA
    made_ns: int = 0  # wall clock when the cloud made it (for the shipping delay)

    def __post_init__(self):
        if not self.sha256:
            self.sha256 = digest(self.payload)


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def vocabulary_id(household: Household) -> str:
    """SHA-256 of what a fitted model depends on: node tree, activities, the tick clock."""
    d = {"nodes": [[n.name, n.cls, n.category, n.movable] for n in household.nodes], "activities": list(household.activities),
         "clock": [household.start_minute, household.dt_minutes, household.end_minute]}
    return digest(json.dumps(d, separators=(",", ":")).encode())


# ---------------------------------------------------------------------------------------------
# Model <-> bytes

def _to_tree(x, arrays: list[np.ndarray]):
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        if x.dtype == object:
            raise ValueError("object arrays cannot be shipped")
        arrays.append(np.ascontiguousarray(x))
        return {"__array__": len(arrays) - 1}
    if isinstance(x, (list, tuple)):
        return {"__list__": [_to_tree(v, arrays) for v in x]}
    if isinstance(x, dict):
        if not all(isinstance(k, str) for k in x):
            raise ValueError("only str-keyed dicts can be shipped")
        return {"__dict__": {k: _to_tree(v, arrays) for k, v in x.items()}}
    name = type(x).__name__
    if _OBJECTS.get(name) is type(x):
        return {"__object__": name, "state": _to_tree(vars(x), arrays)}
    raise ValueError(f"cannot ship a {type(x).__module__}.{name}")


def _from_tree(t, arrays):
    if not isinstance(t, dict):
        return t
    if "__array__" in t:
        return arrays[f"a{int(t['__array__'])}"]
    if "__list__" in t:
        return [_from_tree(v, arrays) for v in t["__list__"]]
    if "__dict__" in t:
        return {str(k): _from_tree(v, arrays) for k, v in t["__dict__"].items()}
    if "__object__" in t:
        cls = _OBJECTS.get(t["__object__"])
        if cls is None:
            raise ValueError(f"object {t['__object__']!r} is not allowed in a checkpoint")
        obj = cls.__new__(cls)
        obj.__dict__.update(_from_tree(t["state"], arrays))
        return obj
    raise ValueError("malformed tree node")


def encode_model(model: Predictor) -> tuple[str, bytes]:
    """(format, payload) of a fitted predictor."""
    if hasattr(model, "net") and hasattr(model, "save"):  # the neural models: their own checkpoint file
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "model.pt"
            model.save(path)
            return NEURAL, path.read_bytes()
    arrays: list[np.ndarray] = []
    tree = _to_tree(vars(model), arrays)
    buf = io.BytesIO()
    np.savez_compressed(buf, __tree__=np.array(json.dumps(tree)), **{f"a{i}": a for i, a in enumerate(arrays)})
    return ARRAYS, buf.getvalue()


def decode_model(name: str, fmt: str, payload: bytes) -> Predictor:
    """The predictor a payload holds; ValueError (or the loader's own error) if it cannot be read."""
    if name not in names():
        raise ValueError(f"unknown model {name!r}")
    if fmt == NEURAL:
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "model.pt"
            path.write_bytes(payload)
            return build(name, checkpoint=str(path))
    if fmt != ARRAYS:
        raise ValueError(f"unknown checkpoint format {fmt!r}")
    with np.load(io.BytesIO(payload), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    tree = json.loads(str(arrays.pop("__tree__")))
    model = build(name)
    model.__dict__.update(_from_tree(tree, arrays))
    return model


def make(model: Predictor, household: Household, version: int, trained_on: list[str], made_ns: int = 0) -> Checkpoint:
    fmt, payload = encode_model(model)
    return Checkpoint(getattr(model, "name", type(model).__name__), int(version), payload, fmt,
                      vocabulary_id(household), list(trained_on), made_ns=made_ns)


# ---------------------------------------------------------------------------------------------
# The hub's checks

def score(model: Predictor, household: Household, days: list[Day]) -> float:
    """Mean F1 over windows 1..6 on whole days (the evaluator's counting)."""
    from hearth.eval.metrics import f1
    from hearth.eval.protocol import evaluate

    return float(f1(evaluate(model, household, days, keep=False).counts).mean())


def verify(ck: Checkpoint, household: Household, *, check_days: list[Day] = (), current: Predictor | None = None,
           gate: bool = False, tolerance: float = 0.0) -> tuple[Predictor, str]:
    """The predictor a shipped checkpoint holds, once it passes every check, and a note of how it
    scored; CheckpointRefused saying why otherwise. Checks: envelope schema, SHA-256 of the payload,
    household vocabulary, model known, payload loads, it predicts a day with the right shapes, and
    (gate=True, with a current model and check days) mean F1 on check_days no worse than current's
    minus tolerance."""
    if ck.schema != SCHEMA:
        raise CheckpointRefused(f"envelope schema {ck.schema}, this hub reads {SCHEMA}")
    if digest(ck.payload) != ck.sha256:
        raise CheckpointRefused(f"sha256 mismatch (payload {digest(ck.payload)[:12]}, announced {ck.sha256[:12]})")
    if ck.vocabulary != vocabulary_id(household):
        raise CheckpointRefused("fitted on another household vocabulary")
    try:
        model = decode_model(ck.model, ck.format, ck.payload)
    except Exception as e:  # any loader error: the checkpoint is unusable, the hub goes on with its model
        raise CheckpointRefused(f"does not load: {type(e).__name__}: {e}") from None
    probe = list(check_days)[-1:] or [_still_day(household)]
    try:
        from hearth.eval.metrics import reference_ticks

        all_refs = reference_ticks(household.n_ticks)
        refs = all_refs[[0, len(all_refs) // 2, -1]]  # a smoke test: SLaTe-PRO takes ~50 ms a reference
        rel = model.predict_day(household, probe[0], refs)
        if rel.prob.shape != (len(refs), 6, len(household.movable)):
            raise ValueError(f"predicted shape {rel.prob.shape}")
        model.decide(rel)
    except Exception as e:
        raise CheckpointRefused(f"does not predict: {type(e).__name__}: {e}") from None
    note = ""
    if gate and current is not None and check_days:
        new, old = score(model, household, list(check_days)), score(current, household, list(check_days))
        note = f"F1 {new:.3f} vs current {old:.3f} on the hub's last {len(check_days)} days"
        if new < old - tolerance:
            raise CheckpointRefused(f"scores worse than the model in use: {note}")
    return model, note


def _still_day(household: Household) -> Day:
    """A day where nothing moves (for the probe when the hub has observed no day yet)."""
    T, N = household.n_ticks, household.n_nodes
    location = np.full((T, N), household.node_index.get("home", 0), dtype=np.int64)
    activity = np.full(T, household.unknown_id, dtype=np.int64)
    minutes = household.start_minute + household.dt_minutes * np.arange(T, dtype=np.int64)
    return Day("probe", minutes, activity, location)

"""Self-describing checkpoints: everything a predictor needs, no bus, no data folder.

One `torch.save` file holding plain types and tensors only (loads with `weights_only=True`):
schema version, model name, model and training configs, the household vocabulary, the count
priors (sparse, small), the network weights, the decision thresholds and a training summary.
"""

from __future__ import annotations

from pathlib import Path

import torch

SCHEMA_VERSION = 1


class CheckpointError(ValueError):
    pass


def _sparse(t: torch.Tensor) -> dict:
    nz = t.nonzero(as_tuple=False)
    return {"shape": list(t.shape), "index": nz.to(torch.int16 if max(t.shape) < 32767 else torch.int32),
            "value": t[tuple(nz.T)].to(torch.float32)}


def _dense(d: dict) -> torch.Tensor:
    out = torch.zeros(d["shape"], dtype=torch.float32)
    out[tuple(d["index"].long().T)] = d["value"]
    return out


def save(path: str | Path, payload: dict) -> Path:
    """payload: {model, config, train_config, vocab, prior, state_dict, thresholds, summary}."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    prior = dict(payload["prior"])
    prior["time"], prior["act"] = _sparse(prior["time"]), _sparse(prior["act"])
    out = dict(payload, prior=prior, schema=SCHEMA_VERSION,
               state_dict={k: v.detach().clone() for k, v in payload["state_dict"].items()},
               thresholds=[float(x) for x in payload["thresholds"]])
    torch.save(out, path)
    return path


def load(path: str | Path) -> dict:
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        d = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 — any unreadable file is the same error to the user
        raise CheckpointError(f"{path}: not a Hearth checkpoint ({e})") from None
    if not isinstance(d, dict) or "schema" not in d:
        raise CheckpointError(f"{path}: not a Hearth checkpoint (no schema version)")
    if d["schema"] != SCHEMA_VERSION:
        raise CheckpointError(f"{path}: schema version {d['schema']}, this Hearth reads {SCHEMA_VERSION}")
    prior = dict(d["prior"])
    prior["time"], prior["act"] = _dense(prior["time"]), _dense(prior["act"])
    d["prior"] = prior
    return d


def copy_with_summary(src: str | Path, dest: str | Path, **entries) -> Path:
    """Write checkpoint `src` to `dest` with `entries` added to its training summary (e.g. the other
    seeds `hearth train --seeds` tried)."""
    d = load(src)
    d["summary"] = {**d.get("summary", {}), **entries}
    return save(dest, d)

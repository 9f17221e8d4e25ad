"""The query cache is keyed by the model's content: a reloaded checkpoint finds its own results,
changed weights or thresholds (a retrained checkpoint at the same path) never reuse them."""

from __future__ import annotations

import numpy as np
import torch

from hearth.data import load_days, load_household
from hearth.eval.queries import evaluate_queries
from hearth.eval.query_cache import run_key
from hearth.model import build
from hearth.model.neural import load_predictor
from hearth.queries import QueryConfig

HOMER_A = "/work/shared/homer_plus/householdA"
CKPT = "hearth/model/checkpoints/slatepro_A.pt"


def test_key_follows_the_checkpoint_content():
    a, b = load_predictor(CKPT), load_predictor(CKPT)
    cfg = QueryConfig()
    assert run_key(a, cfg, None) == run_key(b, cfg, None)  # the same file loaded twice
    with torch.no_grad():
        next(b.net.parameters()).add_(1e-3)
    assert run_key(a, cfg, None) != run_key(b, cfg, None)  # retrained weights
    c = load_predictor(CKPT)
    c.thresholds = np.asarray(c.thresholds) + 0.01
    assert run_key(a, cfg, None) != run_key(c, cfg, None)
    assert run_key(a, cfg, None) != run_key(a, QueryConfig(confident=0.8), None)


def test_a_changed_model_does_not_reuse_cached_days(tmp_path):
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=["000", "001", "060"])
    p = build("lookup")
    p.fit(h, days[:2], [])
    first = evaluate_queries(p, h, days[2:], cache=tmp_path)
    assert len(list(tmp_path.glob("A_060_*.pkl"))) == 1
    again = evaluate_queries(p, h, days[2:], cache=tmp_path)  # read back, not recomputed
    assert np.array_equal(again.days[0].gain["free"], first.days[0].gain["free"])
    p.thresholds = np.asarray(p.thresholds) + 0.05
    evaluate_queries(p, h, days[2:], cache=tmp_path)
    assert len(list(tmp_path.glob("A_060_*.pkl"))) == 2  # its own file

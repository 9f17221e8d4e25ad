"""The predictor with a neural model: a SLaTe-PRO checkpoint loaded by name (no observation phase);
end to end on a model that reads the whole history and the labels, the prediction at tick r is the
same whatever the rest of the day holds, yet changes with the past. (That the partial day itself
holds no future is checked against a model that would cheat, in test_predictor_logic.py.)"""

from __future__ import annotations

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.model import build
from services.predictor.logic import PredictorConfig, PredictorLogic, names_of

HOMER_A = "/work/shared/homer_plus/householdA"


@pytest.fixture(scope="module")
def slatepro_checkpoint(tmp_path_factory):
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=["000", "001", "002", "003", "004"])
    model = build("slatepro", train_config={"epochs": 1, "threads": 1})
    model.fit(h, days[:2], days[2:3])  # one epoch: a real network, not a good one
    path = tmp_path_factory.mktemp("ckpt") / "slatepro.pt"
    model.save(path)
    return h, days, path


def feed(logic, h, past, future, r, dayno=9):
    """Ticks 0..r from `past`, then r+1..r+5 from `future` (logged before predicting at r)."""
    for k in range(r + 6):
        src = past if k <= r else future
        logic.observe_graph(dayno, k, names_of(h, src.location[k]))
        logic.observe_label(dayno, k, h.activities[(past if k < r else future).activity[k]])


def test_checkpoint_by_name_and_no_future_leak(slatepro_checkpoint):
    h, days, path = slatepro_checkpoint
    cfg = PredictorConfig(model="slatepro", checkpoint=str(path))
    a, b = days[3], days[4]
    # a reference where the other day's future differs at once: the label of r and the graph of r+1
    r = next(k for k in range(20, 90) if a.activity[k] != b.activity[k]
             and (a.location[k + 1] != b.location[k + 1]).any())
    out = []
    for future in (a, b):
        logic = PredictorLogic(h, cfg)
        assert logic.phase == "assisting" and logic.train_job() is None  # no observation needed
        feed(logic, h, a, future, r=r)
        out.append(logic.predict(9, r))
    assert out[0].model == "slatepro" and out[0] == out[1]
    assert len(out[0].next_activity) == 5 and abs(sum(p for _, p in out[0].next_activity)) <= 1 + 1e-6
    # the same model does see a changed past (so the comparison above is not vacuous)
    logic = PredictorLogic(h, cfg)
    feed(logic, h, b, b, r=r)
    assert logic.predict(9, r) != out[0]


def test_a_checkpoint_of_another_model_is_refused(slatepro_checkpoint):
    h, _, path = slatepro_checkpoint
    with pytest.raises(ValueError, match="slatepro"):
        PredictorLogic(h, PredictorConfig(model="stot", checkpoint=str(path)))

"""SLaTe-PRO and STOT on real HOMER+ days, kept tiny: shapes, losses, determinism, no future,
checkpoints. (The full-size figures are in benchmarks/bench_model.py.)"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hearth.data import Day, load_days, load_household
from hearth.eval.metrics import reference_ticks
from hearth.model import WINDOWS, build
from hearth.model.checkpoint import CheckpointError
from hearth.model.features import CountPrior, Vocabulary, encode_day
from hearth.model.neural import load_predictor
from hearth.model.slatepro import SlatePro, SlateProConfig
from hearth.model.stot import Stot, StotConfig

HOMER_C = "/work/shared/homer_plus/householdC"
TINY = {"d_latent": 8, "gnn_hidden": 8, "overshoot_starts": 6, "history": 8}
QUICK = {"epochs": 1, "threads": 1, "patience": 1}


@pytest.fixture(scope="module")
def data():
    h = load_household(HOMER_C)
    return h, load_days(HOMER_C, h, names=[f"{i:03d}" for i in range(6)])


@pytest.fixture(scope="module")
def encoded(data):
    h, days = data
    v = Vocabulary.build(h, days[:4])
    prior = CountPrior(v).fit(days[:4])
    return v, [encode_day(v, prior, d, leave_out=i < 4) for i, d in enumerate(days)]


def test_shapes_of_the_rollout(data, encoded):
    h, _ = data
    v, dts = encoded
    torch.manual_seed(0)
    net = SlatePro(SlateProConfig(**TINY), v)
    refs = torch.tensor([1, 50, 102])
    out = net.predict(dts[4], refs)
    M, S, A = len(h.movable), v.n_slots, len(h.activities)
    assert out["marg"].shape == out["first"].shape == (3, WINDOWS, M, S)
    assert out["act"].shape == (3, WINDOWS, A)
    for p in (out["marg"], out["first"]):
        assert torch.allclose(p.sum(-1), torch.ones(3, WINDOWS, M), atol=1e-5)
        pad = torch.as_tensor(np.c_[v.cand < 0, np.zeros(M, bool)])
        assert (p[..., pad] < 1e-6).all()  # padded candidate slots get nothing
    stot = Stot(StotConfig(), v).predict(dts[4], refs)["marg"]
    assert stot.shape == (3, WINDOWS, M, S)


@pytest.mark.parametrize("kind", ["slatepro", "stot"])
def test_loss_terms_are_finite_and_decrease(encoded, kind):
    v, dts = encoded
    torch.manual_seed(0)
    net = SlatePro(SlateProConfig(**TINY), v) if kind == "slatepro" else Stot(StotConfig(), v)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    first = last = None
    for step in range(12):
        losses = net.losses(dts[step % 2], torch.Generator().manual_seed(0))
        assert all(torch.isfinite(x) for x in losses.values()), losses
        total = net.total_loss(losses)
        opt.zero_grad()
        total.backward()
        opt.step()
        if step < 2:
            first = (first or 0) + float(total.detach())
        if step >= 10:
            last = (last or 0) + float(total.detach())
    assert last < first
    if kind == "slatepro":
        assert set(losses) == {"recon_obj", "recon_act", "contrast_obj_act", "pred_obj", "pred_act",
                               "contrast_pred", "overshoot"}


def test_reconstruction_on_sampled_ticks(encoded):
    """recon_ticks decodes that many sampled ticks for the reconstruction term; the rollout is as before."""
    v, dts = encoded
    torch.manual_seed(0)
    net = SlatePro(SlateProConfig(**TINY, recon_ticks=7), v)
    seen = []
    decode = net.decode_state  # every decoded batch of graphs, the reconstruction's and the rollout's
    net.decode_state = lambda state, *a, **k: seen.append(state.shape[0]) or decode(state, *a, **k)
    losses = net.losses(dts[0], torch.Generator().manual_seed(0))
    assert seen == [7] + [TINY["overshoot_starts"]] * WINDOWS  # the reconstruction, then the rollout's steps
    assert all(torch.isfinite(x) for x in losses.values())
    full = SlatePro(SlateProConfig(**TINY), v)
    seen.clear()
    decode_full = full.decode_state
    full.decode_state = lambda state, *a, **k: seen.append(state.shape[0]) or decode_full(state, *a, **k)
    full.losses(dts[0], torch.Generator().manual_seed(0))
    assert seen[0] == dts[0].loc.shape[0] - 1  # by default every tick


@pytest.fixture(scope="module")
def fitted(data):
    h, days = data
    model = build("slatepro", config=TINY, train_config=QUICK)
    model.fit(h, days[:4], days[4:5])
    return model


def test_a_seed_repeats_training_exactly(data, fitted):
    h, days = data
    again = build("slatepro", config=TINY, train_config=QUICK)
    again.fit(h, days[:4], days[4:5])
    for (k, a), b in zip(fitted.net.state_dict().items(), again.net.state_dict().values()):
        assert torch.equal(a, b), k
    np.testing.assert_array_equal(fitted.thresholds, again.thresholds)


@pytest.mark.parametrize("kind", ["slatepro", "stot"])
def test_prediction_at_r_ignores_the_future(data, fitted, kind):
    h, days = data
    model = fitted if kind == "slatepro" else build("stot", train_config=QUICK)
    if kind == "stot":
        model.fit(h, days[:4], days[4:5])
    day, other = days[5], days[3]
    r = 40
    loc, act = day.location.copy(), day.activity.copy()
    loc[r + 1:], act[r:] = other.location[r + 1:], other.activity[r:]  # another day's future
    changed = Day(day.name, day.minutes, act, loc)
    refs = np.array([r])
    a, b = model.predict_day(h, day, refs), model.predict_day(h, changed, refs)
    np.testing.assert_array_equal(a.dest, b.dest)
    np.testing.assert_allclose(a.prob, b.prob, rtol=1e-5, atol=1e-6)
    # ... while the present does matter (the check above is not vacuous)
    loc2 = loc.copy()
    loc2[: r + 1] = other.location[: r + 1]
    c = model.predict_day(h, Day(day.name, day.minutes, act, loc2), refs)
    assert not np.allclose(a.prob, c.prob)


def test_checkpoint_round_trip(data, fitted, tmp_path):
    h, days = data
    path = fitted.save(tmp_path / "m.pt")
    assert path.stat().st_size < 2_000_000
    loaded = load_predictor(path)
    assert loaded.name == "slatepro" and type(loaded).load(path).name == "slatepro"
    refs = reference_ticks(days[5].n_ticks)
    a, b = fitted.predict_day(h, days[5], refs), loaded.predict_day(h, days[5], refs)
    np.testing.assert_array_equal(a.dest, b.dest)
    np.testing.assert_allclose(a.prob, b.prob, rtol=1e-6)
    np.testing.assert_array_equal(fitted.thresholds, loaded.thresholds)
    assert loaded.config == fitted.config
    built = build("slatepro", checkpoint=str(path))
    np.testing.assert_allclose(built.predict_day(h, days[5], refs).prob, a.prob, rtol=1e-6)


def test_bad_checkpoints_are_refused_clearly(data, fitted, tmp_path):
    h, _ = data
    with pytest.raises(CheckpointError, match="not found"):
        load_predictor(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a Hearth checkpoint"):
        load_predictor(junk)
    path = fitted.save(tmp_path / "m.pt")
    with pytest.raises(CheckpointError, match="slatepro"):
        build("stot", checkpoint=str(path))
    other = load_household("/work/shared/homer_plus/householdA")
    day = load_days("/work/shared/homer_plus/householdA", other, names=["000"])[0]
    with pytest.raises(ValueError, match="trained on household"):
        fitted.predict_day(other, day, np.array([5]))


def test_hold_out_scoring_starts_at_validate_from(data):
    h, days = data
    model = build("slatepro", config=TINY, train_config={**QUICK, "epochs": 3, "patience": 5, "validate_from": 1})
    model.fit(h, days[:4], days[4:5])
    scored = [e["val_f1"] is not None for e in model.summary["history"]]
    assert scored == [False, True, True]
    assert model.summary["best_epoch"] in (1, 2)
    # more epochs than run: the last one is still scored, so a best state always exists
    late = build("slatepro", config=TINY, train_config={**QUICK, "epochs": 2, "validate_from": 10})
    late.fit(h, days[:4], days[4:5])
    assert [e["val_f1"] is not None for e in late.summary["history"]] == [False, True]
    assert late.summary["best_epoch"] == 1


def test_cosine_schedule_decays_the_learning_rate_to_zero(data):
    h, days = data
    model = build("slatepro", config=TINY, train_config={**QUICK, "epochs": 2, "lr_schedule": "cosine"})
    model.fit(h, days[:4], days[4:5])
    lrs = [e["lr"] for e in model.summary["history"]]
    assert lrs[0] == pytest.approx(model.train_config.lr / 2) and lrs[1] == pytest.approx(0.0, abs=1e-12)
    const = build("slatepro", config=TINY, train_config={**QUICK, "epochs": 1})
    const.fit(h, days[:4], days[4:5])
    assert [e["lr"] for e in const.summary["history"]] == [const.train_config.lr]
    with pytest.raises(ValueError, match="lr_schedule"):
        build("slatepro", train_config={"lr_schedule": "linear"})


def test_blends_share_one_network_pass(data, fitted):
    from hearth.model.training import ValidationSet

    h, days = data
    val = ValidationSet(h, fitted.vocab, fitted.prior, days[4:6], (0.0, 1.0), 0)
    idle = h.activity_index.get("idle", 0)
    outputs = val.network_outputs(fitted.net)
    for blend in (0.0, 0.4):
        f1, per, th = val.score(fitted.net, idle, blend, "half_best")
        f1_shared, per_shared, th_shared = val.score(fitted.net, idle, blend, "half_best", outputs)
        assert (f1, per) == (f1_shared, per_shared)
        np.testing.assert_array_equal(th, th_shared)

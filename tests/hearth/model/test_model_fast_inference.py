"""The incremental dynamics, the latent cache and the one-tick encoding give the same predictions
as the full computation; the day-so-far features read only the past."""

import numpy as np
import pytest
import torch

from hearth.data import load_days, load_household
from hearth.model.context import label_features, place_features
from hearth.model.features import CountPrior, Vocabulary, encode_day
from hearth.model.slatepro import DynamicsStepper, LatentCache, SlatePro, SlateProConfig


HOMER_A = "/work/shared/homer_plus/householdA"


@pytest.fixture(scope="module")
def homer_days():
    h = load_household(HOMER_A)
    return h, load_days(HOMER_A, h, names=[f"{i:03d}" for i in range(4)])


def _setup(homer_days):
    household, days = homer_days
    vocab = Vocabulary.build(household, days)
    prior = CountPrior(vocab).fit(days[1:])
    torch.manual_seed(0)
    return household, days, vocab, prior, SlatePro(SlateProConfig(), vocab).eval()


def test_stepper_matches_full_dynamics(homer_days):
    _, days, vocab, prior, net = _setup(homer_days)
    dt = encode_day(vocab, prior, days[0])
    starts, H, W = torch.tensor([1, 7, 40, 102]), net.cfg.history, 6
    with torch.no_grad():
        z = net.encode(dt)["z"]
        ticks = starts[:, None] + torch.arange(-H + 1, W + 1)[None]
        pad = ticks < 0
        seq = z[ticks.clamp(0, z.shape[0] - 1)] * ((torch.arange(H + W)[None] < H) & ~pad)[..., None]
        minutes = dt.minutes[0] + 10 * ticks
        stepper = DynamicsStepper(net, seq[:, :H], minutes, pad)
        for k in range(1, W + 1):
            full = net.dynamics(seq, minutes, pad)[:, H + k - 2]
            assert torch.allclose(full, stepper.predicted, atol=1e-5)
            seq = torch.where((torch.arange(H + W) == H + k - 1)[None, :, None], full[:, None], seq)
            if k < W:
                stepper.append(full)


def test_prediction_rollout_equals_the_training_order(homer_days):
    """The rollout gives the same values with gradients (training) and without, and the traced
    one-reference path (online prediction) agrees with the batched one."""
    _, days, vocab, prior, net = _setup(homer_days)
    dt = encode_day(vocab, prior, days[0])
    starts = torch.tensor([1, 40, 102])
    with torch.no_grad():
        batched = net.rollout(dt, starts)
    with torch.enable_grad():
        stepwise = net.rollout(dt, starts)
    with torch.no_grad():
        one = net.rollout(dt, starts[1:2])  # the traced one-reference path
    for key in batched:
        assert torch.allclose(batched[key], stepwise[key].detach(), atol=1e-6), key
        assert torch.allclose(one[key], batched[key][1:2], atol=1e-5), key


def test_cache_and_one_tick_encoding_give_the_same_prediction(homer_days):
    _, days, vocab, prior, net = _setup(homer_days)
    full = encode_day(vocab, prior, days[0])
    cache = LatentCache()
    for r in (3, 30, 31, 90):
        refs = torch.tensor([r])
        want = net.predict(full, refs)
        online = encode_day(vocab, prior, days[0], refs=np.array([r]))
        got = net.predict(online, refs, cache)
        for key in want:
            assert torch.allclose(want[key], got[key], atol=1e-6), (r, key)
    assert len(cache.entries) > 0


def test_context_features_read_only_the_past(homer_days):
    household, days, vocab, _, _ = _setup(homer_days)
    day = days[0]
    slot, t = vocab.slots(day.location), 50
    glob, per = place_features(slot, vocab.n_slots)
    changed = slot.copy()
    changed[t + 1:] = slot[0]  # a different future
    g2, p2 = place_features(changed, vocab.n_slots)
    assert np.array_equal(glob[:t + 1], g2[:t + 1]) and np.array_equal(per[:t + 1], p2[:t + 1])
    lab = label_features(day.activity, len(household.activities))
    other = day.activity.copy()
    other[t:] = 0  # labels from tick t on are not readable at t
    assert np.array_equal(lab[:t + 1], label_features(other, len(household.activities))[:t + 1])


def test_graph_decoder_never_reads_padded_slots(homer_days):
    """The decoder works on the real candidate edges only: whatever lies in the padded slots of its
    per-edge inputs never reaches a logit, and every padded slot's logit is -1e9 (probability 0)."""
    _, days, vocab, prior, net = _setup(homer_days)
    dt = encode_day(vocab, prior, days[0])
    pad = torch.as_tensor(vocab.cand) < 0
    pad = torch.cat([pad, torch.zeros(pad.shape[0], 1, dtype=torch.bool)], 1)  # (M, S); "elsewhere" is real
    assert pad.any()
    dec, B, (M, S) = net.decoder, 2, pad.shape
    state = torch.nn.functional.one_hot(dt.slot[torch.tensor([5, 60])], S).float()
    extra = torch.randn(B, M, S, dec.pair_edge.in_features - 1)
    logp = torch.randn(B, M, S, 2, 2)
    cond_h = torch.randn(B, dec.pair_cond.out_features)
    adj = torch.zeros(B, vocab.n_nodes, vocab.n_nodes)
    with torch.no_grad():
        want = dec(adj, state, net.movable, net.cand, None, extra, logp, cond_h=cond_h)
        noisy_extra = torch.where(pad[None, :, :, None], torch.randn_like(extra) * 100, extra)
        noisy_logp = torch.where(pad[None, :, :, None, None], torch.randn_like(logp) * 100, logp)
        got = dec(adj, state, net.movable, net.cand, None, noisy_extra, noisy_logp, cond_h=cond_h)
        per_edge = dec(adj, state, net.movable, net.cand, None, cond_h=cond_h,
                       per_edge=dec.per_edge(net.cand, vocab.n_nodes, extra, logp))
    assert torch.equal(want, per_edge)
    assert torch.equal(want, got)
    assert (want[:, :, pad] == -1e9).all() and (want[:, :, ~pad] > -1e8).all()


def test_one_reference_trace_follows_changed_weights(homer_days):
    """The trace of the one-reference rollout shares the network's parameters: after an in-place
    change of the weights it predicts with the new ones, as the batched rollout does."""
    _, days, vocab, prior, net = _setup(homer_days)
    dt = encode_day(vocab, prior, days[0])
    ref = torch.tensor([40])
    with torch.no_grad():
        before = net.rollout(dt, ref)["marg"]
        for p in net.decoder.parameters():
            p.mul_(1.5)
        after = net.rollout(dt, ref)["marg"]
        net.eval()
        want = net.rollout(dt, torch.tensor([40, 41]))["marg"][:1]  # batched: never traced
    assert not torch.allclose(before, after)
    assert torch.allclose(after, want, atol=1e-5)

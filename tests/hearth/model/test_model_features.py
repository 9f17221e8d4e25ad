"""Encoding for the neural models: time code, candidate slots, first-move targets, count priors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hearth.data import load_days, load_household
from hearth.model.features import (IGNORE, CountPrior, Vocabulary, encode_day, future_slots, mask_labels,
                                   since_last_move, time_code)

HOMER_C = "/work/shared/homer_plus/householdC"


@pytest.fixture(scope="module")
def data():
    h = load_household(HOMER_C)
    return h, load_days(HOMER_C, h, names=[f"{i:03d}" for i in range(4)])


def test_time_code_has_the_14_values_of_method_md():
    c = time_code(torch.tensor([0, 15, 360]))
    assert c.shape == (3, 14)
    assert torch.allclose(c[0, :7], torch.zeros(7)) and torch.allclose(c[0, 7:], torch.ones(7))
    assert abs(float(c[1, 1]) - np.sin(2 * np.pi * 15 / 30)) < 1e-6  # period 30 min
    assert torch.allclose(time_code(torch.tensor([1440])), time_code(torch.tensor([0])), atol=1e-5)


def test_slots_name_every_training_parent(data):
    h, days = data
    v = Vocabulary.build(h, days)
    slots = v.slots(days[0].location)
    loc = days[0].location[:, h.movable]
    assert (v.cand[np.arange(len(h.movable))[None], slots] == loc).all()  # no "elsewhere" on training days
    other = days[0].location.copy()
    other[5, h.movable[0]] = h.node_index["home"] if h.node_index["home"] not in v.cand[0] else other[5, h.movable[0]]
    assert v.slots(other)[5, 0] in (v.cand.shape[1], slots[5, 0])


def test_future_slots_match_the_literal_definition(data):
    h, days = data
    slot = Vocabulary.build(h, days).slots(days[1].location)
    marg, first = future_slots(slot)
    T, M = slot.shape
    rng = np.random.default_rng(0)
    for t, k, m in zip(rng.integers(0, T - 7, 200), rng.integers(1, 7, 200), rng.integers(0, M, 200)):
        assert marg[t, k - 1, m] == slot[t + k, m]
        later = [slot[t + j, m] for j in range(1, k + 1) if slot[t + j, m] != slot[t, m]]
        assert first[t, k - 1, m] == (later[0] if later else slot[t, m])
    assert (marg[T - 1] == IGNORE).all() and (first[T - 2, 1:] == IGNORE).all()


def test_leave_one_out_prior_is_the_prior_without_that_day(data):
    h, days = data
    v = Vocabulary.build(h, days)
    full = CountPrior(v).fit(days)
    rest = CountPrior(v).fit(days[1:])
    slot = v.slots(days[0].location)
    a = full.features(days[0], slot, leave_out=True)
    b = rest.features(days[0], slot, leave_out=False)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, atol=1e-5)
    c = full.features(days[0], slot, leave_out=False)
    assert not np.allclose(c[0], a[0])  # the day's own counts do change the table


def test_masked_labels_blank_the_activity_prior(data):
    h, days = data
    v = Vocabulary.build(h, days)
    dt = encode_day(v, CountPrior(v).fit(days[1:]), days[0])
    hidden = dt.observe(np.zeros_like(days[0].activity))
    S = v.n_slots
    width = 2 * (S + 1)
    assert torch.equal(hidden.prior[..., :width], dt.prior[..., :width])  # time priors untouched
    assert torch.equal(hidden.prior[..., width:], dt.prior_blank)
    rng = np.random.default_rng(1)
    masked = mask_labels(days[0].activity, 0.5, rng)
    assert ((masked == 0) | (masked == days[0].activity)).all() and 0.3 < (masked == 0).mean() < 0.7


def test_since_last_move_counts_ticks_causally():
    loc = np.array([[1], [1], [2], [2], [2], [3]])
    out = since_last_move(loc)[:, 0] * 36
    np.testing.assert_allclose(out, [0, 1, 0, 1, 2, 0])

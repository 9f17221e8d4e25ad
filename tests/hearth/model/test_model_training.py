"""The training loop's weight average (logic on a tiny network) and `hearth train --ema`."""

from __future__ import annotations

import json
from pathlib import Path

import torch
from torch import nn

from hearth.model.training import WeightAverage

DATA = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"


def test_weight_average_lags_the_weights_by_its_decay():
    net = nn.Linear(3, 2)
    avg = WeightAverage(net, decay=0.75)
    start = [p.detach().clone() for p in avg.net.parameters()]
    with torch.no_grad():
        for p in net.parameters():
            p.add_(4.0)
    avg.update(net)
    for a, s in zip(avg.net.parameters(), start):
        torch.testing.assert_close(a, s + 1.0)  # a quarter of the way to the new weights
    assert avg.net is not net


def test_weight_average_with_no_decay_is_the_last_step():
    net = nn.Linear(3, 2)
    avg = WeightAverage(net, decay=0.0)
    with torch.no_grad():
        for p in net.parameters():
            p.mul_(-2.0)
    avg.update(net)
    for a, p in zip(avg.net.parameters(), net.parameters()):
        torch.testing.assert_close(a, p)


def test_hearth_train_keeps_the_weight_average_and_refuses_a_bad_decay(tmp_path, capsys):
    from hearth.commands import train as train_cmd
    from hearth.model.neural import load_predictor

    common = ["--data", str(DATA), "--household", "C", "--train-days", "000-002", "--holdout", "1",
              "--epochs", "1", "--config", '{"d_latent": 8, "gnn_hidden": 8, "history": 8, "overshoot_starts": 4}',
              "--quiet", "--out", str(tmp_path)]
    assert train_cmd.main(common + ["--ema", "1.5"]) == 2
    assert "ema_decay must be in [0, 1)" in capsys.readouterr().out
    assert train_cmd.main(common + ["--ema", "0.5"]) == 0
    model = load_predictor(tmp_path / "slatepro_C.pt")
    assert model.train_config.ema_decay == 0.5


def test_hearth_train_with_seeds_keeps_the_best_holdout_seed(tmp_path):
    from hearth.commands import train as train_cmd
    from hearth.model.neural import load_predictor

    args = ["--data", str(DATA), "--household", "C", "--train-days", "000-003", "--holdout", "1",
            "--epochs", "1", "--config", '{"d_latent": 8, "gnn_hidden": 8, "history": 8, "overshoot_starts": 4}',
            "--quiet", "--out", str(tmp_path), "--seed", "3", "--seeds", "2"]
    assert train_cmd.main(args) == 0
    model = load_predictor(tmp_path / "slatepro_C.pt")
    trials = model.summary["seed_trials"]
    assert [t["seed"] for t in trials] == [3, 4]
    best = max(trials, key=lambda t: (t["holdout_f1"], -t["seed"]))
    assert model.train_config.seed == best["seed"]
    summary = json.loads((tmp_path / "slatepro_C.json").read_text())
    assert summary["chosen_seed"] == best["seed"] and len(summary["seed_trials"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slatepro_C.json", "slatepro_C.pt"]  # work folder gone
    assert train_cmd.main(args[:-2] + ["--seeds", "0"]) == 2
    assert train_cmd.main(args + ["--holdout", "9"]) == 2  # bad input, caught in each seed's child
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slatepro_C.json", "slatepro_C.pt"]  # no logs left

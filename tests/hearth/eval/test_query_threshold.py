"""The asking threshold is chosen on tuning days as it will be scored: under the query-rate cap and,
when a daily budget is set, with the budget in place."""

from __future__ import annotations

from hearth.data import load_days, load_household
from hearth.eval.metrics import f1
from hearth.eval.queries import THRESHOLD_GRID, choose_threshold, evaluate_queries
from hearth.model import build

HOMER_A = "/work/shared/homer_plus/householdA"


def test_threshold_respects_the_rate_cap_and_the_budget():
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=["000", "001", "002", "003", "060", "061"])
    p = build("lookup")
    p.fit(h, days[:4], [])
    ev = evaluate_queries(p, h, days[4:])
    th, _, rate = choose_threshold([ev], "free", max_rate=0.18)
    _, asked, n = ev.counts("free", th)
    assert rate == asked / n <= 0.18
    lower = [t for t in THRESHOLD_GRID if t < th]
    if lower:  # the cap is what stopped it going lower (else it would have asked more for more F1)
        assert ev.counts("free", lower[-1])[1] >= asked
    # a budget of 2 a day: the choice is the best F1 among thresholds whose budgeted rate is under
    # the cap, with F1 and rate as the budgeted scoring will count them
    th_b, f1_b, rate_b = choose_threshold([ev], "free", max_rate=0.18, budget=2)
    scored = {}
    for t in THRESHOLD_GRID:
        C, asked_t, n_t = ev.counts("free", t, budget=2)
        if asked_t / n_t <= 0.18:
            scored[float(t)] = (float(f1(C.sum(axis=(0, 2)))[2]), asked_t / n_t)
    assert f1_b == max(f for f, _ in scored.values()) and (f1_b, rate_b) == scored[th_b]
    assert all(mask.sum() <= 2 for mask in ev.asking("free", th_b, budget=2))
    assert max(mask.sum() for mask in ev.asking("free", th_b)) > 2  # the budget binds there


def test_hearth_eval_chooses_the_threshold_under_the_cap_less_the_margin(tmp_path):
    """`hearth eval --queries` picks each mode's threshold with the tuning days' rate at most
    --max-query-rate less --query-rate-margin, records both, and refuses a margin at or above the cap."""
    import json

    from hearth.commands.eval import main

    args = ["--train", "/work/shared/homer_plus", "--test", "/work/shared/homer_plus", "--households", "A",
            "--model", "markov", "--train-days", "000-005", "--test-days", "060", "--tune-days", "004-005",
            "--folds", "2", "--availability", "100", "--queries", "--out", str(tmp_path)]
    assert main(args + ["--max-query-rate", "0.1", "--query-rate-margin", "0.1"]) == 2
    assert main(args + ["--max-query-rate", "0.2", "--query-rate-margin", "0.08"]) == 0
    results = json.loads((tmp_path / "results_queries.json").read_text())
    assert (results["max_query_rate"], results["query_rate_margin"]) == (0.2, 0.08)
    modes = results["availability"]["100"]["modes"]
    assert set(modes) == {"free", "object", "activity"}
    for mode in modes.values():
        assert mode["tune_rate"] <= 0.12 + 1e-12

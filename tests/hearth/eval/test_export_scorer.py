"""The scorer recounts an export to exactly the evaluator's counts; `hearth eval`/`score` end to end."""

import json
from pathlib import Path

import numpy as np
import pytest

from hearth.commands import eval as eval_cmd
from hearth.commands import score as score_cmd
from hearth.data import DataError, load_days, load_household
from hearth.eval import export
from hearth.eval.protocol import evaluate
from hearth.model import build

ROOT = Path(__file__).resolve().parents[3].parent / "shared" / "homer_plus"
pytestmark = pytest.mark.skipif(not ROOT.exists(), reason="shared/homer_plus not present")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    h = load_household(ROOT / "householdB")
    days = load_days(ROOT / "householdB", h, [f"{i:03d}" for i in range(10)] + ["060", "062"])
    model = build("lookup", k=2)
    model.fit(h, days[:10], [])
    model.thresholds = np.array([0.3, 0.35, 0.4, 0.4, 0.45, 0.5])
    ev = evaluate(model, h, days[10:], availability=50, seed=7)
    path = tmp_path_factory.mktemp("export") / "b.jsonl"
    with open(path, "w") as f:
        n = export.write(f, export.lines(h, ev.days))
    return h, ev, path, n


def test_scorer_agrees_with_evaluator(run):
    h, ev, path, n = run
    assert n == 2 * 102
    (got_h, C), = export.score(path, ROOT).values()
    assert got_h == h and np.array_equal(C, ev.C) and ev.counts[2, 0] > 0


def test_export_lines_follow_the_format(run):
    h, ev, path, _ = run
    rec = json.loads(path.read_text().splitlines()[40])
    assert set(rec) == {"household", "day", "ref", "relocations"} and rec["household"] == "B"
    assert sorted(rec["relocations"]) == [str(w) for w in range(1, 7)]
    for items in rec["relocations"].values():
        for o, d, p in items:
            assert o in h.node_index and d in h.node_index and 0 <= p <= 1


def _rewrite(tmp_path, path, edit):
    lines = path.read_text().splitlines()
    edit(lines)
    out = tmp_path / "bad.jsonl"
    out.write_text("\n".join(lines) + "\n")
    return out


def test_scorer_rejects_bad_exports(run, tmp_path):
    _, _, path, _ = run
    with pytest.raises(DataError, match="no line for this reference"):
        export.score(_rewrite(tmp_path, path, lambda ls: ls.pop(5)), ROOT)
    with pytest.raises(DataError, match="line 3: second line"):
        export.score(_rewrite(tmp_path, path, lambda ls: ls.insert(2, ls[1])), ROOT)

    def unknown_object(ls):
        rec = json.loads(ls[0])
        rec["relocations"]["3"] = [["unicorn", "table", 0.9]]
        ls[0] = json.dumps(rec)

    with pytest.raises(DataError, match="unknown movable object 'unicorn'"):
        export.score(_rewrite(tmp_path, path, unknown_object), ROOT)
    with pytest.raises(DataError, match="line 1"):
        export.score(_rewrite(tmp_path, path, lambda ls: ls.__setitem__(0, "{oops")), ROOT)


def test_eval_command_end_to_end(tmp_path, capsys):
    out = tmp_path / "run"
    rc = eval_cmd.main(["--train", str(ROOT), "--test", str(ROOT / "householdC"), "--model", "markov",
                        "--households", "C", "--train-days", "000-009", "--test-days", "060-061",
                        "--availability", "0", "100", "--folds", "2", "--out", str(out)])
    assert rc == 0
    results = json.loads((out / "results.json").read_text())
    assert set(results["availability"]) == {"0", "100"}
    for name in ("f1_by_window.png", "f1_by_consistency.png", "f1_by_availability.png", "predictions_a100.jsonl"):
        assert (out / name).stat().st_size > 0
    c = results["availability"]["100"]["households"]["C"]
    assert set(c["groups"]) == {"consistent", "moderate", "inconsistent", "never_moved"}
    assert c["f1"][2] > 0.3 and "idle" in c["activities"] and len(c["activities"]) > 5
    summary = score_cmd.recount(out / "predictions_a100.jsonl", ROOT, ROOT, "000-009")
    assert summary["households"]["C"]["counts"] == c["counts"]
    assert summary["households"]["C"]["groups"] == c["groups"]
    assert "macro" in capsys.readouterr().out


def test_eval_command_errors(tmp_path, capsys):
    assert eval_cmd.main(["--train", str(ROOT), "--test", str(ROOT), "--model", "markov", "--households", "Z",
                          "--out", str(tmp_path)]) == 2
    assert "not in both data roots" in " ".join(capsys.readouterr().out.split())


def test_eval_refuses_bad_options_before_any_work(tmp_path, capsys):
    base = ["--train", str(ROOT), "--test", str(ROOT), "--households", "C", "--out", str(tmp_path)]
    for extra, message in ((["--model", "nosuch"], "unknown model 'nosuch'"),
                           (["--model", "markov", "--availability", "150"], "--availability must be in 0…100"),
                           (["--model", "markov", "--queries", "--query-budget", "-1"], "--query-budget must be")):
        assert eval_cmd.main(base + extra) == 2
        assert message in " ".join(capsys.readouterr().out.split())


def test_eval_missing_checkpoint_is_a_clear_error(tmp_path, capsys):
    missing = str(tmp_path / "nowhere_{household}.pt")
    for extra in ([], ["--queries"]):
        assert eval_cmd.main(["--train", str(ROOT), "--test", str(ROOT), "--model", "slatepro", "--households", "C",
                              "--checkpoint", missing, "--test-days", "060", "--out", str(tmp_path)] + extra) == 2
        assert "checkpoint not found" in " ".join(capsys.readouterr().out.split())


def test_eval_refuses_to_score_training_days(tmp_path, capsys):
    assert eval_cmd.main(["--train", str(ROOT), "--test", str(ROOT), "--model", "markov", "--households", "C",
                          "--train-days", "000-059", "--test-days", "055-064", "--out", str(tmp_path)]) == 2
    assert "both trained on and scored" in " ".join(capsys.readouterr().out.split())


def test_query_rate_from_export(run, tmp_path):
    _, _, path, _ = run

    def ask_twice(ls):
        for i in (3, 9):
            rec = json.loads(ls[i])
            rec["query"] = {"kind": "object", "about": "cup", "answer": True}
            ls[i] = json.dumps(rec)

    assert export.query_rate(_rewrite(tmp_path, path, ask_twice)) == {"B": pytest.approx(2 / 204)}
    assert export.query_rate(path) == {"B": 0.0}


def test_eval_reads_release_format_folders(tmp_path):
    """Train on compact days, score the release-format sample day (its train/000.pt is day 000)."""
    import shutil

    release = tmp_path / "release" / "householdC"
    (release / "test").mkdir(parents=True)
    shutil.copy(ROOT / "original_format" / "householdC" / "common_data.json", release)
    shutil.copy(ROOT / "original_format" / "householdC" / "train" / "000.pt", release / "test" / "000.pt")
    out = tmp_path / "run"
    rc = eval_cmd.main(["--train", str(ROOT), "--test", str(tmp_path / "release"), "--model", "markov",
                        "--train-days", "001-010", "--folds", "2", "--out", str(out)])
    assert rc == 0
    results = json.loads((out / "results.json").read_text())
    assert results["test_days"] == {"C": ["000"]}
    summary = score_cmd.recount(out / "predictions.jsonl", ROOT)  # the same day in compact form
    assert summary["households"]["C"]["counts"] == results["availability"]["100"]["households"]["C"]["counts"]
    # and the scorer reads the release folder itself just as well
    again = score_cmd.recount(out / "predictions.jsonl", tmp_path / "release")
    assert again["households"]["C"]["counts"] == summary["households"]["C"]["counts"]


def test_eval_loads_checkpoints_per_household(tmp_path):
    from hearth.model.base import Predictor, register
    from hearth.model.baselines.lookup import Lookup

    @register
    class _Saved(Lookup):
        """A lookup table 'trained elsewhere': load() fits it on the days its checkpoint names."""

        name = "_saved_lookup"

        @classmethod
        def load(cls, path):
            spec = json.loads(Path(path).read_text())
            h = load_household(ROOT / f"household{spec['household']}")
            model = cls(k=2)
            model.fit(h, load_days(ROOT / f"household{spec['household']}", h, spec["days"]), [])
            model.thresholds = np.array(spec["thresholds"])
            return model

    assert issubclass(_Saved, Predictor)
    (tmp_path / "C.json").write_text(json.dumps({"household": "C", "days": ["000", "001"], "thresholds": [0.5] * 6}))
    out = tmp_path / "run"
    rc = eval_cmd.main(["--train", str(ROOT), "--test", str(ROOT), "--model", "_saved_lookup", "--households", "C",
                        "--checkpoint", str(tmp_path / "{household}.json"), "--test-days", "060", "--out", str(out)])
    assert rc == 0
    c = json.loads((out / "results.json").read_text())["availability"]["100"]["households"]["C"]
    assert c["thresholds"] == [0.5] * 6 and c["checkpoint"].endswith("{household}.json") and "cv_f1" not in c

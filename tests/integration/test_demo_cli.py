"""`hearth demo`'s input checks and day selection, without starting anything (fast)."""

from __future__ import annotations

import numpy as np
import pytest

from hearth.commands.demo import build_parser, main
from hearth.data import load_days, load_household
from hearth.data.generator import RoutineGenerator, load_definition
from hearth.demo.scenario import ScenarioError, build
from hearth.runtime.service import resolve_path

HOMER = resolve_path("../shared/homer_plus")


@pytest.mark.parametrize("argv, message", [
    (["--household", "Z"], "unknown household 'Z'"),
    (["--observe-days", "0"], "--observe-days must be at least 1"),
    (["--household", "A", "--assist-days", "9"], "held-out days"),
    (["--threshold", "1.5"], "--threshold must be in (0, 1]"),
    (["--model", "nonsense"], "unknown model 'nonsense'"),
])
def test_bad_input_is_refused_with_a_reason(argv, message, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir()), "a refused run left something behind"


@pytest.mark.parametrize("kill", ["sim@10:00", "predictor@25:00", "predictor10:00", "nobody@10:00"])
def test_kill_takes_a_service_and_a_household_time(kill):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--kill", kill])


def test_kill_parses_to_minutes():
    assert build_parser().parse_args(["--kill", "executor@07:30"]).kill == [("executor", 450)]


def test_builtin_days_are_the_generators_and_the_household_is_written(tmp_path):
    s = build("builtin", 3, 2, seed=5, out=tmp_path)
    gen = RoutineGenerator(load_definition(), seed=5)
    for k, d in enumerate([*s.observe, *s.assist]):
        assert d.sim_day == str(k)  # what `hearth run sim --household builtin --day K --seed 5` lives
        np.testing.assert_array_equal(d.day.location, gen.day(k).day.location)
    assert [d.date for d in s.assist] == ["2026-01-08", "2026-01-09"]  # after the three observed days
    written = load_household(s.household_dir)
    assert written.activities == s.household.activities and len(written.nodes) == len(s.household.nodes)
    assert len(load_days(s.household_dir, written)) == 3  # the observed days, in the HOMER+ format


@pytest.mark.skipif(not (HOMER / "householdA").is_dir(), reason="HOMER+ data not present")
def test_homer_observes_the_last_training_days_and_lives_held_out_ones():
    s = build("A", 5, 2, data_root=HOMER)
    assert [d.day.name for d in s.observe] == ["055", "056", "057", "058", "059"]
    assert [d.day.name for d in s.assist] == ["060", "061"]
    assert s.sim_household.endswith("householdA") and [d.sim_day for d in s.assist] == ["060", "061"]
    with pytest.raises(ScenarioError, match="training days"):
        build("A", 61, 1, data_root=HOMER)

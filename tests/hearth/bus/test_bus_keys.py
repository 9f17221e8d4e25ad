import pytest

from hearth.bus import keys
from hearth.bus.keys import InvalidKey


def test_keys_have_the_documented_shapes():
    assert keys.topic("h1", "activity", "label") == "hearth/h1/activity/label"
    assert keys.alive("h1", "predictor") == "hearth/h1/alive/predictor"
    assert keys.alive_any("h1") == "hearth/h1/alive/*"
    assert keys.predict("h1") == "hearth/h1/predictor/predict"
    assert keys.ask("h1") == "hearth/h1/dialogue/ask"
    assert keys.home_all("h1") == "hearth/h1/**"
    assert keys.raw_activity("h1", "cam-2") == "hearth/h1/cam-2/raw_activity"
    assert keys.health_any("h1") == "hearth/h1/*/health"
    assert keys.parse("hearth/h1/activity/label") == ("h1", "activity", "label")


@pytest.mark.parametrize("bad, why", [
    ("", "is empty"), ("a/b", "contains '/'"), ("*", "wildcard"), ("a**", "wildcard"), ("$*", "wildcard"),
    ("x" * 65, "longer than 64"), ("has space", "letters, digits"), ("_lead", "letters, digits"),
    ("é", "letters, digits"),
])
def test_bad_segments_are_refused_with_the_reason(bad, why):
    with pytest.raises(InvalidKey, match="home") as e:
        keys.topic(bad, "svc", "t")
    assert why in str(e.value)
    with pytest.raises(InvalidKey, match="topic"):
        keys.topic("h", "svc", bad)


def test_reserved_and_non_string():
    with pytest.raises(InvalidKey, match="reserved"):
        keys.topic("h", "alive", "x")
    with pytest.raises(InvalidKey, match="must be a string"):
        keys.topic("h", 3, "x")
    with pytest.raises(InvalidKey, match="not of the form"):
        keys.parse("hearth/h/x")


@pytest.mark.parametrize("pattern, key, expected", [
    ("hearth/h/*/label", "hearth/h/activity/label", True),
    ("hearth/h/*/label", "hearth/h/activity/other", False),
    ("hearth/h/**", "hearth/h/a/b", True),
    ("hearth/h/**", "hearth/h", True),
    ("hearth/**/b", "hearth/h/a/b", True),
    ("hearth/g/**", "hearth/h/a/b", False),
    ("hearth/h/*", "hearth/h/a/b", False),
])
def test_matches(pattern, key, expected):
    assert keys.matches(pattern, key) is expected

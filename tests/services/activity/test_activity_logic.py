import pytest

from services.activity.logic import (SMOOTHERS, UNKNOWN, ActivityLogic, Label, MajorityWindow, Passthrough,
                                     VocabularyMapper, build_smoother, normalise)

VOCAB = ["unknown", "breakfast", "watching_tv", "reading", "nap"]


def test_normalise_and_map():
    m = VocabularyMapper(VOCAB, {"TV time": "watching_tv"})
    assert normalise("  Watching TV!! ") == "watching_tv"
    assert m.map("Watching TV") == "watching_tv"
    assert m.map("tv-time") == "watching_tv"
    assert m.map("juggling") == UNKNOWN and m.map("") == UNKNOWN
    with pytest.raises(ValueError, match="not in the vocabulary"):
        VocabularyMapper(VOCAB, {"x": "skydiving"})
    with pytest.raises(ValueError, match="empty"):
        VocabularyMapper([])


def test_fusion_is_a_confidence_weighted_vote():
    logic = ActivityLogic(VocabularyMapper(VOCAB), Passthrough(), min_confidence=0.2)
    logic.observe("reading", 0.9, "cam")
    logic.observe("nap", 0.5, "wear")
    logic.observe("nap", 0.3, "mic")
    logic.observe("breakfast", 0.1, "mic")  # below min_confidence: no vote
    logic.observe("breakfast", float("nan"), "bad")
    out = logic.tick()
    assert out == Label("reading", pytest.approx(0.9 / 1.7), "cam")
    logic.observe("nap", 0.5, "wear")
    logic.observe("nap", 0.6, "mic")
    assert logic.tick() == Label("nap", 1.0, "mic+wear")
    assert logic.tick() == Label(UNKNOWN, 0.0, "")  # silent tick
    assert logic.counts["raw_low_confidence"] == 1 and logic.counts["raw_bad_confidence"] == 1
    assert logic.counts["ticks"] == 3 and logic.counts["ticks_silent"] == 1


def labels(smoother, seq):
    return [smoother.update(Label(x, 1.0, "s")).label for x in seq]


def test_majority_removes_one_tick_blips_and_follows_real_changes():
    seq = ["tv", "tv", "nap", "tv", "tv", "read", "read", "read", "tv", "read"]
    assert labels(Passthrough(), seq) == seq
    assert labels(MajorityWindow(3), seq) == ["tv", "tv", "tv", "tv", "tv", "tv", "read", "read", "read", "read"]
    assert labels(MajorityWindow(1), seq) == seq
    with pytest.raises(ValueError):
        MajorityWindow(0)


def test_smoother_registry():
    assert set(SMOOTHERS) >= {"passthrough", "majority"}
    assert isinstance(build_smoother("majority", window=5), MajorityWindow)
    with pytest.raises(ValueError, match="unknown smoother 'median'; known: majority, passthrough"):
        build_smoother("median")

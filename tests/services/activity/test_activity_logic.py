import pytest

from services.activity.logic import (SMOOTHERS, UNKNOWN, ActivityLogic, ConfidentMajority, Label, MajorityWindow,
                                     Passthrough, VocabularyMapper, build_smoother, normalise)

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
    assert out == Label("reading", pytest.approx(0.9 / 1.7), "cam", pytest.approx(0.9))
    logic.observe("nap", 0.5, "wear")
    logic.observe("nap", 0.6, "mic")
    assert logic.tick() == Label("nap", 1.0, "mic+wear", pytest.approx(1.1))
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


def test_confident_change_goes_through_at_once_weak_evidence_is_smoothed():
    def fused(label, share, support):
        return Label(label, share, "s", support)

    seq = [fused("tv", 0.9, 6.0), fused("tv", 0.9, 6.0), fused("nap", 0.8, 5.0),  # sure: a real change
           fused("read", 1.0, 0.4),  # one unsure label: not enough to switch alone
           fused("nap", 0.4, 3.0),  # split vote: not enough either
           fused(UNKNOWN, 0.0, 0.0),  # silence holds the label
           fused("read", 0.7, 4.0)]
    sm = ConfidentMajority(window=3, switch_share=0.5, switch_support=0.5)
    assert [sm.update(x).label for x in seq] == ["tv", "tv", "nap", "nap", "nap", "nap", "read"]
    maj = MajorityWindow(3)
    assert [maj.update(x).label for x in seq] == ["tv", "tv", "tv", "tv", "nap", "nap", "nap"]  # 2 ticks late
    sm.reset()
    assert sm.update(fused("read", 1.0, 0.4)).label == "read"  # nothing left from before the reset
    with pytest.raises(ValueError):
        ConfidentMajority(switch_share=1.5)


def test_raw_labels_vote_in_the_interval_they_are_stamped_in():
    t = 600  # one tick
    logic = ActivityLogic(VocabularyMapper(VOCAB), Passthrough())
    logic.observe("breakfast", 0.9, "cam", 990)  # the night before: dropped when the day starts
    logic.new_day(1000)
    logic.observe("reading", 0.9, "cam", 1000 + 10)
    logic.observe("nap", 0.9, "cam", 1000 + t + 10)  # already the next interval's (arrived early)
    assert logic.tick(1000 + t).label == "reading"
    logic.observe("reading", 0.9, "cam", 1000 + 20)  # late: its interval was published
    logic.observe("nap", 0.9, "cam", 1000 + t + 20)
    out = logic.tick(1000 + 2 * t)
    assert out.label == "nap" and out.support == pytest.approx(1.8)
    logic.observe("reading", 0.9, "ext", 0)  # no stamp: counts where it arrives
    logic.observe("reading", 0.9, "ext", 10**18)  # a stamp far off the household clock: the same
    assert logic.tick(1000 + 3 * t).support == pytest.approx(1.8)
    c = logic.counts
    assert c["raw_before_day"] == 1 and c["raw_late"] == 1 and c["raw_early"] == 1


def test_smoother_registry():
    assert set(SMOOTHERS) >= {"passthrough", "majority", "confident"}
    assert isinstance(build_smoother("majority", window=5), MajorityWindow)
    with pytest.raises(ValueError, match="unknown smoother 'median'; known: confident, majority, passthrough"):
        build_smoother("median")

"""hearth.queries without a network: entropy and gain, exact conditioning of the asked object,
sentences and answer parsing, and the oracle of EVALUATION.md on a HOMER+ day."""

from __future__ import annotations

import numpy as np
import pytest

from hearth.data import load_days, load_household
from hearth.eval.metrics import ground_truth, reference_ticks
from hearth.model.base import WINDOWS, Relocations
from hearth.queries import Question, entropy, expected_gain, oracle_answer, to_relocations
from hearth.queries.beliefs import Beliefs, from_relocations
from hearth.queries.questions import activity_text, object_text, parse_activity_answer, parse_object_answer

HOMER_A = "/work/shared/homer_plus/householdA"


def test_entropy_and_gain_in_bits():
    assert entropy(np.array([[0.5, 0.5], [1.0, 0.0]])) == pytest.approx(1.0)
    coin, heads, tails = np.array([[0.5, 0.5]]), np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])
    # a yes/no answer that settles a fair coin gains one bit; answers not rolled out leave the belief
    assert expected_gain(coin, [0.5, 0.5], [heads, tails]) == pytest.approx(1.0)
    assert expected_gain(coin, [0.5], [heads]) == pytest.approx(entropy(np.array([[0.75, 0.25]])) - 0.5)
    # posteriors that do not average back to the prior: the gain is the answer's mutual information
    # with the object (at most H(u)), not H(prior) − E H(posterior) = 1 bit
    h_answer = -(0.9 * np.log2(0.9) + 0.1 * np.log2(0.1))
    assert expected_gain(coin, [0.9, 0.1], [heads, tails]) == pytest.approx(h_answer)
    # objects add up; an answer that leaves every object as it was gains nothing
    two = np.concatenate([coin, coin])
    assert expected_gain(two, [0.5, 0.5], [np.concatenate([heads, heads]), np.concatenate([tails, tails])]) \
        == pytest.approx(2.0)
    assert expected_gain(two, [0.4, 0.6], [two, two]) == pytest.approx(0.0)


def _beliefs(rng, M=4, S=3):
    d = rng.dirichlet(np.ones(S), size=(M,))
    dist = np.stack([d * (w + 1) / WINDOWS for w in range(WINDOWS)])  # moves grow with the window
    cur = np.zeros(M, dtype=np.int64)
    dist[:, np.arange(M), 0] = 1.0 - dist[:, :, 1:].sum(-1)
    return Beliefs(5, dist, cur, np.broadcast_to(np.array([7, 8, -1]), (WINDOWS, M, S)).copy())


def test_object_answer_conditions_that_object_exactly():
    b = _beliefs(np.random.default_rng(0))
    yes, no = b.answer_object(1, True), b.answer_object(1, False)
    assert yes.p_move[2:, 1] == pytest.approx(1.0) and no.p_move[:3, 1] == pytest.approx(0.0)
    for post in (yes, no):
        assert np.allclose(post.dist.sum(-1), 1.0) and (post.dist >= -1e-12).all()
        assert np.allclose(np.delete(post.dist, 1, axis=1), np.delete(b.dist, 1, axis=1))  # others untouched
    # the odds between destinations are kept when it moves
    assert yes.dist[2, 1, 1] / yes.dist[2, 1, 2] == pytest.approx(b.dist[2, 1, 1] / b.dist[2, 1, 2])


def test_relocations_round_trip_for_a_count_model():
    rng = np.random.default_rng(1)
    R, M = 3, 5
    prob = rng.random((R, WINDOWS, M)).astype(np.float32)
    dest = rng.integers(0, 9, (R, WINDOWS, M))
    dest[0, 0, 0], prob[0, 0, 0] = -1, 0.0
    rel = Relocations(np.arange(R) + 1, dest, prob)
    back = to_relocations([from_relocations(rel, i, np.full(M, 20)) for i in range(R)])
    assert np.allclose(back.prob, prob) and (back.dest == dest).all()


def test_sentences_and_answers():
    assert object_text("food_cereal") == "Will you need the cereal in the next half hour?"
    assert activity_text("breakfast").startswith("Will you be having breakfast soon?")
    assert parse_object_answer(" Yes ") is True and parse_object_answer("no.") is False
    assert parse_object_answer("maybe later") is None
    acts = ("unknown", "idle", "breakfast", "wash_dishes_lunch")
    assert parse_activity_answer("washing the dishes after lunch", acts) == "wash_dishes_lunch"
    assert parse_activity_answer("having breakfast", acts) == "breakfast"
    assert parse_activity_answer("nothing", acts) == "none"
    assert parse_activity_answer("idle", acts) is None and parse_activity_answer("dance", acts) is None
    with pytest.raises(ValueError):
        Question("object")  # an object question names its object


def test_oracle_follows_evaluation_md():
    h = load_household(HOMER_A)
    day = load_days(HOMER_A, h, names=["060"])[0]
    refs = reference_ticks(day.n_ticks)
    truth = ground_truth(h, day, refs)[:, 2]  # 30 minutes
    names = h.names(h.movable)
    for i in range(0, len(refs), 7):
        for m in range(0, len(names), 5):
            assert (oracle_answer(h, day, int(refs[i]), "object", names[m]) == "yes") == (truth[i, m] != -1)
    idle = h.activity_index["idle"]
    for r in refs[::5]:
        a = oracle_answer(h, day, int(r), "activity")
        window = [int(x) for x in day.activity[r:r + 3] if x != idle and x != day.activity[r - 1]]
        assert a == (h.activities[window[0]] if window else "none")


def test_answer_likelihood_from_training_days():
    from hearth.queries.likelihood import AnswerLikelihood, update

    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=[f"{i:03d}" for i in range(10)])
    lk = AnswerLikelihood(h, days)
    names = list(h.names(h.movable))
    bowl, fork, book = names.index("bowl"), names.index("fork"), names.index("book")
    yes = lk.ratios("object", bowl, True)
    assert yes[bowl] > 5 and lk.ratios("object", bowl, False)[bowl] < 0.5  # an answer about the bowl is about it
    assert yes[fork] > yes[book]  # the cutlery goes with the bowl more than the book does
    meal = lk.ratios("activity", activity=h.activity_index["breakfast"])
    assert meal[bowl] > 1 and lk.ratios("activity")[bowl] < meal[bowl]  # "none" says less about the bowl
    morning = lk.ratios("object", bowl, True, minute=8 * 60)  # counted near 8:00, shrunk to the all-day ones
    assert not np.allclose(morning, yes) and np.all((morning >= 1 / 20) & (morning <= 20))
    flat = AnswerLikelihood(h, days, shrink=1e9)  # infinite shrinkage: the all-day ratios at every hour
    assert np.allclose(flat.ratios("object", bowl, True, minute=8 * 60), yes, rtol=1e-4)
    b = _beliefs(np.random.default_rng(2))
    d = update(b.dist, b.cur, np.array([4.0, 1.0, 0.25, 1.0]))
    assert np.allclose(d.sum(-1), 1.0) and np.allclose(d[:, 1], b.dist[:, 1])
    p0, p1 = 1 - b.dist[2, 0, 0], 1 - d[2, 0, 0]
    assert p1 / (1 - p1) == pytest.approx(4 * p0 / (1 - p0))  # Bayes on the odds


def test_coherent_object_answers_average_back_to_the_model():
    from hearth.queries.likelihood import AnswerLikelihood, joint_ratio

    a, b, theta = 0.3, np.array([0.2, 0.5, 0.9, 0.4]), np.array([5.0, 1.0, 0.2, 40.0])
    post = {}
    for moves in (True, False):
        odds = joint_ratio(a, b, theta, moves) * b / (1 - b)
        post[moves] = odds / (1 + odds)
    assert np.allclose(a * post[True] + (1 - a) * post[False], b)  # the answers average back to b
    odds = lambda p: p / (1 - p)
    assert np.allclose(odds(post[True]) / odds(post[False]), theta)  # with the counted odds ratio
    assert post[True][1] == pytest.approx(0.5) and post[False][1] == pytest.approx(0.5)  # θ = 1: no news
    # an answer the model expected says less about the others than one it did not
    assert joint_ratio(0.9, b, theta, True)[0] < joint_ratio(0.3, b, theta, True)[0]
    h = load_household(HOMER_A)
    days = load_days(HOMER_A, h, names=[f"{i:03d}" for i in range(10)])
    names = list(h.names(h.movable))
    bowl, milk = names.index("bowl"), names.index("milk")
    p_move = np.full(len(names), 0.3)
    lk = AnswerLikelihood(h, days)  # coherent by default
    coherent = lk.ratios("object", bowl, True, p_move=p_move)  # all day: the milk goes with the bowl
    unexpected = p_move.copy()
    unexpected[bowl] = 0.1
    assert 1 < coherent[milk] < lk.ratios("object", bowl, True, p_move=unexpected)[milk]
    assert np.allclose(lk.ratios("object", bowl, True, minute=8 * 60),  # without the model's margins: as before
                       AnswerLikelihood(h, days, coherent=False).ratios("object", bowl, True, minute=8 * 60,
                                                                        p_move=p_move))

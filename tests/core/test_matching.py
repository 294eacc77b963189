import numpy as np
import pytest
from rcj_stubs import TableEntailment

from procompnav.core.matching import (
    AIUTA_MAX_QUESTIONS_PER_OBJECT,
    aiuta_decision,
    best_scored,
    consistency_scores,
    fact_consistency,
    most_consistent,
    tied_best,
)
from procompnav.core.types import Fact


@pytest.mark.parametrize(
    "score,expected",
    [(-1, "ask"), (0, "skip"), (4.99, "skip"), (5, "ask"), (6.99, "ask"), (7, "stop"), (10, "stop")],
)
def test_aiuta_decision_thresholds(score, expected):
    assert aiuta_decision(score) == expected


def test_aiuta_abandons_after_four_questions():
    assert AIUTA_MAX_QUESTIONS_PER_OBJECT == 4
    assert aiuta_decision(6, questions_for_object=3) == "ask"
    assert aiuta_decision(6, questions_for_object=4) == "skip"
    assert aiuta_decision(-1, questions_for_object=4) == "skip"
    assert aiuta_decision(8, questions_for_object=4) == "stop"


@pytest.mark.parametrize("bad", [-0.5, 10.5, -2, float("nan")])
def test_aiuta_rejects_out_of_range(bad):
    with pytest.raises(ValueError):
        aiuta_decision(bad)


def test_best_scored_and_ties():
    assert best_scored({5: 3.0, 2: 7.0, 9: 7.0}) == 2
    assert tied_best({5: 3.0, 2: 7.0, 9: 7.0}) == [2, 9]
    assert best_scored({}) is None
    assert best_scored({1: float("nan"), 4: 0.0}) == 4


def test_fact_consistency():
    s = np.array([[0.9, 0.2, 0.5], [0.1, 0.4, 0.5]])
    c = fact_consistency(s, [Fact("a", True), Fact("b", False)])
    assert np.allclose(c, [(0.9 + 0.9) / 2, (0.2 + 0.6) / 2, 0.5])
    assert np.allclose(fact_consistency(np.zeros((0, 3)), []), 0.5)
    with pytest.raises(ValueError):
        fact_consistency(s, [Fact("a", True)])


def test_consistency_scores_uses_one_call():
    model = TableEntailment({("d1", "red"): 8.0}, default=-8.0)
    c = consistency_scores(model, ["d0", "d1"], [Fact("red", True), Fact("tv", False)], "cabinet")
    assert model.calls == 1
    assert c[1] > 0.99 and 0.49 < c[0] < 0.51


def test_most_consistent_tie_smallest_id():
    assert most_consistent([7, 3, 5], np.array([0.5, 0.9, 0.9])) == 3
    with pytest.raises(ValueError):
        most_consistent([], np.array([]))

import numpy as np
import pytest
from rcj_stubs import TableEntailment

from procompnav.core.entailment import HYPOTHESIS_TEMPLATE, entailment_score, hypothesis, score_matrix
from procompnav.errors import BackendError


def sigmoid(x):
    return 1.0 / (1.0 + np.exp(-x))


def test_entailment_score_formula():
    logits = np.array([[2.0, 0.5, 1.0], [0.0, 3.0, -1.0], [1.0, 1.0, 1.0]])
    expected = sigmoid(logits[:, 0] - np.maximum(logits[:, 1], logits[:, 2]))
    assert np.allclose(entailment_score(logits), expected)
    assert entailment_score(np.array([1.0, 1.0, 0.0])) == pytest.approx(0.5)


def test_entailment_score_is_stable_for_huge_logits():
    s = entailment_score(
        np.array([[1e308, -1e308, 0.0], [-1e308, 1e308, 0.0], [800.0, 0, 0], [-800.0, 0, 0]])
    )
    assert np.all(np.isfinite(s))
    assert s.tolist() == [1.0, 0.0, 1.0, 0.0]


def test_entailment_score_shapes():
    assert entailment_score(np.zeros((2, 4, 3))).shape == (2, 4)
    with pytest.raises(ValueError, match="last axis"):
        entailment_score(np.zeros((2, 2)))


def test_hypothesis_template():
    assert hypothesis("dresser", "a red box nearby") == "the dresser has the attribute a red box nearby"
    assert "{category}" in HYPOTHESIS_TEMPLATE and "{attribute}" in HYPOTHESIS_TEMPLATE


def test_score_matrix_one_batched_call_row_major():
    descs = ["d0", "d1", "d2"]
    attrs = ["a", "b"]
    model = TableEntailment({("d1", "a"): 6.0, ("d2", "b"): 6.0}, default=-6.0)
    s = score_matrix(model, descs, attrs, "cabinet")
    assert model.calls == 1 and model.pairs == 6
    assert s.shape == (2, 3)
    assert (s > 0.99).tolist() == [[False, True, False], [False, False, True]]


def test_score_matrix_empty_makes_no_call():
    model = TableEntailment({})
    assert score_matrix(model, [], ["a"], "c").shape == (1, 0)
    assert score_matrix(model, ["d"], [], "c").shape == (0, 1)
    assert model.calls == 0


class BadShape:
    def logits(self, premises, hypotheses):
        return np.zeros((len(premises), 2))


class NaNLogits:
    def logits(self, premises, hypotheses):
        return np.full((len(premises), 3), np.nan)


def test_score_matrix_rejects_bad_backends():
    with pytest.raises(BackendError, match="shape"):
        score_matrix(BadShape(), ["d"], ["a"], "c")
    with pytest.raises(BackendError, match="NaN"):
        score_matrix(NaNLogits(), ["d"], ["a"], "c")

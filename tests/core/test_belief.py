"""The belief's mathematics: likelihoods from NLI, Bayes updates, expected information gain."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from procompnav.core.belief import (
    entropy_bits,
    expected_information_gain,
    has_probability,
    marginal,
    neutral_from_omission,
    nli_probabilities,
    prior,
    update,
    yes_likelihood,
)

ENTAILED, SILENT, CONTRADICTED = [4.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 4.0]


def test_neutral_is_unknown_not_no():
    logits = np.array([ENTAILED, SILENT, CONTRADICTED])
    h = has_probability(logits, "nli3", neutral_yes=0.2)
    assert h[0] > 0.9 and h[2] < 0.05
    assert 0.15 < h[1] < 0.25  # the base rate, not "no"
    s = has_probability(logits, "score")  # the paper's score reads silence as no
    assert s[1] == pytest.approx(s[2]) and s[1] < 0.05


def test_softmax_is_stable_for_huge_logits():
    p = nli_probabilities(np.array([1e300, 0.0, -1e300]))
    assert np.allclose(p, [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="last axis of 3"):
        nli_probabilities(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="nli3"):
        has_probability(np.zeros(3), "bogus")


def test_prior_and_bayes_by_hand():
    b = prior(3, 0.25)
    assert marginal(b).tolist() == [0.25, 0.25, 0.25, 0.25]
    p_yes = yes_likelihood(np.array([1.0, 1.0, 0.0, 0.5]), np.array([0.1]))  # candidates + out
    assert p_yes[:, 0].tolist() == pytest.approx([0.9, 0.9, 0.1, 0.5])
    post = marginal(update(b, p_yes, True))
    assert post.tolist() == pytest.approx(np.array([0.9, 0.9, 0.1, 0.5]) / 2.4)
    assert prior(0, 0.1).tolist() == [[1.0]]  # an empty pool: the target is not in it
    with pytest.raises(ValueError, match="probability 0"):
        update(prior(1, 0.0), np.array([[1.0], [1.0]]), False)


def test_gain_of_a_perfect_split_is_one_bit_and_of_a_useless_question_zero():
    b = prior(4, 0.0)
    split = yes_likelihood(np.array([1.0, 1.0, 0.0, 0.0, 0.5]), np.array([0.0]))
    assert expected_information_gain(b, split) == pytest.approx(1.0)
    same = yes_likelihood(np.array([1.0, 1.0, 1.0, 1.0, 0.5]), np.array([0.0]))
    assert expected_information_gain(b, same) == pytest.approx(0.0, abs=1e-12)
    noisy = yes_likelihood(np.array([1.0, 1.0, 0.0, 0.0, 0.5]), np.array([0.1]))
    assert 0.0 < expected_information_gain(b, noisy) < 1.0  # an unreliable user tells less


@st.composite
def beliefs(draw):
    h = draw(st.integers(1, 9))
    k = draw(st.integers(1, 4))
    unit = st.floats(0.0, 1.0, allow_nan=False)
    b = draw(arrays(np.float64, (h, k), elements=unit)) + 1e-9
    p = draw(arrays(np.float64, (h, k), elements=unit))
    return b / b.sum(), p


@settings(max_examples=300, deadline=None)
@given(beliefs())
def test_expected_gain_is_never_negative_and_is_the_entropy_reduction(bp):
    b, p_yes = bp
    gain = expected_information_gain(b, p_yes)
    assert 0.0 <= gain <= 1.0
    py = float((b * p_yes).sum())
    if 1e-6 < py < 1 - 1e-6:
        after = py * entropy_bits(marginal(update(b, p_yes, True)))
        after += (1 - py) * entropy_bits(marginal(update(b, p_yes, False)))
        assert gain == pytest.approx(entropy_bits(marginal(b)) - after, abs=1e-7)


@settings(max_examples=200, deadline=None)
@given(beliefs(), st.lists(st.booleans(), min_size=1, max_size=6))
def test_beliefs_sum_to_one_after_any_answers(bp, answers):
    b, p_yes = bp
    p_yes = np.clip(p_yes, 0.01, 0.99)  # every answer stays possible
    for a in answers:
        b = update(b, p_yes, a)
        assert b.sum() == pytest.approx(1.0) and (b >= 0).all()


def test_neutral_from_omission_is_bayes_on_the_captioners_recall():
    rare, common = np.array([0.95, 0.02, 0.02, 0.02, 0.02]), np.array([0.95, 0.95, 0.95, 0.95, 0.02])
    assert neutral_from_omission(rare, 0.0) == 0.0  # a caption that never omits: silent means no
    assert 0.0 < neutral_from_omission(rare, 0.33) < neutral_from_omission(common, 0.33) < 1.0
    share = (rare.sum() + 0.5) / (6 * 0.67)
    assert neutral_from_omission(rare, 0.33) == pytest.approx(0.33 * share / (0.33 * share + 1 - share))
    assert neutral_from_omission(rare, 0.5) > neutral_from_omission(rare, 0.33)  # more omissions

"""The belief's mathematics: likelihoods from NLI, Bayes updates, expected information gain."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from procompnav.core.belief import (
    check_weights,
    entropy_bits,
    expected_error_reduction,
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


@settings(max_examples=300, deadline=None)
@given(beliefs(), st.integers(1, 4))
def test_expected_error_reduction_is_never_negative_and_matches_its_definition(bp, n_groups):
    b, p_yes = bp
    groups = np.arange(b.shape[0]) % n_groups
    value = expected_error_reduction(b, p_yes, groups)
    assert 0.0 <= value <= 1.0

    def p_right(x):
        return max(float(marginal(x)[groups == g].sum()) for g in range(n_groups))

    py = float((b * p_yes).sum())
    if 1e-6 < py < 1 - 1e-6:
        after = py * p_right(update(b, p_yes, True)) + (1 - py) * p_right(update(b, p_yes, False))
        assert value == pytest.approx(after - p_right(b), abs=1e-7)


def test_a_question_that_cannot_change_the_choice_has_no_value():
    b = prior(3, 0.0)
    splits_twins = np.array([[1.0], [0.0], [0.5], [0.5]])  # candidates 0 and 1 are one decision class
    assert expected_error_reduction(b, splits_twins, np.array([0, 0, 1, 2])) == pytest.approx(0.0)
    assert expected_error_reduction(b, splits_twins) > 0.0  # as separate choices it pays
    assert expected_information_gain(b, splits_twins) > 0.0  # though it carries information


def test_neutral_from_omission_is_bayes_on_the_captioners_recall():
    rare, common = np.array([0.95, 0.02, 0.02, 0.02, 0.02]), np.array([0.95, 0.95, 0.95, 0.95, 0.02])
    assert neutral_from_omission(rare, 0.0) == 0.0  # a caption that never omits: silent means no
    assert 0.0 < neutral_from_omission(rare, 0.33) < neutral_from_omission(common, 0.33) < 1.0
    share = (rare.sum() + 0.5) / (6 * 0.67)
    assert neutral_from_omission(rare, 0.33) == pytest.approx(0.33 * share / (0.33 * share + 1 - share))
    assert neutral_from_omission(rare, 0.5) > neutral_from_omission(rare, 0.33)  # more omissions


# --- the category check's answers as prior evidence (rcj.belief_check_prior) --------------------
def test_check_weights_are_bayes_on_the_checks_error_rates():
    r, f = 0.1, 0.3
    answers = [True, True, False, None]
    w = check_weights(answers, r, f)
    # pi from the smoothed share of yes among the three checked: (2 + 1) / (3 + 2) = 0.6
    pi = (0.6 - f) / (1 - r - f)
    assert w[0] == pytest.approx((1 - r) / (pi * (1 - r) + (1 - pi) * f))
    assert w[2] == pytest.approx(r / (pi * r + (1 - pi) * (1 - f)))
    assert w[3] == 1.0 and w[0] == w[1] > 1.0 > w[2]
    # a pool the check likes everywhere gives its one "no" more weight than a pool of "no"s does
    liked = check_weights([True] * 8 + [False], r, f)[-1]
    disliked = check_weights([True] + [False] * 8, r, f)[-1]
    assert liked > disliked
    # a check that never errs settles it: a "no" is never the target
    assert check_weights([True, False], 0.0, 0.0).tolist()[1] == 0.0
    assert check_weights([None, None], r, f).tolist() == [1.0, 1.0]
    with pytest.raises(ValueError, match="r \\+ f < 1"):
        check_weights([True], 0.6, 0.5)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.sampled_from([True, False, None]), min_size=1, max_size=9),
    st.floats(0.0, 0.45),
    st.floats(0.0, 0.45),
    st.floats(0.01, 0.9),
)
def test_a_weighted_prior_sums_to_one_and_orders_candidates_by_their_check(answers, r, f, p_out):
    w = check_weights(answers, r, f)
    b = prior(len(answers), p_out, 3, w)
    assert b.shape == (len(answers) + 1, 3) and b.sum() == pytest.approx(1.0)
    m = marginal(b)[:-1]
    for i, a in enumerate(answers):
        for j, c in enumerate(answers):
            if a is True and c is False:
                assert m[i] >= m[j]
    # equal weights are the uniform prior
    assert np.allclose(prior(len(answers), p_out, 3, np.ones(len(answers))), prior(len(answers), p_out, 3))
    with pytest.raises(ValueError, match="prior weights"):
        prior(2, p_out, 1, np.array([1.0]))
    with pytest.raises(ValueError, match="no hypothesis"):
        prior(2, 0.0, 1, np.zeros(2))

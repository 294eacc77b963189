import numpy as np
import pytest

from procompnav.backends.offline.entailment import FactEntailmentModel, split_hypothesis
from procompnav.core.entailment import entailment_score, hypothesis, score_matrix

DESC = (
    "The cabinet is red and rectangular. There is a blue square box on top of it. "
    "Next to the cabinet there is a white lamp."
)


def s(model, premise, attribute, category="cabinet"):
    return float(entailment_score(model.logits([premise], [hypothesis(category, attribute)]))[0])


@pytest.mark.parametrize(
    "attribute",
    [
        "red color",
        "red",
        "rectangular shape",
        "a blue box on top",
        "blue box nearby",
        "a box on top",
        "a lamp next to it",
        "white lamp nearby",
        "red and rectangular",
    ],
)
def test_stated_attributes_are_entailed_confidently(attribute):
    assert s(FactEntailmentModel(), DESC, attribute) > 0.95


@pytest.mark.parametrize(
    "attribute,verdict",
    [
        ("blue color", "contradicted"),
        ("a tv on top", "contradicted"),
        ("a red box on top", "contradicted"),
        ("wooden", "neutral"),
        ("a plant next to it", "neutral"),
        ("large size", "neutral"),
        ("shiny", "neutral"),
        ("no box on top", "contradicted"),
    ],
)
def test_other_attributes_score_low(attribute, verdict):
    m = FactEntailmentModel()
    assert m.verdict(DESC, hypothesis("cabinet", attribute)) == verdict
    assert s(m, DESC, attribute) < 0.05


def test_logit_columns_follow_the_protocol_order():
    m = FactEntailmentModel(margin=3.5)
    lg = m.logits([DESC, DESC, DESC], [hypothesis("cabinet", a) for a in ("red", "wooden", "blue")])
    assert lg.shape == (3, 3)
    assert np.argmax(lg, axis=1).tolist() == [0, 1, 2]  # E, N, C
    assert np.allclose(
        entailment_score(lg), [1 / (1 + np.exp(-3.5)), 1 / (1 + np.exp(3.5)), 1 / (1 + np.exp(3.5))]
    )


def test_synonym_category_in_the_hypothesis():
    m = FactEntailmentModel()
    assert s(m, DESC.replace("cabinet", "cupboard"), "red", category="cabinet") > 0.95
    assert s(m, "The couch is blue.", "blue color", category="sofa") > 0.95


def test_works_through_the_core_score_matrix():
    m = FactEntailmentModel()
    other = "The cabinet is red and rectangular. On top of it is a yellow vase."
    sm = score_matrix(m, [DESC, other], ["a blue box on top", "red color", "a yellow vase on top"], "cabinet")
    assert (sm > 0.9).tolist() == [[True, False], [True, True], [False, True]]


def test_noise_is_seeded_and_order_independent():
    noisy = FactEntailmentModel(seed=3, flip_rate=0.3, logit_noise=0.5)
    hyps = [hypothesis("cabinet", a) for a in ("red", "blue", "wooden", "a box on top")] * 25
    prem = [DESC] * len(hyps)
    a = noisy.logits(prem, hyps)
    b = FactEntailmentModel(seed=3, flip_rate=0.3, logit_noise=0.5).logits(prem[::-1], hyps[::-1])[::-1]
    assert np.array_equal(a, b)
    clean = FactEntailmentModel().logits(prem, hyps)
    assert not np.array_equal(a, clean)
    with pytest.raises(ValueError, match="pair up"):
        noisy.logits([DESC], [])


def test_split_hypothesis():
    assert split_hypothesis("the tv stand has the attribute a red box on top.") == (
        "tv stand",
        "a red box on top",
    )
    assert split_hypothesis("something else") == (None, "something else")


def test_paper_hypothesis_template_without_category():
    # rcj.hypothesis_style="instance": the template has no {category}; this raised IndexError
    from procompnav.core.entailment import PAPER_HYPOTHESIS_TEMPLATE as paper

    assert split_hypothesis("the instance has attribute red color", paper) == (None, "red color")
    m = FactEntailmentModel(template=paper)
    sm = score_matrix(m, [DESC, "The cabinet is green."], ["red color"], "cabinet", paper)
    assert (sm > 0.9).tolist() == [[True, False]]

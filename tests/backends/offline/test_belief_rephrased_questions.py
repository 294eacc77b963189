"""The belief policy never asks a relation again in other words (issue 28 item 10).

The offline proposer offers a nearby object's more general form ("a pink tall chair nearby") once
its specific form ("... next to it") was asked (its documented fallback); `rcj.policy.skip_overlapping`
must see that as the same question. The candidates are those of `procompnav demo --preset robust
--seed 0`, which asked both forms of two objects.
"""

import itertools

import numpy as np

from procompnav.backends.offline.entailment import FactEntailmentModel
from procompnav.backends.offline.proposer import OfflineAttributeProposer
from procompnav.config import load_config
from procompnav.core.config import BeliefPolicy
from procompnav.core.rcj import RecursiveComparativeJudgment
from procompnav.core.rcj_belief import content_words, overlaps
from procompnav.core.types import Answer, Candidate

TARGET = (
    "This desk is rectangular, beige and metal. The desk has a pink tall chair and a gray wide tv next to it."
)
PLAIN = "This desk is rectangular, beige and metal."


class YesUser:
    """The oracle of the demo's target, which has every property asked there."""

    def __init__(self):
        self.asked = []

    def answer(self, question):
        self.asked.append(question.attribute)
        return Answer(text="Yes", value=True, tokens=1)


def _candidates():
    emb = np.eye(3) + 0.05
    descs = [TARGET, PLAIN, PLAIN]
    return [
        Candidate(id=i, description=d, text_embedding=emb[k], image_embedding=emb[k])
        for k, (i, d) in enumerate(zip([1, 3, 4], descs, strict=True))
    ]


def test_the_robust_preset_does_not_ask_next_to_it_and_nearby_of_one_object():
    cfg = load_config("robust").rcj
    assert isinstance(cfg.policy, BeliefPolicy) and cfg.policy.skip_overlapping
    user = YesUser()
    RecursiveComparativeJudgment(cfg, OfflineAttributeProposer(), FactEntailmentModel()).run(
        _candidates(), "desk", user
    )
    assert "a pink tall chair next to it" in user.asked
    rephrased = [
        (a, b) for a, b in itertools.permutations(user.asked, 2) if a.replace("next to it", "nearby") == b
    ]
    assert not rephrased, user.asked
    assert not any(overlaps(b, user.asked[:k]) for k, b in enumerate(user.asked)), user.asked


def test_a_relation_in_other_words_overlaps_and_another_relation_does_not():
    asked = ["a pink tall chair next to it"]
    assert overlaps("a pink tall chair nearby", asked) and overlaps("a pink chair beside it", asked)
    assert overlaps("a pink tall chair close to it", asked)
    assert not overlaps("a pink tall chair on top of it", asked)
    assert not overlaps("a gray wide tv nearby", asked)
    assert content_words("a lamp on top of it") == content_words("a lamp atop it") == {"lamp", "on-top"}
    assert content_words("a box beneath it") == content_words("a box under it") == {"box", "under"}

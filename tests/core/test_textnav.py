import numpy as np
import pytest
from rcj_stubs import TableEntailment, Verifier

from procompnav.core.config import RCJConfig
from procompnav.core.textnav import TextNavRCJ
from procompnav.core.types import Candidate

D = [
    "A white cabinet next to a fridge.",  # 0: the target
    "A white cabinet next to a sink.",  # 1
    "A brown cabinet under a TV.",  # 2
    "A brown cabinet next to a bed.",  # 3
]
EMB = np.array([[1.0, 0.1, 0.0], [1.0, 0.2, 0.0], [0.0, 1.0, 0.1], [0.1, 1.0, 0.2]])
GOAL = "a white cabinet next to a fridge"


def cands(n=4):
    return [
        Candidate(id=k, description=D[k], text_embedding=EMB[k], image_embedding=EMB[k]) for k in range(n)
    ]


def nli():
    logits = {"white": [5, 5, -5, -5], "next to a fridge": [5, -5, -5, -5], "cabinet": [5, 5, 5, 5]}
    return TableEntailment({(D[k], a): float(v[k]) for a, v in logits.items() for k in range(4)})


def test_textnav_narrows_to_target_and_verifies_it():
    verifier = Verifier({D[0]})
    model = nli()
    res = TextNavRCJ(RCJConfig(), model, verifier).run(
        cands(), "cabinet", GOAL, ["white", "next to a fridge"]
    )
    assert res.status == "target_found" and res.selected == 0 and not res.forced
    assert model.calls == 1  # the fixed attribute set is scored once for the whole pool
    assert verifier.calls == [D[0]]
    assert res.rounds[0].pool == (0, 1, 2, 3) and res.rounds[0].attribute_source == "goal"
    assert res.rounds[-1].note == "verifier accepted candidate 0"
    assert res.questions_asked == 0
    shown = []  # each round also goes to on_round, once and in order (the agent's live events)
    again = TextNavRCJ(RCJConfig(), nli(), Verifier({D[0]})).run(
        cands(), "cabinet", GOAL, ["white", "next to a fridge"], on_round=shown.append
    )
    assert tuple(shown) == again.rounds == res.rounds


def test_textnav_rejection_resumes_pool_construction():
    res = TextNavRCJ(RCJConfig(), nli(), Verifier(set())).run(
        cands(), "cabinet", GOAL, ["white", "next to a fridge"]
    )
    assert res.status == "need_more_candidates" and res.selected is None
    assert "rejected" in res.reason


def test_textnav_empty_remainder_verifies_highest_score():
    # "cabinet" is entailed by all: refinement absorbs G_r; verify the best-scored (ties -> smallest id)
    verifier = Verifier({D[0]})
    res = TextNavRCJ(RCJConfig(), nli(), verifier).run(cands(), "cabinet", GOAL, ["cabinet"])
    assert verifier.calls == [D[0]] and res.selected == 0
    assert res.rounds[0].refined_remainder == ()


def test_textnav_single_candidate_verification_switch():
    v = Verifier(set())
    assert (
        TextNavRCJ(RCJConfig(), nli(), v).run(cands(1), "cabinet", GOAL, ["white"]).status
        == "need_more_candidates"
    )
    res = TextNavRCJ(RCJConfig(textnav_verify_single=False), nli(), v).run(
        cands(1), "cabinet", GOAL, ["white"]
    )
    assert res.status == "target_found" and res.selected == 0


def test_textnav_two_way_refinement_can_empty_core():
    # G_c = {0, 1} by similarity; "brown" is held by neither -> two-way refinement empties G_c
    model = TableEntailment({(D[k], "brown"): v for k, v in enumerate([-5.0, -5.0, 5.0, 5.0])})
    one_way = TextNavRCJ(RCJConfig(), model, Verifier({D[2]})).run(cands(), "cabinet", GOAL, ["brown"])
    two_way = TextNavRCJ(RCJConfig(textnav_two_way_refinement=True), model, Verifier({D[2]})).run(
        cands(), "cabinet", GOAL, ["brown"]
    )
    assert one_way.rounds[0].refined_core == (0, 1, 2, 3)
    assert two_way.rounds[0].refined_core == (2, 3) and two_way.rounds[0].refined_remainder == (0, 1)
    assert two_way.selected == 2  # U <- {2, 3}, then G_c = {2}; verified


def test_textnav_empty_attributes_use_the_goal_text():
    model = TableEntailment({(D[0], GOAL): 5.0})
    res = TextNavRCJ(RCJConfig(), model, Verifier({D[0]})).run(cands(), "cabinet", GOAL, [])
    assert res.rounds[0].attributes == (GOAL,) and res.selected == 0


def test_textnav_bounded_and_empty_pool():
    res = TextNavRCJ(RCJConfig(max_rounds=1), nli(), Verifier({D[0]})).run(
        cands(), "cabinet", GOAL, ["white"]
    )
    assert len(res.rounds) == 1 and res.forced and res.status == "forced_choice" and res.selected == 0
    empty = TextNavRCJ(RCJConfig(), nli(), Verifier(set())).run([], "cabinet", GOAL, ["white"])
    assert empty.status == "need_more_candidates"
    with pytest.raises(ValueError):
        TextNavRCJ(RCJConfig(), nli(), Verifier(set())).run(cands(2) + cands(1), "cabinet", GOAL, ["white"])


def test_textnav_isolating_on_the_last_allowed_round_still_verifies():
    verifier = Verifier({D[0]})
    res = TextNavRCJ(RCJConfig(max_rounds=2), nli(), verifier).run(
        cands(), "cabinet", GOAL, ["white", "next to a fridge"]
    )
    assert res.status == "target_found" and not res.forced and verifier.calls == [D[0]]

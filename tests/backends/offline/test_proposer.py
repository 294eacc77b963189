from procompnav.backends.offline.entailment import FactEntailmentModel
from procompnav.backends.offline.language import Nearby, ObjectFacts, render_description
from procompnav.backends.offline.proposer import OfflineAttributeProposer
from procompnav.core.entailment import score_matrix

A = ObjectFacts.make(
    {"color": "red", "shape": "rectangular"},
    [Nearby("on_top_of", "box", "blue", "square"), Nearby("next_to", "lamp", "white")],
)
B = ObjectFacts.make(
    {"color": "red", "shape": "rectangular"},
    [Nearby("on_top_of", "box", "blue"), Nearby("under", "rug", "gray")],
)
C = ObjectFacts.make({"color": "brown", "shape": "rectangular"}, [Nearby("next_to", "box", "blue")])


def texts(*facts):
    return [render_description(f, "cabinet", seed=i) for i, f in enumerate(facts)]


def test_returns_only_properties_true_of_every_core_description():
    core = texts(A, B)
    props = OfflineAttributeProposer().propose(core, "cabinet", [])
    assert props == ["red color", "rectangular shape", "a blue box on top"]
    scores = score_matrix(FactEntailmentModel(), core, props, "cabinet")
    assert (scores > 0.95).all()


def test_generalises_where_the_details_differ():
    props = OfflineAttributeProposer().propose(texts(A, B, C), "cabinet", [])
    assert props == ["rectangular shape", "a blue box nearby"]


def test_excludes_attributes_already_asked_also_reworded():
    p = OfflineAttributeProposer()
    props = p.propose(texts(A, B), "cabinet", ["Red color", "a blue box on top of it"])
    assert "red color" not in props and "a blue box on top" not in props
    # the more general forms come back only once the specific one is excluded
    assert "a box on top" in props and "a blue box nearby" in props
    assert "rectangular shape" in props


def test_single_candidate_gives_its_distinctive_properties():
    props = OfflineAttributeProposer().propose(texts(A), "cabinet", [])
    assert props == ["red color", "rectangular shape", "a blue square box on top", "a white lamp next to it"]


def test_limits_and_determinism():
    many = ObjectFacts.make(
        {"color": "red", "shape": "long"},
        [
            Nearby("next_to", c, "green")
            for c in ("box", "vase", "book", "bowl", "clock", "towel", "laptop", "bottle", "basket", "pillow")
        ],
    )
    p = OfflineAttributeProposer()
    out = p.propose(texts(many), "cabinet", [])
    assert len(out) == 10 and all(len(a.split()) <= 10 for a in out)
    assert out == p.propose(texts(many), "cabinet", [])
    assert OfflineAttributeProposer(max_attributes=3).propose(texts(many), "cabinet", []) == out[:3]
    assert p.propose([], "cabinet", []) == []
    assert p.propose(["Nothing to see."], "cabinet", []) == []


def test_goal_attributes_for_textnav():
    p = OfflineAttributeProposer()
    goal = "A large red wooden cabinet with a tall shape. It is in the kitchen. A blue vase is on top of it."
    assert p.goal_attributes(goal, "cabinet") == [
        "red color",
        "tall shape",
        "made of wood",
        "large size",
        "in the kitchen",
        "a blue vase on top",
    ]
    assert p.goal_attributes("Something nice.", "cabinet") == ["Something nice."]

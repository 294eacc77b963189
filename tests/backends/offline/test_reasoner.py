from procompnav.backends.offline.language import Nearby, parse_description
from procompnav.backends.offline.reasoner import OfflineMatchingReasoner

D1 = "The cabinet is red and rectangular. There is a blue box on top of it. Next to it there is a white lamp."
D2 = "The cabinet is brown. There is a green vase on top of it."


def test_score_scale():
    r = OfflineMatchingReasoner()
    assert r.score(D1, "", "cabinet") == -1.0
    assert r.score(D1, "Nothing known.", "cabinet") == -1.0
    assert r.score(D1, "The cabinet is red. There is a blue box on top of it.", "cabinet") == 10.0
    assert r.score(D1, "The cabinet is red. It is made of wood.", "cabinet") == 7.5  # one confirmed, one open
    assert r.score(D1, "It is made of wood.", "cabinet") == 5.0  # nothing confirmed
    assert r.score(D2, "The cabinet is red. There is a blue box on top of it.", "cabinet") == 0.0
    assert r.score(D1, "The cabinet is red. There is a tv on top of it.", "cabinet") < 5.0  # contradiction


def test_score_noise_is_seeded():
    a = OfflineMatchingReasoner(seed=1, score_noise=1.0)
    b = OfflineMatchingReasoner(seed=1, score_noise=1.0)
    facts = "The cabinet is red."
    assert a.score(D1, facts, "cabinet") == b.score(D1, facts, "cabinet")
    assert 0.0 <= a.score(D1, facts, "cabinet") <= 10.0


def test_question_asks_about_what_is_not_known_yet():
    r = OfflineMatchingReasoner()
    assert r.question(D1, "", "cabinet") == "What color is the cabinet?"
    assert r.question(D1, "It is red.", "cabinet") == "What is on top of the cabinet?"
    assert (
        r.question(D1, "It is red. There is nothing on top of it.", "cabinet")
        == "What is next to the cabinet?"
    )
    # the description says nothing about what is under it, so that comes after what it does say
    q = r.question(
        D1, "It is red and rectangular. There is a box on top of it. There is a lamp next to it.", "cabinet"
    )
    assert q == "What is under the cabinet?"


def test_update_facts_from_bare_answers():
    r = OfflineMatchingReasoner()
    f = r.update_facts("", "What color is the cabinet?", "Red.", "cabinet")
    f = r.update_facts(f, "What is on top of the cabinet?", "A blue box.", "cabinet")
    f = r.update_facts(f, "What is under the cabinet?", "Nothing.", "cabinet")
    f = r.update_facts(f, "What is next to it?", "I don't know.", "cabinet")
    known = parse_description(f, "cabinet")
    assert known.get("color") == "red"
    assert known.nearby == (Nearby("on_top_of", "box", "blue"),)
    assert known.absent == (Nearby("under", None),)
    assert r.score(D1, f, "cabinet") == 8.3  # red and the box confirmed, "nothing under" open
    assert r.update_facts("", "What is it?", "No idea.", "cabinet") == ""


def test_select_and_open_question_for_pooled_matching():
    r = OfflineMatchingReasoner()
    facts = "The cabinet is red. There is a blue box on top of it."
    assert r.select([D2, D1, D1], facts, "cabinet") == 1
    assert r.select([D2, D2], "", "cabinet") == 0
    assert r.open_question(D1, "", "cabinet") == r.question(D1, "", "cabinet")

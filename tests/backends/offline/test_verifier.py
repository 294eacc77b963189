from procompnav.backends.offline.verifier import OfflineTextGoalVerifier

GOAL = (
    "A large red wooden cabinet with a rectangular shape. It is in the kitchen. "
    "A blue box is on top of it. It is next to a white lamp."
)


def test_accepts_the_same_object_seen_partly():
    v = OfflineTextGoalVerifier()
    d = "The cabinet is red and rectangular. There is a blue box on top of it. It is in the kitchen."
    assert v.verify(GOAL, d, "cabinet")


def test_rejects_an_own_attribute_contradiction():
    v = OfflineTextGoalVerifier()
    d = (
        "The cabinet is brown, large, wooden and rectangular. It is in the kitchen. There is a blue box on top of it. "
        "There is a white lamp next to it."
    )
    net, veto = v.overlap(GOAL, d, "cabinet")
    assert veto and not v.verify(GOAL, d, "cabinet")


def test_surroundings_alone_do_not_veto_but_too_little_overlap_rejects():
    v = OfflineTextGoalVerifier()
    look_alike = "The cabinet is red and rectangular. There is a green vase on top of it."
    assert not v.verify(GOAL, look_alike, "cabinet")
    assert v.overlap(GOAL, look_alike, "cabinet")[1] is False
    assert not v.verify(GOAL, "A cabinet.", "cabinet")
    assert not v.verify("Something.", "The cabinet is red.", "cabinet")
    assert OfflineTextGoalVerifier(min_overlap=0.0).verify(GOAL, "The cabinet is red.", "cabinet")

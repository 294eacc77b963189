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


def _pairs(n: int) -> list[tuple[str, bool]]:
    """``n`` distinct matching and ``n`` distinct non-matching descriptions of GOAL's cabinet."""
    out = []
    for i in range(n):
        room = f"It is in the kitchen. It is {i} steps from the door."
        out.append((f"The cabinet is red and rectangular. There is a blue box on top of it. {room}", True))
        out.append((f"The cabinet is brown and rectangular. {room}", False))
    return out


def test_seeded_false_accept_and_reject_rates_flip_the_rule_at_about_their_rates():
    from procompnav.backends.factory import make_verifier
    from procompnav.config import load_config

    pairs = _pairs(300)
    rule = OfflineTextGoalVerifier()
    assert [rule.verify(GOAL, d, "cabinet") for d, _ in pairs] == [m for _, m in pairs]
    noisy = make_verifier(
        load_config(
            None,
            ["models.noise.verifier_false_accept_rate=0.2", "models.noise.verifier_false_reject_rate=0.6"],
        ).models
    )
    said = [noisy.verify(GOAL, d, "cabinet") for d, _ in pairs]
    false_yes = sum(s and not m for s, (_, m) in zip(said, pairs, strict=True)) / 300
    false_no = sum(m and not s for s, (_, m) in zip(said, pairs, strict=True)) / 300
    assert 0.12 < false_yes < 0.28 and 0.5 < false_no < 0.7
    # drawn once per pair: the same pair gets the same verdict; another seed draws other errors
    assert said == [noisy.verify(GOAL, d, "cabinet") for d, _ in pairs]
    other = OfflineTextGoalVerifier(seed=1, false_accept_rate=0.2, false_reject_rate=0.6)
    assert said != [other.verify(GOAL, d, "cabinet") for d, _ in pairs]


def test_default_verifier_has_no_errors():
    from procompnav.backends.factory import make_verifier
    from procompnav.config import load_config

    v = make_verifier(load_config(None, []).models)
    assert (v.false_accept_rate, v.false_reject_rate) == (0.0, 0.0)
    assert [v.verify(GOAL, d, "cabinet") for d, _ in _pairs(50)] == [m for _, m in _pairs(50)]

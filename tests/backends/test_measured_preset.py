"""realistic_measured: the realistic profile with the measured text user's and verifier's rates, each read from its file."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from procompnav.config import load_config

MEASURED = Path(__file__).resolve().parents[2] / "docs" / "measured" / "text_errors.json"


def test_realistic_measured_sets_only_the_measured_rates_as_measured():
    measured = load_config("realistic_measured")
    realistic = load_config("realistic")
    # everything but the user's yes/no error model and the TextNav verifier's errors is the realistic profile's
    noise = replace(measured.models.noise, verifier_false_accept_rate=0.0, verifier_false_reject_rate=0.0)
    assert replace(measured, user=realistic.user, models=replace(measured.models, noise=noise)) == realistic
    roles = json.loads(MEASURED.read_text(encoding="utf-8"))["roles"]
    user = roles["user"]
    # each rate is the measurement, rounded to three places (never a tuned value)
    assert measured.user.color_error_rate == pytest.approx(round(user["colour"]["error_rate"], 3))
    assert measured.user.attribute_error_rate == pytest.approx(round(user["attribute"]["error_rate"], 3))
    assert measured.user.relation_error_rate == pytest.approx(round(user["relation"]["error_rate"], 3))
    # the relation rate is per nearby-object question: existence is inside it, not counted twice
    assert measured.user.existence_error_rate == 0.0
    assert measured.user.small_object_factor == 1.0  # the rates average over small and large targets
    # what the measurement does not touch stays the realistic profile's
    assert measured.user.open_answer_tokens == realistic.user.open_answer_tokens
    assert measured.user.yes_no_punctuated == realistic.user.yes_no_punctuated
    # the TextNav verifier's one-sided rates over all its questions: "yes" to a false one, "no" to a true one
    verifier = roles["verifier"]["all"]
    assert measured.models.noise.verifier_false_accept_rate == pytest.approx(
        round(verifier["false_yes_rate"], 3)
    )
    assert measured.models.noise.verifier_false_reject_rate == pytest.approx(
        round(verifier["false_no_rate"], 3)
    )

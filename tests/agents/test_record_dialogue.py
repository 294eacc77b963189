"""EpisodeRecord JSON round trip, the dialogue accounting, timers and the agent config."""

import json
import math

import numpy as np
import pytest

from procompnav.agents.config import AgentConfig
from procompnav.agents.dialogue import Dialogue
from procompnav.agents.models import Models, timed
from procompnav.agents.record import EpisodeRecord
from procompnav.agents.timing import Timed, Timer
from procompnav.core.types import Answer, Question
from procompnav.errors import BackendTimeout, ConfigError


def test_record_round_trips_through_json_with_nan_as_null():
    rec = EpisodeRecord(
        "e1",
        "s1",
        "procompnav",
        trajectory=[(0.0, 1.0, 0.5)],
        rounds=[{"core": (1, 2), "s": np.float32(0.5)}],
        timings={"total": 1.5},
        extra={"bad": float("inf")},
    )
    data = json.loads(json.dumps(rec.to_dict(), allow_nan=False))
    assert data["distance_to_goal"] is None and data["extra"]["bad"] is None
    assert data["rounds"][0]["core"] == [1, 2]
    back = EpisodeRecord.from_dict(data)
    assert math.isnan(back.distance_to_goal) and back.trajectory == [(0.0, 1.0, 0.5)]
    assert back.to_dict() == data


def test_record_from_dict_keeps_unknown_keys_in_extra():
    data = EpisodeRecord("e", "s", "aiuta").to_dict() | {"new_field": 3}
    assert EpisodeRecord.from_dict(data).extra["new_field"] == 3


class _User:
    def __init__(self, answers):
        self.answers = list(answers)

    def answer(self, q):
        a = self.answers.pop(0)
        if isinstance(a, Exception):
            raise a
        return a


def _q(kind="yes_no"):
    return Question(
        text="Is it red?", kind=kind, category="cabinet", attribute="red" if kind == "yes_no" else None
    )


def test_dialogue_counts_only_valid_answers_and_never_turns_errors_into_yes():
    events = []
    user = _User(
        [
            Answer("Yes", True, 1),
            Answer("", None, 0, error="server down"),
            BackendTimeout("no reply after 3 retries"),
            Answer("maybe", None, 3),  # a yes/no reply without a value
            Answer("It is red.", None, 4),
            Answer("", None, 0, error="cannot judge 'looks nice'", unanswerable=True),
        ]
    )
    d = Dialogue(user, Timer(), step=lambda: 7, progress=lambda e, p: events.append(e))
    answers = [d.answer(_q()) for _ in range(4)] + [d.answer(_q("open")), d.answer(_q())]
    assert d.nq == 2 and d.rl == 5
    assert [a.value for a in answers[:4]] == [True, None, None, None]
    assert [e["error"] is None for e in d.entries] == [True, False, False, False, True, False]
    assert [e["unanswerable"] for e in d.entries] == [False] * 5 + [True]
    assert "BackendTimeout" in d.entries[2]["error"]
    assert all(e["step"] == 7 for e in d.entries) and d.entries[3]["tokens"] == 0
    assert events.count("question") == 6 and events.count("answer") == 6


def test_timed_proxy_adds_time_under_its_component():
    timer = Timer()

    class M:
        value = 3

        def f(self, x):
            return x + 1

    t = Timed(M(), timer, "nli")
    assert t.value == 3 and "nli" not in timer.seconds  # attribute reads are not timed
    assert t.f(1) == 2 and set(timer.as_dict()) == {"nli"}


def test_bundle_set_scene_reaches_scene_aware_members_once():
    seen = []

    class Aware:
        def set_scene(self, scene):
            seen.append(scene)

    aware = Aware()
    bundle = Models(detector=aware, captioner=aware, proposer=object())
    timed(bundle, Timer()).set_scene("scene")
    assert seen == ["scene"]


def test_agent_config_defaults_cite_the_paper_and_validate():
    cfg = AgentConfig()
    assert (cfg.n_min, cfg.n_min_textnav, cfg.trigger_step, cfg.trigger_step_textnav) == (5, 3, 400, 600)
    assert cfg.aiuta_questions_per_object == 4
    with pytest.raises(ConfigError, match="agent.name"):
        AgentConfig(name="vlfm")
    with pytest.raises(ConfigError, match="agent.n_min"):
        AgentConfig(n_min=0)
    with pytest.raises(ConfigError, match="zero_candidate_policy"):
        AgentConfig(zero_candidate_policy="panic")

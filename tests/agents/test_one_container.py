"""One model container (backends.factory.Models) and one JSON serialiser (agents.record.jsonable)."""

import json
import math
from pathlib import Path

import numpy as np

from procompnav.agents import models as agent_models
from procompnav.agents.record import jsonable
from procompnav.agents.timing import Timed, Timer
from procompnav.backends.factory import Models
from procompnav.eval.records import dumps_record


def test_the_agents_container_is_the_factorys_and_timing_keeps_the_user_client():
    assert agent_models.ModelBundle is Models and agent_models.Models is Models
    client, nli = object(), object()
    models = Models(entailment=nli, user_client=client)
    timed = agent_models.timed(models, Timer())
    assert isinstance(timed.entailment, Timed) and timed.entailment.wrapped is nli
    assert timed.user_client is client  # the chat client is not a timed seam
    # members unwrap the timers, so a scene reaches each object once
    assert timed.members() == [nli, client] == models.members()


def test_records_are_written_through_the_one_serialiser():
    value = {
        "n": np.int64(3),
        "f": np.float32(0.5),
        "nan": math.nan,
        "arr": np.arange(3),
        "t": (1, 2),
        1: np.bool_(True),
        "p": Path("a/b"),
    }
    plain = jsonable(value)
    assert plain == {"n": 3, "f": 0.5, "nan": None, "arr": [0, 1, 2], "t": [1, 2], "1": True, "p": "a/b"}
    assert json.loads(dumps_record(value)) == plain

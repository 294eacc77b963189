"""The one validity rule of an answer (core.types.answer_problem) and everything that applies it."""

import io

import numpy as np
import pytest

from procompnav.agents.dialogue import Dialogue
from procompnav.agents.timing import Timer
from procompnav.core.rcj_driver import with_answer
from procompnav.core.types import NOT_YES_NO, Answer, Question, Round, answer_problem, checked_answer
from procompnav.eval.metrics import user_failed
from procompnav.users import HumanUser, OracleUser


@pytest.mark.parametrize(
    ("kind", "value", "error", "problem"),
    [
        ("yes_no", True, None, None),
        ("yes_no", False, None, None),
        ("yes_no", None, None, NOT_YES_NO),
        ("yes_no", True, "timeout", "timeout"),  # an error wins even with a value
        ("open", None, None, None),  # an open answer needs no value
        ("open", None, "server down", "server down"),
    ],
)
def test_answer_problem_table(kind, value, error, problem):
    assert answer_problem(kind, value, error) == problem


def test_checked_answer_marks_a_yes_no_answer_without_value_and_keeps_the_rest():
    bare = Answer(text="perhaps", tokens=1)
    checked = checked_answer("yes_no", bare)
    assert (checked.error, checked.value, checked.text) == (NOT_YES_NO, None, "perhaps")
    assert checked_answer("open", bare) is bare
    failed = Answer(text="", error="timeout", unanswerable=True)
    assert checked_answer("yes_no", failed) is failed


class _Says:
    """A user that returns one fixed answer (a yes/no answer without a value, here)."""

    def __init__(self, answer):
        self.reply = answer

    def answer(self, question):
        return self.reply


def test_dialogue_round_and_record_apply_the_same_rule():
    q = Question(text="red?", kind="yes_no", category="chair", attribute="red")
    dialogue = Dialogue(_Says(Answer(text="hmm", tokens=3)), Timer(), lambda: 7)
    answer = dialogue.answer(q)
    entry = dialogue.entries[0]
    assert answer.error == entry["error"] == NOT_YES_NO
    assert (dialogue.nq, dialogue.rl, entry["tokens"]) == (0, 0, 0)
    # the RCJ round of a bare answer (no Dialogue in between) gets the same reason
    rnd = with_answer(Round(pool=(1, 2), core=(1,), remainder=(2,)), Answer(text="hmm"))
    assert rnd.answer_error == NOT_YES_NO and rnd.answer_value is None
    # the record: a dialogue entry the rule rejects is a user failure
    assert user_failed({"dialogue": [{"kind": "yes_no", "value": None, "error": None}]})
    assert not user_failed({"dialogue": [{"kind": "open", "value": None, "error": None}]})
    assert not user_failed(
        {"dialogue": [{"kind": "yes_no", "value": None, "error": "x", "unanswerable": True}]}
    )


def test_every_user_returns_answers_under_the_rule():
    class Knows:
        def holds(self, attribute):
            return True

        def answer_open(self, question):
            return "It is red."

    yes_no = Question(text="red?", kind="yes_no", category="chair", attribute="red")
    oracle = OracleUser(Knows(), np.random.default_rng(0))
    assert answer_problem("yes_no", *(lambda a: (a.value, a.error))(oracle.answer(yes_no))) is None
    human = HumanUser(io.StringIO(""), io.StringIO())  # end of input: an error answer, never "yes"
    failed = human.answer(yes_no)
    assert answer_problem("yes_no", failed.value, failed.error) == failed.error is not None

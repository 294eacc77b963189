"""The one yes/no re-ask loop of the verifiers and the chat users (``llm.ask_yes_no``), on a fake client."""

from __future__ import annotations

import logging
import math

import pytest

from procompnav.backends.prompt_sets import RolePrompt
from procompnav.backends.remote.chat import ChatResult
from procompnav.backends.remote.llm import ask_yes_no
from procompnav.errors import BackendError


class _Client:
    """Stands in for a ChatClient: replies from a script, records each call's keyword arguments."""

    def __init__(self, *replies: ChatResult | Exception) -> None:
        self.replies = list(replies)
        self.calls: list[dict] = []

    def complete(self, prompt, images=(), **kwargs) -> ChatResult:
        self.calls.append({"prompt": prompt, "images": tuple(images), **kwargs})
        reply = self.replies.pop(0)
        if isinstance(reply, Exception):
            raise reply
        return reply


ROLE = RolePrompt(system="Answer yes or no.", shots=(("Is it red?", "Yes"),))


def _ask(client: _Client, retries: int = 2):
    return ask_yes_no(
        client, ROLE, "Is it a chair?", ("img",), parse_retries=retries, max_tokens=8, top_logprobs=20,
        what="the test's check",
    )  # fmt: skip


def test_a_first_reply_that_decides_is_returned_with_its_parse():
    client = _Client(ChatResult("Yes, it is.", completion_tokens=3))
    result, parsed = _ask(client)
    assert (result.text, parsed.value, parsed.source) == ("Yes, it is.", True, "text")
    (call,) = client.calls
    assert call == {
        "prompt": "Is it a chair?", "images": ("img",), "system": "Answer yes or no.", "max_tokens": 8,
        "top_logprobs": 20, "shots": (("Is it red?", "Yes"),), "reask": 0,
    }  # fmt: skip


def test_logprobs_decide_before_the_text():
    client = _Client(ChatResult("Yes", top_logprobs=(("No", math.log(0.7)), ("Yes", math.log(0.3)))))
    _, parsed = _ask(client)
    assert parsed.value is False and parsed.p_yes == pytest.approx(0.3)


def test_undecidable_replies_are_re_asked_sampled_until_one_decides(caplog):
    client = _Client(ChatResult("Maybe."), ChatResult("Hard to say"), ChatResult("No."))
    with caplog.at_level(logging.INFO, logger="procompnav.backends.remote.llm"):
        result, parsed = _ask(client)
    assert (result.text, parsed.value) == ("No.", False)
    assert [c["reask"] for c in client.calls] == [0, 1, 2]  # k > 0: sampled, seed + k (ChatClient)
    assert caplog.text.count("undecidable reply to the test's check") == 2


def test_it_gives_up_after_the_retries_with_no_value_never_a_yes():
    client = _Client(
        ChatResult("Maybe."), ChatResult("Perhaps"), ChatResult("I cannot tell"), ChatResult("Yes")
    )
    result, parsed = _ask(client)
    assert parsed.value is None and parsed.p_yes is None
    assert result.text == "I cannot tell"  # the last reply, for the caller's error
    assert len(client.calls) == 3 and len(client.replies) == 1  # the 4th reply was never asked for


def test_no_retries_asks_once_and_a_negative_count_is_refused():
    client = _Client(ChatResult("Maybe."))
    assert _ask(client, retries=0)[1].value is None and len(client.calls) == 1
    with pytest.raises(ValueError, match="parse_retries must be 0 or more"):
        _ask(_Client(), retries=-1)


def test_a_failed_call_is_raised_not_answered():
    with pytest.raises(BackendError, match="down"):
        _ask(_Client(ChatResult("Maybe."), BackendError("down")))

"""The LLM/VLM back-ends (proposer, captioner, verifier, reasoner, user) over a scripted server."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("httpx")

from procompnav.backends import prompts  # noqa: E402
from procompnav.backends.remote import (  # noqa: E402
    LLMAttributeProposer,
    LLMMatchingReasoner,
    LLMTextGoalVerifier,
    ProposerOptions,
    VLMCaptioner,
)
from procompnav.core.protocols import AttributeProposer, TextGoalVerifier, User  # noqa: E402
from procompnav.core.types import Question  # noqa: E402
from procompnav.errors import MalformedResponse  # noqa: E402
from procompnav.users.vlm import TextUser, VLMUser  # noqa: E402

TARGET = np.full((32, 32, 3), 200, np.uint8)


def yes_no(attribute: str = "red handles") -> Question:
    return Question(text=f"Does it have {attribute}?", kind="yes_no", category="cabinet", attribute=attribute)


def user_text(body: dict) -> str:
    return body["messages"][-1]["content"][-1]["text"]


def test_paper_prompts_are_verbatim_fragments():
    assert prompts.SHARED_PROPERTY_EXTRACTION.startswith("You are given a list of [{category}] descriptions.")
    assert "Each property must be no more than 10 words." in prompts.SHARED_PROPERTY_EXTRACTION
    assert "(use only: ['next to', 'on top of', 'under'])" in prompts.MULTI_VIEW_OBJECT_DESCRIPTION
    assert prompts.TEXT_GOAL_MATCHING.endswith(
        "Answer strictly with 'yes' or 'no'. Do not say anything else."
    )


def test_proposer_prompt_paper_default_and_reference_options(make_client, completion):
    client, script, _ = make_client(
        completion("1. brown wood\n2. Brown wood\nred"), completion("x"), *[completion("")] * 3
    )
    proposer = LLMAttributeProposer(client)
    assert isinstance(proposer, AttributeProposer)
    assert proposer.propose(["a brown cabinet", "a brown  tall cabinet"], "cabinet", ["red"]) == [
        "brown wood"
    ]
    sent = script.bodies[0]["messages"][-1]["content"]
    assert sent == prompts.SHARED_PROPERTY_EXTRACTION.format(
        category="cabinet", descriptions="1. a brown cabinet\n2. a brown tall cabinet"
    )
    with_opts = LLMAttributeProposer(client, ProposerOptions(do_not_use_line=True, at_most_line=True))
    with_opts.propose(["one cabinet"], "cabinet", ["red", "tall"])
    sent = script.bodies[1]["messages"][-1]["content"]
    assert "distinctive properties of this [cabinet]" in sent
    assert sent.endswith("DO NOT USE the following properties: [red, tall]")
    assert proposer.propose(["a", "b"], "cabinet", []) == []  # empty replies -> empty list, no default
    # the paper's prompt alone, then two sampled re-asks of the reply with no usable line
    assert [len(b["messages"]) for b in script.bodies] == [1, 1, 1, 1, 1]
    assert [(b["temperature"], b["seed"]) for b in script.bodies[2:]] == [(0.0, 42), (0.7, 43), (0.7, 44)]


def test_the_small_prompt_set_sends_a_system_line_and_worked_examples(make_client, completion):
    from procompnav.backends.prompt_sets import prompt_set

    client, script, _ = make_client(completion("brown color"), prompts="small")
    assert LLMAttributeProposer(client).propose(["a brown cabinet"], "cabinet", []) == ["brown color"]
    (body,) = script.bodies
    roles = [m["role"] for m in body["messages"]]
    small = prompt_set("small").proposer
    assert roles == ["system"] + ["user", "assistant"] * len(small.shots) + ["user"]
    assert body["messages"][0]["content"] == small.system
    assert body["messages"][1]["content"] == small.shots[0][0]
    assert body["messages"][-1]["content"].startswith("You are given the description of one [cabinet]")


def test_textnav_goal_attributes_fall_back_to_the_goal_text(make_client, completion):
    client, _, _ = make_client(
        completion("- white ceramic\n- next to a mirror"), *[completion("Format:")] * 3
    )
    proposer = LLMAttributeProposer(client)
    assert proposer.goal_attributes("A white sink. Next to a mirror.", "sink") == [
        "white ceramic",
        "next to a mirror",
    ]
    assert proposer.goal_attributes("A white  sink.", "sink") == ["A white sink."]


def test_captioner_sends_collage_as_png_with_the_paper_prompt(make_client, completion):
    client, script, _ = make_client(completion("A brown cabinet next to a lamp."), completion("  "))
    cap = VLMCaptioner(client)
    assert cap.describe(TARGET, [], "cabinet") == "A brown cabinet next to a lamp."
    parts = script.bodies[0]["messages"][-1]["content"]
    assert parts[0]["image_url"]["url"].startswith("data:image/png")
    assert parts[1]["text"] == prompts.MULTI_VIEW_OBJECT_DESCRIPTION.format(category="cabinet")
    with pytest.raises(MalformedResponse):
        cap.describe(TARGET, [], "cabinet")


def test_verifier_uses_logprobs_then_text_then_raises(make_client, completion):
    client, script, _ = make_client(
        completion("No", top=[("No", 0.3), ("Yes", 0.6)]),
        completion("Yes, same object."),
        completion("Maybe"),
        completion("Unclear"),
    )
    verifier = LLMTextGoalVerifier(client, parse_retries=1)
    assert isinstance(verifier, TextGoalVerifier)
    assert verifier.verify("a white sink", "a white basin", "sink") is True
    assert verifier.last_p_yes == pytest.approx(2 / 3)
    assert script.bodies[0]["top_logprobs"] == 20
    assert "Description A (reference): a white sink" in script.bodies[0]["messages"][-1]["content"]
    assert verifier.verify("a", "b", "sink") is True
    with pytest.raises(MalformedResponse):
        verifier.verify("a", "b", "sink")


def test_reasoner_shares_one_call_for_score_and_question(make_client, completion):
    client, script, _ = make_client(
        completion("SCORE: 6\nQUESTION: What colour is it?"),
        completion("SCORE: 4\nQUESTION: Is it tall?"),
        completion("The cabinet is brown and tall."),
        completion("QUESTION: Where is it?"),
    )
    reasoner = LLMMatchingReasoner(client)
    assert reasoner.score("d", "it is brown", "cabinet") == 6.0
    assert reasoner.question("d", "it is brown", "cabinet") == "What colour is it?"
    assert len(script.requests) == 1
    assert reasoner.score("d", "", "cabinet") == -1.0  # no facts -> -1 by definition
    assert "(nothing yet)" in script.bodies[1]["messages"][-1]["content"]
    assert (
        reasoner.update_facts("it is brown", "Is it tall?", "Yes", "cabinet")
        == "The cabinet is brown and tall."
    )
    assert reasoner.open_question("d", "", "cabinet") == "Where is it?"


def test_reasoner_unparseable_reply_raises(make_client, completion):
    client, script, _ = make_client(completion("I think so"), completion("still nothing"))
    with pytest.raises(MalformedResponse):
        LLMMatchingReasoner(client, parse_retries=1).score("d", "facts", "cabinet")
    assert len(script.requests) == 2


@pytest.mark.parametrize(
    ("reply", "value"),
    [
        ({"text": "Yes, it does.", "top": None}, True),
        ({"text": "no.", "top": None}, False),
        ({"text": "Yes", "top": [("Yes", 0.3), ("No", 0.6)]}, False),
    ],
)
def test_user_answers_yes_no_with_rl_from_usage(make_client, completion, reply, value):
    client, script, _ = make_client(completion(reply["text"], top=reply["top"], completion_tokens=3))
    user = VLMUser(client, TARGET)
    assert isinstance(user, User)
    answer = user.answer(yes_no())
    assert answer.value is value and answer.tokens == 3 and answer.error is None
    body = script.bodies[0]
    assert user_text(body) == prompts.USER_YES_NO_QUESTION.format(category="cabinet", attribute="red handles")
    assert body["messages"][-1]["content"][0]["image_url"]["url"].startswith("data:image/jpeg")
    assert body["top_logprobs"] == 3


def test_user_retries_unparseable_then_reports_error_never_yes(make_client, completion):
    client, script, _ = make_client(*[completion("I am not sure", completion_tokens=5)] * 4)
    answer = VLMUser(client, TARGET).answer(yes_no())
    assert answer.value is None and answer.error and answer.tokens == 0
    assert len(script.requests) == 4  # 1 + 3 retries (authors' code §1.20)


def test_reasks_are_sampled_so_a_deterministic_server_does_not_repeat_itself(make_client, completion):
    """A greedy re-ask of the same request repeated the same reply (issue 31): re-asks sample."""
    client, script, _ = make_client(*[completion("I am not sure")] * 4, prompts="small")
    user = TextUser(client, "The cabinet is red and wooden.")
    answer = user.answer(yes_no())
    assert answer.value is None and answer.error and "4 tries" in answer.error  # never a yes
    sent = [(b["temperature"], b["seed"]) for b in script.bodies]
    assert sent == [(0.0, 42), (0.7, 43), (0.7, 44), (0.7, 45)]
    assert client.stats.reasks == 3 and client.stats.as_dict()["reasks"] == 3
    body = script.bodies[0]  # the small set: system line, two worked examples, then the question
    assert [m["role"] for m in body["messages"]] == [
        "system",
        "user",
        "assistant",
        "user",
        "assistant",
        "user",
    ]
    assert {body["messages"][2]["content"], body["messages"][4]["content"]} == {"yes", "no"}
    last = body["messages"][-1]["content"]
    assert last.startswith("This is a description of the [cabinet]") and "PROPERTY: [red handles]" in last


def test_verifier_with_the_small_set_raises_after_sampled_reasks_never_guesses(make_client, completion):
    client, script, _ = make_client(*[completion("The cabinet", top=[("The", 0.9)])] * 3, prompts="small")
    with pytest.raises(MalformedResponse, match="after 3 tries"):
        LLMTextGoalVerifier(client).verify("a red cabinet", "a red cabinet", "cabinet")
    assert [b["temperature"] for b in script.bodies] == [0.0, 0.7, 0.7]
    assert script.bodies[0]["messages"][0]["role"] == "system"


def test_user_recovers_after_one_unparseable_reply(make_client, completion):
    client, _, _ = make_client(completion("Hmm", completion_tokens=9), completion("No", completion_tokens=1))
    answer = VLMUser(client, TARGET).answer(yes_no())
    assert answer.value is False and answer.tokens == 1  # failed attempt adds nothing to RL


def test_user_server_failure_becomes_error_answer(make_client):
    client, _, _ = make_client(500, 500, max_retries=1)
    answer = VLMUser(client, TARGET).answer(yes_no())
    assert answer.value is None and "BackendError" in answer.error


def test_user_open_answer_and_word_count_without_usage(make_client, completion):
    client, script, _ = make_client(completion("It is dark brown.", completion_tokens=None))
    answer = VLMUser(client, TARGET).answer(
        Question(text="What colour is it?", kind="open", category="cabinet")
    )
    assert answer.text == "It is dark brown." and answer.value is None and answer.tokens == 4
    assert "Question: What colour is it?" in user_text(script.bodies[0])


def test_user_renders_target_lazily_once(make_client, completion):
    calls = []

    class Renderer:
        def render_target_image(self, episode, width=512, height=512):
            calls.append((episode, width, height))
            return np.zeros((height, width, 3), np.uint8)

    client, _, _ = make_client(completion("yes"), completion("no"))
    user = VLMUser.for_episode(client, Renderer(), "ep-1", size=64)
    assert calls == []
    user.answer(yes_no())
    user.answer(yes_no("tall"))
    assert calls == [("ep-1", 64, 64)]


def test_category_verifier_asks_about_the_collage_and_decides_by_logprobs_or_text(make_client, completion):
    from procompnav.backends.protocols import CategoryVerifier
    from procompnav.backends.remote import VLMCategoryVerifier

    client, script, _ = make_client(
        completion("yes", top=[("yes", 0.7), ("no", 0.3)]),
        completion("No, it is a table."),
        completion("It might be."),
        completion("Unclear"),
    )
    verifier = VLMCategoryVerifier(client, parse_retries=1)
    assert isinstance(verifier, CategoryVerifier)
    views = [object(), object()]
    assert verifier.is_category(TARGET, views, "cabinet") is True  # type: ignore[arg-type]
    assert verifier.last_p_yes == pytest.approx(0.7)
    body = script.bodies[0]
    assert body["top_logprobs"] == 20 and body["logprobs"] is True
    content = body["messages"][-1]["content"]
    texts = [part["text"] for part in content if part["type"] == "text"]
    assert any("Is the outlined object a [cabinet]?" in t and "2 view(s)" in t for t in texts)
    assert any(
        part["type"] == "image_url" and part["image_url"]["url"].startswith("data:image/png")
        for part in content
    )
    assert verifier.is_category(TARGET, views, "cabinet") is False  # type: ignore[arg-type]
    with pytest.raises(MalformedResponse, match="category check"):
        verifier.is_category(TARGET, views, "cabinet")  # type: ignore[arg-type]


def test_text_user_puts_the_description_where_the_image_was(make_client, completion):
    from procompnav.users.vlm import TextUser

    client, script, _ = make_client(
        completion("Yes.", top=[("Yes", 0.7), ("No", 0.3)], completion_tokens=2), completion("It is red.")
    )
    calls = []

    def describe() -> str:
        calls.append(1)
        return "A red  wooden cabinet next to a lamp."

    user = TextUser(client, describe)
    assert isinstance(user, User) and calls == []  # read at the first question, not before
    answer = user.answer(yes_no())
    assert (answer.value, answer.tokens, answer.error) == (True, 2, None)
    sent = script.bodies[0]["messages"][-1]["content"]
    assert isinstance(sent, str)  # text only: no image part
    assert sent == prompts.USER_TARGET_DESCRIPTION.format(
        category="cabinet", description="A red wooden cabinet next to a lamp."
    ) + prompts.USER_YES_NO_QUESTION.format(category="cabinet", attribute="red handles")
    assert script.bodies[0]["logprobs"] is True and script.bodies[0]["top_logprobs"] == 3
    open_answer = user.answer(Question(text="What colour is it?", kind="open", category="cabinet"))
    assert open_answer.text == "It is red." and open_answer.value is None
    assert "Question: What colour is it?" in script.bodies[1]["messages"][-1]["content"]
    assert calls == [1]


def test_text_user_rambling_is_an_error_never_a_yes(make_client, completion):
    from procompnav.users.vlm import TextUser

    rambling = completion("The cabinet in the description is quite nice", completion_tokens=9)
    client, script, _ = make_client(rambling, rambling, rambling, rambling)
    answer = TextUser(client, "a red cabinet").answer(yes_no())
    assert answer.value is None and answer.tokens == 0 and "no yes/no" in (answer.error or "")
    assert len(script.requests) == 4  # the first try and parse_retries=3 re-asks


def test_the_config_names_exactly_the_prompt_sets_there_are():
    # the config section (a low layer) spells the names; backends/prompt_sets.py holds the sets
    from procompnav.backends.prompt_sets import PROMPT_SETS
    from procompnav.backends.remote.config import PROMPT_SET_NAMES

    assert PROMPT_SET_NAMES == tuple(PROMPT_SETS)

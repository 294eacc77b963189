"""The oracle, human and VLM users, the RL tokenizer and the user config."""

import io
import types

import numpy as np
import pytest

from procompnav.core.types import Candidate, Question
from procompnav.errors import ConfigError
from procompnav.users import HumanUser, OracleUser, UserConfig, count_tokens, make_user
from procompnav.users.human import parse_yes_no


class _Knowledge:
    """What is true about a toy target: it is red and has a lamp on top."""

    def holds(self, attribute: str) -> bool:
        return attribute in {"red", "a lamp on top"}

    def answer_open(self, question: str) -> str:
        return "It is red and wooden."


def _yn(attribute: str | None) -> Question:
    return Question(text=f"Is it {attribute}?", kind="yes_no", category="cabinet", attribute=attribute)


def test_tokenizer_is_the_documented_word_piece_count():
    assert count_tokens("Yes") == 1
    assert count_tokens("No.") == 2
    assert count_tokens("It is red and wooden.") == 6
    assert count_tokens("") == 0


def test_oracle_answers_from_knowledge():
    user = OracleUser(_Knowledge(), np.random.default_rng(0))
    yes, no = user.answer(_yn("red")), user.answer(_yn("blue"))
    assert (yes.text, yes.value, yes.tokens, yes.error) == ("Yes", True, 1, None)
    assert (no.text, no.value, no.tokens) == ("No", False, 1)
    open_answer = user.answer(Question(text="What colour is it?", kind="open", category="cabinet"))
    assert open_answer.value is None and open_answer.text == "It is red and wooden."
    assert open_answer.tokens == 6


def test_oracle_yes_no_without_attribute_is_an_error_not_a_yes():
    answer = OracleUser(_Knowledge(), np.random.default_rng(0)).answer(_yn(None))
    assert answer.value is None and answer.error


def test_oracle_error_rate_flips_answers_reproducibly():
    def answers(seed: int, rate: float) -> list[bool]:
        user = OracleUser(_Knowledge(), np.random.default_rng(seed), error_rate=rate)
        return [user.answer(_yn("red")).value for _ in range(200)]

    assert all(answers(0, 0.0))
    assert not any(answers(0, 1.0))
    noisy = answers(1, 0.3)
    assert noisy == answers(1, 0.3)
    assert 30 < noisy.count(False) < 90


def test_oracle_rejects_bad_error_rate():
    with pytest.raises(ConfigError, match="user.error_rate"):
        OracleUser(_Knowledge(), np.random.default_rng(0), error_rate=1.5)


@pytest.mark.parametrize(
    ("text", "value"),
    [("y", True), ("YES", True), (" yes. ", True), ("n", False), ("No!", False), ("nope", None)],
)
def test_parse_yes_no(text, value):
    assert parse_yes_no(text) is value


def test_human_reasks_on_garbage_then_accepts():
    out = io.StringIO()
    user = HumanUser(io.StringIO("maybe\n\nY\n"), out)
    answer = user.answer(_yn("red"))
    assert (answer.value, answer.text, answer.tokens, answer.error) == (True, "Y", 1, None)
    assert out.getvalue().count("Please answer 'yes' or 'no'.") == 2
    assert "Does the cabinet you mean have this property: red?" in out.getvalue()


def test_human_end_of_input_is_an_error():
    answer = HumanUser(io.StringIO("what?\n"), io.StringIO()).answer(_yn("red"))
    assert answer.value is None and "input ended" in answer.error


def test_human_gives_up_after_max_reasks():
    answer = HumanUser(io.StringIO("a\nb\nc\n"), io.StringIO(), max_reasks=1).answer(_yn("red"))
    assert answer.value is None and "2 tries" in answer.error


def test_human_open_answer_and_collage_paths():
    out = io.StringIO()
    user = HumanUser(io.StringIO("\nIt has a lamp on top.\n"), out)
    user.show_candidates([Candidate(1, "d", collage_path="/tmp/c1.png"), Candidate(2, "d")])
    answer = user.answer(Question(text="What is on it?", kind="open", category="cabinet"))
    assert answer.text == "It has a lamp on top." and answer.tokens == 7
    assert "candidate 1: /tmp/c1.png" in out.getvalue() and "candidate 2" not in out.getvalue()


def test_user_config_validates():
    assert UserConfig().kind == "oracle"
    with pytest.raises(ConfigError, match="user.kind"):
        UserConfig(kind="robot")
    with pytest.raises(ConfigError, match="user.error_rate"):
        UserConfig(error_rate=2.0)


def test_make_user_needs_what_the_kind_needs():
    from procompnav.sim.types import Episode, Goal

    ep = Episode("e", "s", "cabinet", Goal(1, (0, 0, 0), ((0, 0),)), (0, 0), 0.0)
    with pytest.raises(ConfigError, match="scene graph"):
        make_user(UserConfig(), ep, object())
    with pytest.raises(ConfigError, match="chat client"):
        make_user(UserConfig(kind="vlm"), ep, object())
    assert isinstance(make_user(UserConfig(kind="human"), ep, object()), HumanUser)


def test_make_user_vlm_renders_the_target_lazily_and_counts_server_tokens():
    from procompnav.backends.remote.chat import ChatResult
    from procompnav.sim.types import Episode, Goal

    class Client:
        config = types.SimpleNamespace(jpeg_quality=90)

        def __init__(self):
            self.prompts = []

        def complete(self, prompt, images=(), **kwargs):
            self.prompts.append(prompt)
            return ChatResult(text="Yes", completion_tokens=2, usage_reported=True)

    class Sim:
        def __init__(self):
            self.calls = []

        def render_target_image(self, episode, width=512, height=512):
            self.calls.append((episode.episode_id, width, height))
            return np.zeros((height, width, 3), np.uint8)

    ep = Episode("e7", "s", "cabinet", Goal(1, (0, 0, 0), ((0, 0),)), (0, 0), 0.0)
    sim, client = Sim(), Client()
    user = make_user(
        UserConfig(kind="vlm", target_image_width=48, target_image_height=32), ep, sim, client=client
    )
    assert sim.calls == []  # nothing rendered before the first question
    answer = user.answer(_yn("red"))
    assert (answer.value, answer.tokens, answer.error) == (True, 2, None)
    assert sim.calls == [("e7", 48, 32)] and "PROPERTY: [red]" in client.prompts[0]


class _Picky(_Knowledge):
    """Knowledge that reads only colour words."""

    def understands(self, attribute: str) -> bool:
        return attribute in {"red", "blue"}


def test_oracle_answers_an_unreadable_attribute_with_an_error_never_a_no():
    user = OracleUser(_Picky(), np.random.default_rng(0), error_rate=1.0)
    bad = user.answer(_yn("looks nice"))
    assert bad.value is None and bad.tokens == 0 and "'looks nice'" in bad.error
    assert bad.unanswerable  # the question failed, not the user: RCJ asks another attribute
    assert user.flipped == 0  # nothing was answered, so nothing was flipped
    assert user.answer(_yn("blue")).value is True  # readable: answered (and flipped, error_rate=1)


def test_human_piped_answers_are_echoed_and_the_end_of_input_is_said_once():
    out = io.StringIO()
    user = HumanUser(io.StringIO("maybe\nyes\n"), out)
    assert user.answer(_yn("red")).value is True
    lines = out.getvalue().splitlines()
    # each prompt line ends with the reply that was read, as on a terminal
    assert lines[1:] == ["You (yes/no): maybe", "Please answer 'yes' or 'no'.", "You (yes/no): yes"]
    first = user.answer(_yn("blue"))
    second = user.answer(_yn("green"))
    assert first.value is None and second.value is None and "input ended" in second.error
    text = out.getvalue()
    assert text.count("(end of input: this question and any later one go unanswered)") == 1
    assert text.count("(no input left)") == 1


def test_human_at_a_terminal_is_not_echoed():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    out = io.StringIO()
    assert HumanUser(Tty("no\n"), out).answer(_yn("red")).value is False
    assert out.getvalue().splitlines()[-1] == "You (yes/no): "


# what a model wrote (an LLM proposer's attribute, a reasoner's question): it retitles the window,
# clears the screen, starts a C1 control sequence (CSI) and rings the bell
HOSTILE = "a red\x1b]0;pwned\x07\x1b[2J stripe\x9b31m"


@pytest.mark.parametrize(
    "question",
    [
        _yn(HOSTILE),  # the attribute, shown in the short question
        Question(text=f"Is it {HOSTILE}?", kind="yes_no", category="cabinet"),  # a free-form one
        Question(text=f"What is {HOSTILE}?", kind="open", category="cabinet"),
    ],
    ids=["attribute", "yes-no-text", "open"],
)
def test_human_sees_a_model_written_question_escaped(question):
    out = io.StringIO()
    HumanUser(io.StringIO("yes\n"), out).answer(question)
    shown = out.getvalue()
    assert not any(c in shown for c in "\x1b\x07\x9b"), repr(shown)
    assert r"a red\x1b]0;pwned\x07\x1b[2J stripe\x9b31m" in shown  # the visible text is kept


class _TextClient:
    """Stands in for a ChatClient: records prompts, answers "No" with 1 reported token."""

    config = types.SimpleNamespace(jpeg_quality=90)

    def __init__(self):
        self.prompts = []

    def complete(self, prompt, images=(), **kwargs):
        from procompnav.backends.remote.chat import ChatResult

        self.prompts.append((prompt, tuple(images)))
        return ChatResult(text="No", completion_tokens=1, usage_reported=True)


def test_make_user_llm_reads_the_episode_instruction_without_a_scene_graph():
    from procompnav.sim.types import Episode, Goal
    from procompnav.users.vlm import TextUser

    goal = Goal(1, (0, 0, 0), ((0, 0),))
    ep = Episode("e", "s", "cabinet", goal, (0, 0), 0.0, instruction="A blue cabinet under a TV.")
    with pytest.raises(ConfigError, match="chat client"):
        make_user(UserConfig(kind="llm"), ep, object())
    client = _TextClient()
    user = make_user(UserConfig(kind="llm"), ep, object(), client=client)
    assert isinstance(user, TextUser)
    answer = user.answer(_yn("red"))
    assert (answer.value, answer.tokens, answer.error) == (False, 1, None)
    prompt, images = client.prompts[0]
    assert "A blue cabinet under a TV." in prompt and "PROPERTY: [red]" in prompt and images == ()
    bare = Episode("e", "s", "cabinet", goal, (0, 0), 0.0)
    with pytest.raises(ConfigError, match="description"):
        make_user(UserConfig(kind="llm"), bare, object(), client=client)

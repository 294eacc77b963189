"""Prompt sets: what the text roles send around each prompt (a system line, worked examples).

``paper`` sends each role's prompt alone (the paper's App. H prompts and our wording of the
others, :mod:`procompnav.backends.prompts`): the default, for served large models. ``small`` sends
the same prompt after a one-line system message and worked examples (earlier user/assistant turns
in the same template), so that a small instruction-tuned model on a CPU (SmolLM2-135M-Instruct)
answers in the format the parsers read. The examples are our own, about made-up objects; they
are fixed, not tuned on any episode. Chosen per endpoint: ``models.remote.llm.prompts=small``.

Example:
    >>> s = prompt_set("small").verifier
    >>> s.system.endswith("yes or no.") and len(s.shots) == 2
    True
    >>> prompt_set("paper").verifier.shots
    ()
"""

from __future__ import annotations

from dataclasses import dataclass

from procompnav.backends import prompts
from procompnav.backends.remote.config import PROMPT_SET_NAMES
from procompnav.errors import ConfigError

__all__ = ["PROMPT_SETS", "PROMPT_SET_NAMES", "PromptSet", "RolePrompt", "prompt_set"]


@dataclass(frozen=True)
class RolePrompt:
    """What one role sends around its prompt.

    Attributes:
        system: the system message, or ``None`` for none.
        shots: worked examples as (user, assistant) turns, sent before the prompt.
    """

    system: str | None = None
    shots: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class PromptSet:
    """A system line and worked examples per text role (all empty: the prompts alone)."""

    name: str
    proposer: RolePrompt = RolePrompt()  # shared / distinctive property extraction
    goal_attributes: RolePrompt = RolePrompt()  # TextNav goal properties
    verifier: RolePrompt = RolePrompt()  # TextNav text-goal matching (yes/no)
    score_and_question: RolePrompt = RolePrompt()  # AIUTA reasoner
    open_question: RolePrompt = RolePrompt()  # pooled matching, pass 1
    fact_update: RolePrompt = RolePrompt()
    user_yes_no: RolePrompt = RolePrompt()  # text user
    user_open: RolePrompt = RolePrompt()


_LIST = "Reply with the properties only, one short property per line, no numbering and no explanations."
_YES_NO = "Answer with one word: yes or no."

_SHARED_EXAMPLE = prompts.shared_property_prompt(
    [
        "A brown wooden chair with a square seat. A green plant is next to it.",
        "A brown wooden chair with a square seat. A white lamp is next to it.",
    ],
    "chair",
)
_DISTINCTIVE_EXAMPLE = prompts.shared_property_prompt(
    ["A small black metal lamp with a round base. A red book is under it."], "lamp"
)
_GOAL_EXAMPLE = prompts.TEXT_GOAL_PROPERTY_EXTRACTION.format(
    category="lamp",
    goal="The lamp I like is small, black and made of metal; a red book lies under it, and it makes "
    "the study feel cosy.",
)
_VERIFY = prompts.TEXT_GOAL_MATCHING.format
_REFERENCE = "A tall white wooden bookshelf with a blue sofa next to it."
_USER_CONTEXT = prompts.USER_TARGET_DESCRIPTION.format(
    category="mug", description="The mug is red and round. A silver spoon is next to it."
)
_USER_ASK = prompts.USER_YES_NO_QUESTION.format

SMALL = PromptSet(
    name="small",
    proposer=RolePrompt(
        system=f"You list properties of objects from their descriptions. {_LIST}",
        shots=(
            (_SHARED_EXAMPLE, "brown color\nmade of wood\nsquare seat"),
            (_DISTINCTIVE_EXAMPLE, "black color\nmade of metal\nsmall size\na red book under it"),
        ),
    ),
    goal_attributes=RolePrompt(
        system=f"You list the visible properties of an object someone describes. {_LIST}",
        shots=((_GOAL_EXAMPLE, "small size\nblack color\nmade of metal\na red book under it"),),
    ),
    verifier=RolePrompt(
        system=f"You decide whether two descriptions are of the same object. {_YES_NO}",
        shots=(
            (
                _VERIFY(
                    category="bookshelf",
                    reference_description=_REFERENCE,
                    candidate_description="A black metal bookshelf. A green plant is next to it.",
                ),
                "no",
            ),
            (
                _VERIFY(
                    category="bookshelf",
                    reference_description=_REFERENCE,
                    candidate_description="A white wooden bookshelf, tall and narrow. A blue sofa is next to it.",
                ),
                "yes",
            ),
        ),
    ),
    score_and_question=RolePrompt(
        system="You help a robot find the object a person wants. Reply in exactly the two lines asked for.",
        shots=(
            (
                prompts.MATCHING_SCORE_AND_QUESTION.format(
                    category="sofa",
                    facts=prompts.NO_FACTS,
                    description="A large gray sofa. A lamp is next to it.",
                ),
                "SCORE: -1\nQUESTION: What color is your sofa?",
            ),
            (
                prompts.MATCHING_SCORE_AND_QUESTION.format(
                    category="table",
                    facts="The table is white.",
                    description="A white wooden table. A vase is on top of it.",
                ),
                "SCORE: 7\nQUESTION: Is there a vase on top of your table?",
            ),
        ),
    ),
    open_question=RolePrompt(
        system="You help a robot find the object a person wants. Reply in exactly the one line asked for.",
        shots=(
            (
                prompts.OPEN_QUESTION.format(
                    category="table",
                    facts="The table is white.",
                    description="A white wooden table. A vase is on top of it.",
                ),
                "QUESTION: What is on top of your table?",
            ),
        ),
    ),
    # no worked example: SmolLM2 copied the example's summary ("The sofa is large and gray.") into
    # every summary of a first AIUTA run, which then held another object's facts
    fact_update=RolePrompt(
        system="You keep a short summary of what a person said. Reply with the summary only.",
    ),
    user_yes_no=RolePrompt(
        system=f"You know the object described to you and answer questions about it. {_YES_NO}",
        shots=(
            (_USER_CONTEXT + _USER_ASK(category="mug", attribute="blue color"), "no"),
            (_USER_CONTEXT + _USER_ASK(category="mug", attribute="a spoon next to it"), "yes"),
        ),
    ),
    user_open=RolePrompt(
        system="You know the object described to you and answer questions about it in one short sentence.",
        shots=(
            (
                _USER_CONTEXT
                + prompts.USER_OPEN_ANSWER_FROM_TEXT.format(category="mug", question="What is next to it?"),
                "A silver spoon is next to it.",
            ),
        ),
    ),
)

#: the prompt sets by name (``models.remote.<endpoint>.prompts``)
PROMPT_SETS: dict[str, PromptSet] = {"paper": PromptSet(name="paper"), "small": SMALL}


def prompt_set(name: str) -> PromptSet:
    """The prompt set called ``name``.

    Raises:
        ConfigError: no such set.
    """
    try:
        return PROMPT_SETS[name]
    except KeyError:
        raise ConfigError(f"prompts={name!r} is not a prompt set; use one of {list(PROMPT_SETS)}") from None

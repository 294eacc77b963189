"""Text and vision back-ends on the chat client: attribute proposer, captioner, verifier, reasoner."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from procompnav.backends import prompts
from procompnav.backends.prompt_sets import PromptSet, RolePrompt, prompt_set
from procompnav.backends.remote.chat import ChatClient, ChatResult, Image
from procompnav.backends.remote.config import ProposerOptions
from procompnav.backends.remote.parsing import (
    YesNo,
    parse_attribute_lines,
    parse_labelled,
    parse_score,
    parse_yes_no,
    strip_reasoning,
)
from procompnav.errors import MalformedResponse

if TYPE_CHECKING:
    from procompnav.backends.protocols import View

__all__ = [
    "LLMAttributeProposer",
    "LLMMatchingReasoner",
    "LLMTextGoalVerifier",
    "ProposerOptions",
    "VLMCaptioner",
    "VLMCategoryVerifier",
]

logger = logging.getLogger(__name__)


def client_prompts(client: ChatClient) -> PromptSet:
    """The prompt set of ``client``'s endpoint (``config.prompts``; ``paper`` for a client without one)."""
    return prompt_set(getattr(getattr(client, "config", None), "prompts", "paper"))


def ask(
    client: ChatClient,
    role: RolePrompt,
    prompt: str,
    images: Sequence[Image] = (),
    *,
    reask: int = 0,
    max_tokens: int | None = None,
    top_logprobs: int | None = None,
) -> ChatResult:
    """``client.complete(prompt)`` with ``role``'s system line and worked examples (if any).

    With neither (the ``paper`` set), the request is the prompt alone, as the paper sends it.
    ``reask`` is the re-ask count after unparseable replies (sampled, see :class:`ChatClient`).
    """
    return client.complete(
        prompt,
        images,
        system=role.system,
        max_tokens=max_tokens,
        top_logprobs=top_logprobs,
        shots=role.shots,
        reask=reask,
    )


def ask_yes_no(
    client: ChatClient,
    role: RolePrompt,
    prompt: str,
    images: Sequence[Image] = (),
    *,
    parse_retries: int,
    max_tokens: int | None,
    top_logprobs: int | None,
    what: str,
) -> tuple[ChatResult, YesNo]:
    """Ask a yes/no question until a reply decides it: that reply and its :func:`parse_yes_no`.

    A reply that neither its first-token logprobs nor its text decide is re-asked up to
    ``parse_retries`` times (sampled: ``reask`` = 1, 2, ..., see :class:`ChatClient`), each logged
    with ``what`` (who asked). After the last one the parse's ``value`` is ``None`` (the result
    is the last reply): the caller reports it as an error, never as a "yes".

    Raises:
        ValueError: ``parse_retries`` < 0 (there would be no reply to return).
        BackendError: a call failed after the client's own retries.
    """
    if parse_retries < 0:
        raise ValueError(f"parse_retries must be 0 or more, got {parse_retries}")
    for attempt in range(parse_retries + 1):
        result = ask(
            client,
            role,
            prompt,
            images,
            reask=attempt,
            max_tokens=max_tokens,
            top_logprobs=top_logprobs,
        )
        parsed = parse_yes_no(result.text, result.top_logprobs)
        if parsed.value is not None:
            return result, parsed
        logger.info("undecidable reply to %s (attempt %d): %r", what, attempt + 1, result.text[:100])
    return result, parsed


class LLMAttributeProposer:
    """Shared-property extraction with the paper's App. H prompt (paper Sec. 4.3.2, step i).

    A reply without a usable property line is re-asked up to ``parse_retries`` times (sampled,
    :meth:`ChatClient.build_payload`); after that the proposal is empty (the strategy then tries
    another group or ends the comparison), never a made-up attribute.

    Args:
        client: the chat client of the text LLM; its ``config.prompts`` picks the prompt set.
        options: prompt additions from the authors' code, off by default (paper wording).
        parse_retries: re-asks after a reply without a usable line.
    """

    def __init__(
        self, client: ChatClient, options: ProposerOptions | None = None, parse_retries: int = 2
    ) -> None:
        self.client = client
        self.options = options or ProposerOptions()
        self.parse_retries = parse_retries
        self.prompts = client_prompts(client)

    def _attributes(
        self, role: RolePrompt, prompt: str, exclude: Sequence[str], instructions: str
    ) -> list[str]:
        text = ""
        for attempt in range(self.parse_retries + 1):
            text = ask(self.client, role, prompt, reask=attempt).text
            attrs = parse_attribute_lines(
                text, exclude, self.options.max_attributes, instructions=instructions
            )
            if attrs:
                return attrs
            logger.info("no usable property line (try %d): %r", attempt + 1, text[:200])
        return []

    def propose(self, descriptions: Sequence[str], category: str, exclude: Sequence[str]) -> list[str]:
        """Return at most 10 attributes shared by all ``descriptions``, none of ``exclude``.

        Raises:
            BackendError: the LLM call failed after retries.
        """
        if not descriptions:
            return []
        prompt = prompts.shared_property_prompt(
            descriptions,
            category,
            exclude,
            do_not_use_line=self.options.do_not_use_line,
            at_most_line=self.options.at_most_line,
        )
        # the prompt without the descriptions: lines echoing it are not properties
        instructions = prompts.shared_property_prompt(
            [""] * len(descriptions),
            category,
            exclude,
            do_not_use_line=self.options.do_not_use_line,
            at_most_line=self.options.at_most_line,
        )
        return self._attributes(self.prompts.proposer, prompt, exclude, instructions)

    def goal_attributes(self, goal: str, category: str) -> list[str]:
        """TextNav: the goal's distinctive observable attributes (authors' code §1.29).

        Returns:
            At most 10 attributes; the raw goal text as the single attribute if none parse after
            the re-asks.
        """
        prompt = prompts.TEXT_GOAL_PROPERTY_EXTRACTION.format(category=category, goal=goal)
        instructions = prompts.TEXT_GOAL_PROPERTY_EXTRACTION.format(category=category, goal="")
        attrs = self._attributes(self.prompts.goal_attributes, prompt, (), instructions)
        return attrs or [" ".join(goal.split())]


class VLMCaptioner:
    """Multi-view object description of a collage (paper Sec. 4.2, App. H prompt).

    The collage is sent losslessly as PNG, as the authors send collage files (authors' code §0.5).
    """

    def __init__(self, client: ChatClient) -> None:
        self.client = client

    def describe(self, collage: np.ndarray, views: Sequence[View], category: str) -> str:
        """Return the description d_i of the ``category`` in ``collage`` ((H, W, 3) uint8).

        Raises:
            MalformedResponse: the model answered with an empty description.
            BackendError: the call failed after retries.
        """
        prompt = prompts.MULTI_VIEW_OBJECT_DESCRIPTION.format(category=category)
        text = strip_reasoning(self.client.complete(prompt, [Image(collage, "png")]).text)
        if not text:
            raise MalformedResponse(f"the captioner returned an empty description of a {category}")
        return text


class _YesNoAsker:
    """A yes/no question to a chat model, decided by first-token logprobs or the reply text.

    An undecidable reply is re-asked up to ``parse_retries`` times, then
    :class:`MalformedResponse` is raised: a yes/no role never guesses.
    """

    def __init__(
        self, client: ChatClient, top_logprobs: int = 20, max_tokens: int = 8, parse_retries: int = 2
    ) -> None:
        self.client = client
        self.top_logprobs = top_logprobs
        self.max_tokens = max_tokens
        self.parse_retries = parse_retries
        self.prompts = client_prompts(client)
        self.last_p_yes: float | None = None

    def _ask(self, prompt: str, images: Sequence[Image], what: str, role: RolePrompt | None = None) -> bool:
        result, parsed = ask_yes_no(
            self.client,
            role or RolePrompt(),
            prompt,
            images,
            parse_retries=self.parse_retries,
            max_tokens=self.max_tokens,
            top_logprobs=self.top_logprobs,
            what=what,
        )
        if parsed.value is None:
            raise MalformedResponse(
                f"{what} gave no yes/no answer after {self.parse_retries + 1} tries", raw=result.text
            )
        self.last_p_yes = parsed.p_yes
        return parsed.value


class VLMCategoryVerifier(_YesNoAsker):
    """Pool candidate category check: the VLM is asked whether the collage shows a [c].

    Our wording of the idea of the authors' false-positive filter (authors' code §2.2), asked once per
    candidate on its crops (``prompts.CATEGORY_CHECK``). Decided by first-token top logprobs when
    the server returns them, else by the reply text (:func:`parse_yes_no`); an undecidable reply is
    re-asked up to ``parse_retries`` times, then raises :class:`MalformedResponse`.

    Args:
        client: the chat client of the VLM.
        top_logprobs: alternatives requested for the first token (authors' code §0.5: 20).
        max_tokens: generation cap; a few tokens let the text fallback see "Yes." etc.
        parse_retries: re-asks after an undecidable reply.
    """

    def is_category(self, collage: np.ndarray, views: Sequence[View], category: str) -> bool:
        """Return ``True`` iff the VLM says the object in ``collage`` ((H, W, 3) uint8) is a ``category``.

        Raises:
            MalformedResponse: no yes/no answer after the retries.
            BackendError: the call failed after the client's retries.
        """
        prompt = prompts.CATEGORY_CHECK.format(views=max(1, len(views)), category=category)
        return self._ask(prompt, [Image(collage, "png")], f"the category check for a {category}")


class LLMTextGoalVerifier(_YesNoAsker):
    """TextNav final check with the paper's Text-goal Matching prompt (paper App. D, App. H).

    The decision uses first-token top logprobs when the server returns them (authors' code §1.19,
    §1.31: one token, top-20), else the reply text. An undecidable reply is re-asked up to
    ``parse_retries`` times, then raises :class:`MalformedResponse`: the verifier never guesses.

    Args:
        client: the chat client of the text LLM.
        top_logprobs: alternatives requested for the first token (authors' code §0.5: 20).
        max_tokens: generation cap; a few tokens let the text fallback see "Yes." etc.
        parse_retries: re-asks after an undecidable reply.
    """

    def verify(self, goal: str, description: str, category: str) -> bool:
        """Return ``True`` iff the LLM says ``description`` is the same ``category`` as ``goal``."""
        prompt = prompts.TEXT_GOAL_MATCHING.format(
            category=category, reference_description=goal, candidate_description=description
        )
        return self._ask(prompt, (), "the text-goal verifier", self.prompts.verifier)


class LLMMatchingReasoner:
    """The LLM reasoning of independent matching (AIUTA-style and pooled baselines, authors' code §5.2).

    ``score`` and ``question`` share one LLM call (SCORE and QUESTION lines, benchmarks §2),
    cached for the last (description, facts, category), so the AIUTA loop pays one call per step.
    With no facts yet the score is -1 by definition, whatever the LLM wrote.

    Args:
        client: the chat client of the text LLM.
        parse_retries: re-asks after a reply without a usable SCORE/QUESTION line.
    """

    def __init__(self, client: ChatClient, parse_retries: int = 2) -> None:
        self.client = client
        self.parse_retries = parse_retries
        self.prompts = client_prompts(client)
        self._cache: tuple[tuple[str, str, str], float, str] | None = None

    def _score_and_question(self, description: str, facts: str, category: str) -> tuple[float, str]:
        key = (description, facts, category)
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1], self._cache[2]
        prompt = prompts.MATCHING_SCORE_AND_QUESTION.format(
            category=category, facts=facts.strip() or prompts.NO_FACTS, description=description
        )
        text = ""
        for attempt in range(self.parse_retries + 1):
            text = ask(self.client, self.prompts.score_and_question, prompt, reask=attempt).text
            score = -1.0 if not facts.strip() else parse_score(text)
            question = parse_labelled(text, "question")
            if score is not None and question:
                self._cache = (key, score, question)
                return score, question
        raise MalformedResponse("the matching reasoner gave no SCORE/QUESTION lines", raw=text)

    def score(self, description: str, facts: str, category: str) -> float:
        """Consistency of ``description`` with ``facts``: 0-10, or -1 when there are no facts."""
        return self._score_and_question(description, facts, category)[0]

    def question(self, description: str, facts: str, category: str) -> str:
        """One open question about the target that ``facts`` do not answer yet."""
        return self._score_and_question(description, facts, category)[1]

    def open_question(self, description: str, facts: str, category: str) -> str:
        """A question without the score (pooled matching's pass 1, authors' code §5.3)."""
        prompt = prompts.OPEN_QUESTION.format(
            category=category, facts=facts.strip() or prompts.NO_FACTS, description=description
        )
        text = strip_reasoning(ask(self.client, self.prompts.open_question, prompt).text)
        question = parse_labelled(text, "question")
        if question is None:  # a bare question line is fine too
            question = text.splitlines()[0].strip() if text else ""
        if not question:
            raise MalformedResponse("the matching reasoner wrote no question", raw=text)
        return question

    def update_facts(self, facts: str, question: str, answer: str, category: str) -> str:
        """Return ``facts`` rewritten with the user's ``answer`` to ``question``."""
        prompt = prompts.FACT_UPDATE.format(
            category=category, facts=facts.strip() or prompts.NO_FACTS, question=question, answer=answer
        )
        text = strip_reasoning(ask(self.client, self.prompts.fact_update, prompt).text)
        if not text:
            raise MalformedResponse("the fact updater returned an empty summary")
        return text

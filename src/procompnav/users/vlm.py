"""User simulators on the chat client: a VLM seeing the target image, a text LLM reading its description.

They use the chat client of ``procompnav.backends.remote`` (the layer beside this one) through its
public API; :func:`procompnav.users.make_user` imports this module only for ``user.kind`` vlm/llm.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable, Sequence

import numpy as np

from procompnav.backends import prompts
from procompnav.backends.prompt_sets import RolePrompt
from procompnav.backends.remote.chat import ChatClient, Image
from procompnav.backends.remote.llm import ask, ask_yes_no, client_prompts
from procompnav.backends.remote.parsing import strip_reasoning
from procompnav.core.types import Answer, Question, checked_answer
from procompnav.errors import BackendError
from procompnav.sim.types import Episode, TargetImageRenderer

__all__ = ["TARGET_IMAGE_SIZE", "TextUser", "VLMUser"]

logger = logging.getLogger(__name__)

TARGET_IMAGE_SIZE = 1024  # authors' code §4.2: target image rendered at 1024x1024


class VLMUser:
    """Answers questions about the target looking only at its rendered image (paper Sec. 5.1).

    The simulator never sees the candidates (authors' code §4.1). A yes/no question is sent with the
    authors' template (authors' code §1.18, built from ``question.category``/``question.attribute``)
    and decided by :func:`parse_yes_no` (first-token logprobs when present, else the text, so
    "Yes, it does." is yes). An undecidable reply is re-asked up to ``parse_retries`` times
    (authors' code §1.20: 3; sampled, :meth:`ChatClient.build_payload`); after that, or when the server fails, the answer carries ``error`` and
    ``value=None`` -- never a default "yes" (the authors' code records "Yes", authors' code §8.3).
    RL counts ``usage.completion_tokens`` of the accepted reply only (authors' code §4.3); if the
    server sends no usage, whitespace-separated words are counted instead and a debug line says so.

    The runner builds one user per episode, e.g.::

        user = VLMUser.for_episode(client, habitat_sim, episode)          # renders lazily
        user = VLMUser(client, target_image=rgb_1024x1024)                 # a ready image

    Args:
        client: chat client of the VLM (may be the same server as the agent's, authors' code §0.1).
        target_image: (H, W, 3) uint8 target image, or a callable returning it; a callable is
            called once, at the first question, so episodes without questions render nothing.
        parse_retries: re-asks after an undecidable yes/no reply.
        top_logprobs: first-token alternatives to request (authors' code §0.5: 3).
        max_tokens: generation cap of a yes/no reply; open answers use the client's default.
        image_format: ``"jpeg"`` (authors' code §4.2: JPEG q90) or ``"png"``.
    """

    def __init__(
        self,
        client: ChatClient,
        target_image: np.ndarray | Callable[[], np.ndarray],
        *,
        parse_retries: int = 3,
        top_logprobs: int = 3,
        max_tokens: int = 16,
        image_format: str = "jpeg",
    ) -> None:
        self.client = client
        self._target = target_image
        self._image: np.ndarray | None = None
        self._encoded: Image | None = None
        self.parse_retries = parse_retries
        self.top_logprobs = top_logprobs
        self.max_tokens = max_tokens
        self.image_format = "png" if image_format == "png" else "jpeg"

    @classmethod
    def for_episode(
        cls,
        client: ChatClient,
        renderer: TargetImageRenderer,
        episode: Episode,
        size: int = TARGET_IMAGE_SIZE,
        **kwargs: object,
    ) -> VLMUser:
        """A user whose target image is ``renderer``'s ``size`` x ``size`` view of ``episode``."""
        # a partial, not a lambda: the user pickles with the episode state (the shared pool stage)
        return cls(
            client,
            functools.partial(renderer.render_target_image, episode, size, size),
            **kwargs,  # type: ignore[arg-type]
        )

    @property
    def target_image(self) -> np.ndarray:
        """The (H, W, 3) uint8 target image (rendered on first use when given a callable)."""
        if self._image is None:
            image = self._target() if callable(self._target) else self._target
            image = np.asarray(image)
            if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
                raise ValueError(f"target image must be (H, W, 3) uint8, got {image.shape} {image.dtype}")
            self._image = image
        return self._image

    def answer(self, question: Question) -> Answer:
        """Answer ``question``; see the class docstring for failure handling."""
        return checked_answer(question.kind, self._answer(question))

    def _answer(self, question: Question) -> Answer:
        try:
            if self._encoded is None:  # encode the target once per episode, not per question
                image = Image(self.target_image, self.image_format)  # type: ignore[arg-type]
                self._encoded = image.encoded(self.client.config.jpeg_quality)
            if question.kind == "yes_no":
                return self._yes_no(question, [self._encoded])
            prompt = prompts.USER_OPEN_ANSWER.format(category=question.category, question=question.text)
            return self._open_answer(prompt, [self._encoded])
        except BackendError as exc:
            return self._failed(exc)

    def _open_answer(self, prompt: str, images: Sequence[Image], role: RolePrompt | None = None) -> Answer:
        """An open answer: the reply's text (reasoning stripped), no yes/no value."""
        result = ask(self.client, role or RolePrompt(), prompt, images)
        text = strip_reasoning(result.text)
        return Answer(
            text=text, value=None, tokens=self._tokens(result.completion_tokens, result.usage_reported, text)
        )

    def _failed(self, exc: BackendError) -> Answer:
        """A failed call as an answer that carries the error (never a yes/no value)."""
        logger.warning("%s simulator failed: %s", type(self).__name__, exc)
        return Answer(text="", value=None, tokens=0, error=f"{type(exc).__name__}: {exc}")

    def _yes_no(
        self, question: Question, images: Sequence[Image], context: str = "", role: RolePrompt | None = None
    ) -> Answer:
        if question.attribute:
            prompt = prompts.USER_YES_NO_QUESTION.format(
                category=question.category, attribute=question.attribute
            )
        else:  # a free-form yes/no question: keep the strict answer instruction
            prompt = f"{question.text}\nAnswer strictly with 'yes' or 'no'. Do not say anything else."
        result, parsed = ask_yes_no(
            self.client,
            role or RolePrompt(),
            context + prompt,
            images,
            parse_retries=self.parse_retries,
            max_tokens=self.max_tokens,
            top_logprobs=self.top_logprobs,
            what="a question to the user simulator",
        )
        if parsed.value is not None:
            tokens = self._tokens(result.completion_tokens, result.usage_reported, result.text)
            return Answer(text=result.text, value=parsed.value, tokens=tokens)
        return Answer(
            text=result.text,
            value=None,
            tokens=0,  # authors' code §4.3: failed attempts add nothing to RL
            error=f"no yes/no in the user simulator's reply after {self.parse_retries + 1} tries",
        )

    @staticmethod
    def _tokens(completion_tokens: int, reported: bool, text: str) -> int:
        if reported:
            return completion_tokens
        logger.debug("server sent no usage; counting words for RL")
        return len(text.split())


class TextUser(VLMUser):
    """The VLM user's questions put to a text LLM that reads the target's description, no image.

    For a text-only model (such as a small model served on a CPU): the prompt is the VLM user's
    prompt (authors' code §1.18) with the ground-truth description of the target in place of its
    image (:data:`~procompnav.backends.prompts.USER_TARGET_DESCRIPTION` before it). Parsing,
    re-asks, error answers and RL are the VLM user's: an undecidable reply is an error answer,
    never a "yes". The client's prompt set (``config.prompts``, e.g. ``small``) adds its system
    line and worked examples.

    Args:
        client: chat client of the text LLM.
        description: the target's description, or a callable returning it (called once, at the
            first question).
        parse_retries, top_logprobs, max_tokens: as for :class:`VLMUser`.
    """

    def __init__(
        self,
        client: ChatClient,
        description: str | Callable[[], str],
        *,
        parse_retries: int = 3,
        top_logprobs: int = 3,
        max_tokens: int = 16,
    ) -> None:
        super().__init__(
            client,
            np.zeros((1, 1, 3), np.uint8),  # never sent: this user has no image
            parse_retries=parse_retries,
            top_logprobs=top_logprobs,
            max_tokens=max_tokens,
        )
        self._source = description
        self._description: str | None = None

    @property
    def description(self) -> str:
        """The target's description (read on first use when given a callable)."""
        if self._description is None:
            text = self._source() if callable(self._source) else self._source
            text = " ".join(str(text).split())
            if not text:
                raise ValueError("the text user needs a non-empty target description")
            self._description = text
        return self._description

    def _answer(self, question: Question) -> Answer:
        """Answer ``question`` from the description; see :class:`VLMUser` for failure handling."""
        try:
            context = prompts.USER_TARGET_DESCRIPTION.format(
                category=question.category, description=self.description
            )
            role = client_prompts(self.client)
            if question.kind == "yes_no":
                return self._yes_no(question, (), context, role.user_yes_no)
            prompt = context + prompts.USER_OPEN_ANSWER_FROM_TEXT.format(
                category=question.category, question=question.text
            )
            return self._open_answer(prompt, (), role.user_open)
        except BackendError as exc:
            return self._failed(exc)

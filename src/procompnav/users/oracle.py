"""A simulated user that answers from the target's ground truth in the scene graph."""

from __future__ import annotations

import numpy as np

from procompnav.core.types import Answer, Question, checked_answer
from procompnav.errors import ConfigError
from procompnav.users.tokens import count_tokens

__all__ = ["OracleUser"]


class OracleUser:
    """Answers yes/no questions with ``knowledge.holds`` and open questions with ``answer_open``.

    This is the embedded world's stand-in for the paper's MLLM user simulator (paper Sec. 5.1): it
    knows everything true about the target (``OracleKnowledge``), in the offline captioner's
    vocabulary. Response lengths are counted with :func:`procompnav.users.tokens.count_tokens`.

    Args:
        knowledge: what is true about the target (``procompnav.users.knowledge``'s
            ``OracleKnowledge`` or anything with ``holds(attribute)`` and ``answer_open(question)``;
            an optional ``understands(attribute)`` returning ``False`` makes the answer an error).
        rng: the generator that decides which answers are flipped.
        error_rate: probability of flipping each yes/no answer (a careless user); open answers are
            always truthful.
        perception: how often a VLM user misjudges the target image (``PerceptionErrors`` of
            ``procompnav.users.knowledge``); a yes/no answer is also flipped with
            ``knowledge.error_probability(attribute, perception)``, and open answers read the
            facts through ``knowledge.perceived``. ``None`` = a perfect reader.
        open_answer_tokens: open answers of about this many tokens (``knowledge.answer_open_vlm``);
            0 = the exact one-sentence answer.
        yes_no_punctuated: answer "Yes." / "No." (2 tokens) instead of "Yes" / "No".
    """

    def __init__(
        self,
        knowledge: object,
        rng: np.random.Generator,
        error_rate: float = 0.0,
        *,
        perception: object | None = None,
        open_answer_tokens: int = 0,
        yes_no_punctuated: bool = False,
    ) -> None:
        if not 0.0 <= error_rate <= 1.0:
            raise ConfigError(f"user.error_rate={error_rate!r} is out of range; allowed: [0.0, 1.0]")
        self.knowledge = knowledge
        self.rng = rng
        self.error_rate = float(error_rate)
        self.perception = perception
        self.open_answer_tokens = int(open_answer_tokens)
        self.yes_no_punctuated = bool(yes_no_punctuated)
        self.flipped = 0  # how many answers were flipped, for the record

    def _flip_probability(self, attribute: str) -> float:
        if self.perception is None:
            return self.error_rate
        p = float(self.knowledge.error_probability(attribute, self.perception))  # type: ignore[attr-defined]
        return 1.0 - (1.0 - self.error_rate) * (1.0 - p)

    def answer(self, question: Question) -> Answer:
        """Answer ``question`` about the target (see :class:`procompnav.core.protocols.User`)."""
        return checked_answer(question.kind, self._answer(question))

    def _answer(self, question: Question) -> Answer:
        if question.kind == "yes_no":
            if not question.attribute:
                return Answer(text="", error="yes/no question without an attribute cannot be answered")
            # an attribute the oracle cannot read is an error, never a silent "No" (docs/architecture.md "Errors")
            understands = getattr(self.knowledge, "understands", None)
            if callable(understands) and not understands(question.attribute):
                return Answer(
                    text="",
                    error=f"oracle user cannot parse the attribute {question.attribute!r}: "
                    "it names nothing in the scene vocabulary, so it has no true answer",
                    unanswerable=True,  # RCJ sets this attribute aside and asks another
                )
            value = bool(self.knowledge.holds(question.attribute))  # type: ignore[attr-defined]
            # draw for every answer (not only when error_rate > 0) so that the stream of
            # random numbers does not depend on the knob
            if self.rng.random() < self._flip_probability(question.attribute):
                value = not value
                self.flipped += 1
            text = ("Yes" if value else "No") + ("." if self.yes_no_punctuated else "")
            return Answer(text=text, value=value, tokens=count_tokens(text))
        if self.open_answer_tokens > 0 and self.perception is not None:
            text = str(
                self.knowledge.answer_open_vlm(  # type: ignore[attr-defined]
                    question.text, self.rng, self.open_answer_tokens, self.perception, count_tokens
                )
            )
            return Answer(text=text, value=None, tokens=count_tokens(text))
        text = str(self.knowledge.answer_open(question.text))  # type: ignore[attr-defined]
        return Answer(text=text, value=None, tokens=count_tokens(text))

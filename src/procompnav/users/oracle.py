"""A simulated user that answers from the target's ground truth in the scene graph."""

from __future__ import annotations

import numpy as np

from procompnav.core.types import Answer, Question
from procompnav.errors import ConfigError
from procompnav.users.tokens import count_tokens

__all__ = ["OracleUser"]


class OracleUser:
    """Answers yes/no questions with ``knowledge.holds`` and open questions with ``answer_open``.

    This is the embedded world's stand-in for the paper's MLLM user simulator (paper Sec. 5.1): it
    knows everything true about the target (``OracleKnowledge``), in the offline captioner's
    vocabulary. Response lengths are counted with :func:`procompnav.users.tokens.count_tokens`.

    Args:
        knowledge: what is true about the target (``procompnav.backends.offline.oracle``'s
            ``OracleKnowledge`` or anything with ``holds(attribute)`` and ``answer_open(question)``;
            an optional ``understands(attribute)`` returning ``False`` makes the answer an error).
        rng: the generator that decides which answers are flipped.
        error_rate: probability of flipping each yes/no answer (a careless user); open answers are
            always truthful.
    """

    def __init__(self, knowledge: object, rng: np.random.Generator, error_rate: float = 0.0) -> None:
        if not 0.0 <= error_rate <= 1.0:
            raise ConfigError(f"user.error_rate={error_rate!r} is out of range; allowed: [0.0, 1.0]")
        self.knowledge = knowledge
        self.rng = rng
        self.error_rate = float(error_rate)
        self.flipped = 0  # how many answers were flipped, for the record

    def answer(self, question: Question) -> Answer:
        """Answer ``question`` about the target (see :class:`procompnav.core.protocols.User`)."""
        if question.kind == "yes_no":
            if not question.attribute:
                return Answer(text="", error="yes/no question without an attribute cannot be answered")
            # an attribute the oracle cannot read is an error, never a silent "No" (DESIGN "Errors")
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
            if self.rng.random() < self.error_rate:
                value = not value
                self.flipped += 1
            text = "Yes" if value else "No"
            return Answer(text=text, value=value, tokens=count_tokens(text))
        text = str(self.knowledge.answer_open(question.text))  # type: ignore[attr-defined]
        return Answer(text=text, value=None, tokens=count_tokens(text))

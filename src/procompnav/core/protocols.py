"""The model seams the method's core calls: attribute proposal, entailment, the user, the verifier.

These are the only interfaces ``procompnav.core`` depends on; every back-end (offline, NLI model,
OpenAI-compatible LLM, simulated or human user) implements them. They live in ``core`` so that the
core never imports anything above it; ``procompnav.backends.protocols`` re-exports them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from procompnav.core.types import Answer, Question

__all__ = ["AttributeProposer", "EntailmentModel", "TextGoalVerifier", "User"]


@runtime_checkable
class AttributeProposer(Protocol):
    """Proposes candidate attributes A from descriptions (paper Sec. 4.3.2, step i; App. J prompt)."""

    def propose(self, descriptions: Sequence[str], category: str, exclude: Sequence[str]) -> list[str]:
        """Return properties shared by ALL ``descriptions`` (distinctive ones if there is one).

        Args:
            descriptions: the multi-view descriptions of the core set G_c.
            category: the target category c.
            exclude: attributes already asked this episode; none of them may be returned.

        Returns:
            At most 10 short attribute phrases (each at most 10 words), de-duplicated, in a
            deterministic order. May be empty.

        Raises:
            BackendError: the back-end failed after its retries.
        """
        ...


@runtime_checkable
class EntailmentModel(Protocol):
    """A natural-language-inference model (paper App. C)."""

    def logits(self, premises: Sequence[str], hypotheses: Sequence[str]) -> np.ndarray:
        """Return NLI logits for each (premise, hypothesis) pair.

        Args:
            premises: B premise texts (candidate descriptions).
            hypotheses: B hypothesis texts, one per premise.

        Returns:
            float array of shape (B, 3), columns in the order (entailment, neutral, contradiction),
            whatever the underlying model's own label order is.
        """
        ...


@runtime_checkable
class User(Protocol):
    """The person (or simulator of one) who knows which instance is meant."""

    def answer(self, question: Question) -> Answer:
        """Answer ``question`` about the target instance.

        Returns:
            An :class:`Answer`; a yes/no question gets ``value`` set, unless the back-end failed,
            in which case ``error`` is set and ``value`` is ``None``.
        """
        ...


@runtime_checkable
class TextGoalVerifier(Protocol):
    """Text-only check that a candidate matches a detailed text goal (paper App. D, App. J prompt)."""

    def verify(self, goal: str, description: str, category: str) -> bool:
        """Return ``True`` if ``description`` refers to the same instance as the text ``goal``."""
        ...

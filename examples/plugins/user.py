"""A new user: the ground-truth oracle, but it stops answering after a few questions.

Run it with ``procompnav eval ... --user examples.plugins.user:tired_user``. A user plug-in is a
factory called in the worker for each episode as
``factory(user_cfg, episode, simulator, models=..., rng=..., client=...)``; it returns anything
with ``answer(question) -> Answer`` (:class:`procompnav.core.protocols.User`).
"""

from __future__ import annotations

from typing import Any

from procompnav.core.types import Answer, Question
from procompnav.users import build_oracle_user

#: questions answered before the user stops
PATIENCE = 1


class TiredUser:
    """Answers like ``inner`` for the first ``patience`` questions, then with an error (never a yes)."""

    def __init__(self, inner: Any, patience: int = PATIENCE) -> None:
        self.inner = inner
        self.patience = patience
        self.asked = 0

    def answer(self, question: Question) -> Answer:
        self.asked += 1
        if self.asked > self.patience:
            return Answer(
                text="", error=f"the user stopped answering (patience: {self.patience} question(s))"
            )
        return self.inner.answer(question)  # type: ignore[no-any-return]


def tired_user(cfg: Any, episode: Any, simulator: Any, **kwargs: Any) -> TiredUser:
    """The ``user.kind`` factory: the oracle of ``cfg`` (same seeds), wrapped."""
    return TiredUser(build_oracle_user(cfg, episode, simulator, **kwargs))

"""Wall-clock accounting by component, and proxies that time every call of a model back-end."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["Timed", "Timer"]


class Timer:
    """Accumulates seconds per component name; ``with timer("render"): ...`` adds one span."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    @contextmanager
    def __call__(self, key: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[key] += time.perf_counter() - t0

    def as_dict(self) -> dict[str, float]:
        """Seconds by component, keys sorted (for the episode record)."""
        return {k: float(self.seconds[k]) for k in sorted(self.seconds)}


class Timed:
    """Wraps a back-end so that every method call is added to ``timer`` under ``key``.

    Attribute reads pass through unchanged, so protocol checks (``hasattr``) still see the
    wrapped object's methods. Used to split an episode's time into NLI, LLM, captioning, ...
    """

    def __init__(self, inner: Any, timer: Timer, key: str) -> None:
        self._inner = inner
        self._timer = timer
        self._key = key

    @property
    def wrapped(self) -> Any:
        """The timed back-end itself."""
        return self._inner

    def __getattr__(self, name: str) -> Any:
        if name in ("_inner", "_timer", "_key"):  # not set yet (while unpickling): no recursion
            raise AttributeError(name)
        attr = getattr(self._inner, name)
        if not callable(attr) or name.startswith("_"):
            return attr
        timer, key = self._timer, self._key

        def call(*args: Any, **kwargs: Any) -> Any:
            with timer(key):
                return attr(*args, **kwargs)

        return call

    def __repr__(self) -> str:
        return f"Timed({self._inner!r}, key={self._key!r})"

"""Order-independent seeded randomness for the offline models' noise: one generator per input."""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["stable_rng", "to_seed"]


def stable_rng(seed: int, *keys: object) -> np.random.Generator:
    """A generator determined by ``seed`` and ``keys`` only (not by call order or ``PYTHONHASHSEED``).

    The offline models draw their noise from ``stable_rng(seed, <what is being judged>)``, so the
    same input gets the same noisy output in any episode order and any worker process.

    Example:
        >>> float(stable_rng(0, "a", 1).random()) == float(stable_rng(0, "a", 1).random())
        True
    """
    digest = hashlib.blake2b(repr((int(seed), *keys)).encode("utf-8"), digest_size=8).digest()
    return np.random.default_rng(int.from_bytes(digest, "little"))


def to_seed(seed: int | np.random.Generator | None, default: int = 0) -> int:
    """An integer seed from an int, a generator (one draw) or ``None`` (``default``)."""
    if seed is None:
        return int(default)
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(0, 2**31 - 1))
    return int(seed)

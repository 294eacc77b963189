"""World seeds of the evaluation protocol: listed development worlds, test worlds derived from the release.

A *world* is the generator seed ``S`` of a ProcHouse split, ``prochouse:SPLIT?n=N&seed=S``: its
houses are ``prochouse-s<1000 S + k>`` (``sim.prochouse.episodes.house_seeds``), so two worlds
share no house. The protocol (``docs/evaluation-protocol.md``):

* development worlds (:data:`DEV_WORLDS`, and any other seed below :data:`TEST_SEED_MIN`) are
  where weights are fit and options chosen;
* test worlds (:func:`derive_test_worlds`) are derived from the release's version string by
  SHA-256, so nobody picks them, and are read only for the final tables of a frozen release.

``--worlds`` of ``procompnav benchmark`` takes ``test``, ``test:K``, ``dev`` or ``S1,S2,...``
(:func:`parse_worlds`).
"""

from __future__ import annotations

import hashlib
import itertools
from urllib.parse import parse_qs

from procompnav.errors import ConfigError

__all__ = [
    "DEV_WORLDS",
    "TEST_SEED_MAX",
    "TEST_SEED_MIN",
    "TEST_WORLD_COUNT",
    "parse_worlds",
    "derive_test_worlds",
    "world_of_spec",
    "world_spec",
]

# seed 0: the default of every `prochouse:SPLIT` spec, on which all earlier tables were measured
# and most options compared; seed 7: the development traces the trigger weights were fit on
# (scripts/trigger_traces.py, scripts/fit_in_pool.py)
DEV_WORLDS: tuple[int, ...] = (0, 7)
# test seeds lie in [TEST_SEED_MIN, TEST_SEED_MAX): above every development seed, and their house
# seeds 1000 S + k stay below 2**31
TEST_SEED_MIN = 1000
TEST_SEED_MAX = 2_000_000
TEST_WORLD_COUNT = 3
# fixed once: changing it would change every release's test worlds
_SALT = "procompnav test worlds"


def derive_test_worlds(version: str | None = None, count: int = TEST_WORLD_COUNT) -> tuple[int, ...]:
    """The ``count`` test world seeds of a release: SHA-256 of ``"procompnav test worlds <version>:<i>"``.

    Args:
        version: the release's version string (default: the installed ``procompnav.__version__``).
        count: how many worlds (distinct seeds, in derivation order).

    Raises:
        ConfigError: ``count < 1``.

    Example:
        >>> derive_test_worlds("0.1.0") == derive_test_worlds("0.1.0")
        True
        >>> all(TEST_SEED_MIN <= s < TEST_SEED_MAX for s in derive_test_worlds("0.1.0", 5))
        True
    """
    if count < 1:
        raise ConfigError(f"test worlds: count={count} must be >= 1 (e.g. {TEST_WORLD_COUNT})")
    if version is None:
        from procompnav import __version__ as version
    seeds: list[int] = []
    for i in itertools.count():
        digest = hashlib.sha256(f"{_SALT} {version}:{i}".encode()).digest()
        seed = TEST_SEED_MIN + int.from_bytes(digest[:8], "big") % (TEST_SEED_MAX - TEST_SEED_MIN)
        if seed not in seeds:
            seeds.append(seed)
        if len(seeds) == count:
            return tuple(seeds)
    raise AssertionError("unreachable")  # pragma: no cover


def parse_worlds(text: str) -> tuple[int, ...]:
    """World seeds from ``--worlds``: ``test``, ``test:K`` (K test worlds), ``dev``, or ``S1,S2,...``.

    Raises:
        ConfigError: an empty list, a repeated or negative seed, or a word that is none of these.

    Example:
        >>> parse_worlds("dev"), parse_worlds("3, 11,12")
        ((0, 7), (3, 11, 12))
        >>> len(parse_worlds("test:5")), parse_worlds("test") == derive_test_worlds()
        (5, True)
    """
    word, _, count = text.strip().partition(":")
    if word == "test":
        try:
            k = int(count) if count else TEST_WORLD_COUNT
        except ValueError:
            raise ConfigError(f"--worlds {text!r}: test:K needs an integer K, e.g. test:5") from None
        return derive_test_worlds(count=k)
    if word == "dev" and not count:
        return DEV_WORLDS
    parts = [p.strip() for p in text.split(",") if p.strip()]
    try:
        seeds = tuple(int(p) for p in parts)
    except ValueError:
        raise ConfigError(
            f"--worlds {text!r}: give 'test', 'test:K', 'dev' or comma-separated integer seeds (e.g. 11,12,13)"
        ) from None
    if not seeds:
        raise ConfigError("--worlds needs at least one world seed")
    if any(s < 0 for s in seeds):
        raise ConfigError(f"--worlds {text!r}: world seeds must be >= 0")
    dupes = sorted({s for s in seeds if seeds.count(s) > 1})
    if dupes:
        raise ConfigError(f"--worlds {text!r}: seed(s) {dupes} given more than once")
    return seeds


def world_spec(split: str, episodes: int | None, world: int) -> str:
    """The dataset spec of a ProcHouse split in world ``world`` (at least the default 100 episodes).

    Raises:
        ConfigError: ``split`` is a dataset spec or directory rather than a bare split name.

    Example:
        >>> world_spec("val_seen", 100, 5), world_spec("val_unseen", 300, 5), world_spec("val_seen", None, 5)
        ('prochouse:val_seen?n=100&seed=5', 'prochouse:val_unseen?n=300&seed=5', 'prochouse:val_seen?n=100&seed=5')
    """
    if ":" in split or "/" in split or "?" in split:
        raise ConfigError(
            f"--worlds needs bare ProcHouse split names (val_seen, val_unseen, ...), got {split!r}"
        )
    return f"prochouse:{split}?n={max(episodes or 100, 100)}&seed={world}"


def world_of_spec(spec: str | None) -> int | None:
    """The world seed of a ProcHouse dataset spec (0 without ``seed=``); None for any other dataset.

    Example:
        >>> world_of_spec("prochouse:val_seen?n=100&seed=12"), world_of_spec("prochouse:val_seen")
        (12, 0)
        >>> world_of_spec("coin:val_seen"), world_of_spec(None), world_of_spec("prochouse:val_seen?seed=x")
        (None, None, None)
    """
    if not spec or not str(spec).startswith("prochouse:"):
        return None
    _, _, query = str(spec).partition("?")
    values = parse_qs(query).get("seed", ["0"])
    try:
        return int(values[-1])
    except ValueError:
        return None

"""The study protocol: what a participant sees and in which order (``procompnav study --protocol FILE``).

A protocol is a YAML mapping; every field is optional (docs/study.md lists them with examples)::

    title: Which one do you mean?
    episodes: 20                  # the first 20 episodes of --dataset (0: all), or a list of ids
    order: shuffled               # fixed | shuffled (seeded per participant)
    order_seed: 0
    target: image                 # image | description | both
    show_collages: true
    show_result: true
    dont_know: true
    target_image_size: 512
    instructions_file: instructions.md
    consent_file: consent.md

Paths are relative to the protocol file. A wrong field fails with one line naming the file and
the field (:class:`~procompnav.errors.ConfigError`), before the server starts.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.cfg import from_dict, load_yaml, one_of, ranged, to_dict, validate
from procompnav.errors import ConfigError

__all__ = [
    "DEFAULT_INSTRUCTIONS",
    "ORDERS",
    "PARTICIPANT_PATTERN",
    "TARGET_VIEWS",
    "StudyProtocol",
    "check_participant_id",
    "episode_order",
    "load_protocol",
]

#: How the target is shown: the target image (what the VLM user simulator sees), only the
#: category and the episode's text description, or both.
TARGET_VIEWS = ("image", "description", "both")
#: The episode order of a participant: the dataset's, or a shuffle seeded by (order_seed, id).
ORDERS = ("fixed", "shuffled")
#: A participant id becomes a directory name: letters, digits, '-', '_' (1-40 characters).
PARTICIPANT_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,39}")

DEFAULT_INSTRUCTIONS = """\
A robot is looking for one object in a house: the one you mean. It knows only the kind of object
("find the chair"). Several objects of that kind look alike, so the robot asks you yes/no questions
about the one you mean.

Look at the object on the left, then answer each question: Yes (key Y), No (key N), or Don't know
(key D) when you cannot tell. There are no trick questions; answer from what you see. At the end of
each episode you see what the robot chose.

You can pause at any time. Closing the page loses nothing: open it again and go on.
"""


@dataclass(frozen=True)
class StudyProtocol:
    """What the participants see (owner: ``procompnav.study``); docs/study.md documents each field."""

    # the page's heading
    title: str = "Help the robot find the object you mean"
    # the first N episodes of --dataset (0: all), or a list of episode ids
    episodes: int | list[str] = 0
    # fixed: the dataset's order for everyone; shuffled: a permutation seeded by (order_seed, id)
    order: str = one_of("fixed", ORDERS)
    order_seed: int = ranged(0, 0)
    # image: the target image; description: the category and the episode's description; both
    target: str = one_of("image", TARGET_VIEWS)
    # show the candidates' multi-view collages beside the question (agent.write_collages)
    show_collages: bool = True
    # show the robot's choice and whether it was right at the end of each episode
    show_result: bool = True
    # offer "don't know" (key D): recorded, never a yes; RCJ sets the attribute aside and asks another
    dont_know: bool = True
    # side of the square target image in pixels
    target_image_size: int = ranged(512, 64, 2048)
    # text shown before the first episode (plain text; default: DEFAULT_INSTRUCTIONS)
    instructions_file: str = ""
    # text a participant must agree to before starting (empty: no consent step)
    consent_file: str = ""
    # where relative paths point (the protocol file's folder; not a YAML field)
    base_dir: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        validate(self, "")
        if isinstance(self.episodes, int) and not isinstance(self.episodes, bool):
            if self.episodes < 0:
                raise ConfigError(f"episodes={self.episodes} must be >= 0 (0: all) or a list of episode ids")
        elif not isinstance(self.episodes, list) or not self.episodes:
            raise ConfigError(f"episodes must be a number or a non-empty list of ids, got {self.episodes!r}")
        elif len(set(map(str, self.episodes))) != len(self.episodes):
            raise ConfigError("episodes lists an episode id twice")
        for name in ("show_collages", "show_result", "dont_know"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        for name in ("instructions_file", "consent_file"):
            if getattr(self, name) and not self.path(name).is_file():
                raise ConfigError(f"{name}: no file at {self.path(name)}")

    def path(self, name: str) -> Path:
        """The file a ``*_file`` field names, resolved against the protocol file's folder."""
        return Path(self.base_dir or ".") / str(getattr(self, name))

    def instructions(self) -> str:
        """The instructions text (the file's, else :data:`DEFAULT_INSTRUCTIONS`)."""
        if not self.instructions_file:
            return DEFAULT_INSTRUCTIONS
        return self.path("instructions_file").read_text(encoding="utf-8")

    def consent(self) -> str:
        """The consent text a participant must agree to, or ``""`` for none."""
        if not self.consent_file:
            return ""
        return self.path("consent_file").read_text(encoding="utf-8")

    def as_dict(self) -> dict[str, Any]:
        """The protocol as written in each participant's ``study.json`` (texts included, not paths)."""
        data = to_dict(self)
        data.pop("base_dir")
        data["instructions_sha1"] = hashlib.sha1(self.instructions().encode()).hexdigest()
        data["consent_sha1"] = hashlib.sha1(self.consent().encode()).hexdigest() if self.consent_file else ""
        return data


def load_protocol(path: str | Path | None) -> StudyProtocol:
    """Read and validate a protocol file (``None``: the defaults).

    Raises:
        ConfigError: the file cannot be read, is not YAML, or a field is wrong; the message names
            the file and the field.
    """
    if path is None:
        return StudyProtocol()
    path = Path(path)
    try:
        data = load_yaml(path)
    except ConfigError as exc:
        raise ConfigError(f"protocol {exc}") from None
    known = [name for name in StudyProtocol.__dataclass_fields__ if name != "base_dir"]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"protocol {path}: unknown field(s) {unknown}; known fields: {known}")
    try:
        return from_dict(StudyProtocol, {**data, "base_dir": str(path.parent)})
    except ConfigError as exc:
        raise ConfigError(f"protocol {path}: {str(exc).lstrip('.')}") from None


def check_participant_id(text: str) -> str:
    """``text`` stripped, if it is a valid participant id (:data:`PARTICIPANT_PATTERN`).

    Raises:
        ConfigError: it is empty, too long or has other characters.
    """
    pid = str(text).strip()
    if not PARTICIPANT_PATTERN.fullmatch(pid):
        raise ConfigError(
            f"participant id {pid!r} must be 1-40 letters, digits, '-' or '_', starting with a letter or digit"
        )
    return pid


def episode_order(episode_ids: list[str], protocol: StudyProtocol, participant: str) -> list[str]:
    """The order in which ``participant`` plays ``episode_ids`` (a pure function of its arguments).

    Example:
        >>> ids = ["a", "b", "c", "d"]
        >>> episode_order(ids, StudyProtocol(), "P01")
        ['a', 'b', 'c', 'd']
        >>> shuffled = StudyProtocol(order="shuffled")
        >>> episode_order(ids, shuffled, "P01") == episode_order(ids, shuffled, "P01")
        True
    """
    ids = list(episode_ids)
    if protocol.order == "fixed":
        return ids
    digest = hashlib.blake2b(participant.encode("utf-8"), digest_size=8).digest()
    rng = np.random.default_rng([int(protocol.order_seed), int.from_bytes(digest, "little")])
    return [ids[i] for i in rng.permutation(len(ids))]

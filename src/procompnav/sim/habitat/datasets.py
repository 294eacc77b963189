"""The ``coin:`` and ``textnav:`` dataset kinds: real CoIN-Bench / TextNav files on HM3D scenes.

Episodes are read by :mod:`procompnav.sim.formats.coin` / :mod:`~procompnav.sim.formats.textnav`
(world frame, z up). Besides the 2-D ground positions the z-up types hold, those readers keep
the raw 3-D (multi-floor) start, view points and distractors in ``episode.info["habitat"]``
(y-up), the form :class:`~procompnav.sim.habitat.adapter.HabitatSimulator` uses.

Splits (paper Sec. 5.1; benchmarks doc §1, §3): ``coin:val_seen``, ``coin:val_seen_synonyms``,
``coin:val_unseen``, ``textnav:val``.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

from procompnav.errors import DatasetError
from procompnav.sim.formats.coin import HABITAT_INFO_KEY
from procompnav.sim.types import Episode

__all__ = [
    "SCENES_DIR_ENV",
    "SPLITS",
    "load_coin",
    "load_habitat_dataset",
    "load_textnav",
    "parse_spec",
]

logger = logging.getLogger(__name__)

#: Environment variable naming habitat's ``data/scene_datasets`` directory for registered loaders.
SCENES_DIR_ENV = "PROCOMPNAV_SCENES_DIR"
DEFAULT_SCENES_DIR = "data/scene_datasets"  # habitat-lab's default prefix (benchmarks doc §4)

#: The paper's evaluation splits per benchmark (paper Sec. 5.1).
SPLITS = {
    "coin": ("val_seen", "val_seen_synonyms", "val_unseen"),
    "textnav": ("val",),
}


def parse_spec(spec: str) -> tuple[str, str]:
    """``"coin:val_seen"`` -> ``("coin", "val_seen")``.

    Raises:
        DatasetError: unknown benchmark or split (the message lists the valid specs).
    """
    kind, _, split = spec.partition(":")
    valid = [f"{k}:{s}" for k, splits in SPLITS.items() for s in splits]
    if kind not in SPLITS or split not in SPLITS[kind]:
        raise DatasetError(f"unknown habitat dataset {spec!r}; choose one of {valid}")
    return kind, split


def load_habitat_dataset(
    spec: str, episodes_dir: str | Path, scenes_dir: str | Path | None = None
) -> list[Episode]:
    """Read a real CoIN-Bench / TextNav split for the habitat adapter.

    Args:
        spec: ``coin:val_seen``, ``coin:val_seen_synonyms``, ``coin:val_unseen`` or ``textnav:val``.
        episodes_dir: directory holding ``<split>/`` (e.g. ``data/datasets/CoIN-Bench``, or
            ``data/datasets/instancenav`` for TextNav), or the split directory itself.
        scenes_dir: habitat's ``data/scene_datasets``; when given, every episode's scene file must
            exist under it (checked once per scene).

    Returns:
        Episodes with ``info["habitat"]`` holding the raw 3-D habitat positions.

    Raises:
        DatasetError: unknown spec, missing/malformed files, or a missing scene file.
    """
    kind, split = parse_spec(spec)
    root = Path(episodes_dir)
    if kind == "coin":
        from procompnav.sim.formats.coin import read_coin

        episodes = read_coin(root, split)
    else:
        from procompnav.sim.formats.textnav import read_textnav

        episodes = read_textnav(root, split)
    # the readers keep the raw y-up points in info["habitat"] (HABITAT_INFO_KEY) for the adapter
    assert all(HABITAT_INFO_KEY in ep.info for ep in episodes)
    if scenes_dir is not None:
        base = Path(scenes_dir)
        for scene in sorted({ep.scene_id for ep in episodes}):
            path = Path(scene) if Path(scene).is_absolute() else base / scene
            if not path.exists():
                raise DatasetError(
                    f"scene {path} (used by {spec}) does not exist; --scenes-dir must be habitat's "
                    "data/scene_datasets holding hm3d/val/... (HM3D val scenes)"
                )
    logger.info("%s: %d episodes from %s", spec, len(episodes), root)
    return episodes


def _load(kind: str, rest: str, episodes_dir: Path | None, cache_dir: Path | None) -> Any:
    from procompnav.sim.datasets import Dataset

    spec = f"{kind}:{rest}"
    if episodes_dir is None:
        raise DatasetError(
            f"{spec} needs --episodes-dir: the downloaded "
            f"{'CoIN-Bench (ftaioli/CoIN-Bench)' if kind == 'coin' else 'TextNav (val_text.json.gz + IIN content)'} files"
        )
    # the runner passes --scenes-dir as load_dataset's cache_dir: for habitat kinds it is HM3D's root
    scenes = str(cache_dir) if cache_dir is not None else os.environ.get(SCENES_DIR_ENV)
    episodes = load_habitat_dataset(spec, episodes_dir, scenes)
    return Dataset(
        name=spec,
        episodes=episodes,
        scenes_dir=Path(scenes) if scenes else None,
        info={"benchmark": kind, "split": rest, "simulator": "habitat"},
        simulator="habitat",
    )


def load_coin(
    rest: str, *, episodes_dir: Path | None = None, cache_dir: Path | None = None, config: Any = None
) -> Any:
    """The ``coin`` dataset kind (``plugins.DATASET_KINDS``): ``coin:<split>`` from ``episodes_dir``.

    ``cache_dir`` (the CLI's ``--scenes-dir``) or ``$PROCOMPNAV_SCENES_DIR`` is habitat's
    ``data/scene_datasets``; the dataset's simulator is ``habitat``
    (:func:`~procompnav.sim.habitat.adapter.build_habitat_simulator`). ``config`` is unused.
    """
    return _load("coin", rest, episodes_dir, cache_dir)


def load_textnav(
    rest: str, *, episodes_dir: Path | None = None, cache_dir: Path | None = None, config: Any = None
) -> Any:
    """The ``textnav`` dataset kind: ``textnav:val`` from ``episodes_dir`` (see :func:`load_coin`)."""
    return _load("textnav", rest, episodes_dir, cache_dir)

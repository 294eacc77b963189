"""Episode datasets by name: ProcHouse splits generated on the fly (cached) or from a directory.

Specs:

* ``"prochouse:val_seen"``, ``"prochouse:val_seen_synonyms"``, ``"prochouse:val_unseen"`` (CoIN
  schema) and ``"prochouse:textnav"`` (TextNav schema), optionally ``"...?n=50&seed=3"``. Generated
  deterministically and cached on disk (``PROCOMPNAV_CACHE`` or ``~/.cache/procompnav``).
* a directory written by :func:`generate_dataset`.
* ``"coin:<split>"`` / ``"textnav:<split>"`` (habitat, paper Sec. 5.1): read from ``episodes_dir``
  by :mod:`procompnav.sim.habitat.datasets`, imported on first use (no habitat-sim needed to
  read episodes; the dataset's simulator needs it).
* ``"package.module:loader:<rest>"``: a dataset kind of your own (docs/extending.md).

Each ``<kind>`` is a name of the plug-in table :data:`procompnav.plugins.DATASET_KINDS`, whose
loader is imported only when a spec of that kind is loaded (in the worker process).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import statistics
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs

from procompnav import plugins
from procompnav.cfg import to_dict
from procompnav.errors import ConfigError, DatasetError
from procompnav.sim.types import Episode, Simulator

__all__ = [
    "MAX_GENERATED_EPISODES",
    "Dataset",
    "check_generated_size",
    "dataset_stats",
    "default_cache_dir",
    "generate_dataset",
    "load_dataset",
    "load_prochouse",
]

logger = logging.getLogger(__name__)

MANIFEST = "dataset.json"
_FORMAT = "procompnav-dataset-v1"
_SPLIT_OF = {
    "val_seen": ("coin", "val_seen"),
    "val_seen_synonyms": ("coin", "val_seen_synonyms"),
    "val_unseen": ("coin", "val_unseen"),
    "textnav": ("textnav", "val"),
}
# config fields episode generation depends on (the rest only changes rendering or scoring)
_GEN_FIELDS = (
    "house",
    "camera_height",
    "agent_height",
    "agent_radius",
    "view_point_radius",
    "max_steps",
    "textnav_max_steps",
    "nav_grid_resolution",
    "min_start_distance",
    "episodes_per_house",
    "target_image_hfov_deg",
)


@dataclass
class Dataset:
    """A list of episodes plus how to build a simulator that plays them.

    Attributes:
        name: the spec or directory it came from.
        episodes: the episodes, in file order.
        scenes_dir: where the scene files live (ProcHouse), if anywhere.
        info: manifest data (benchmark, split, seed, ...).
        simulator: what plays the episodes: a name of the plug-in table
            :data:`procompnav.plugins.SIMULATORS` or a ``"package.module:factory"``.
    """

    name: str
    episodes: list[Episode]
    scenes_dir: Path | None = None
    info: dict[str, Any] = field(default_factory=dict)
    simulator: str = "prochouse"

    def make_simulator(self, config: Any = None) -> Simulator:
        """A simulator for these episodes: ``factory(config, self)`` of :attr:`simulator`, or of ``config.backend``.

        Args:
            config: the ``sim`` config section (``ProcHouseConfig``; ``None`` = its defaults). Its
                ``backend`` (``sim.backend``) other than ``dataset`` replaces :attr:`simulator`:
                ``habitat`` plays a ProcHouse dataset through habitat-sim.

        Raises:
            ConfigError: ``sim.backend=prochouse`` for a dataset ProcHouse cannot play.
            UnknownPlugin, PluginImportError: the simulator named imports nothing.
        """
        name = self.plays(config)
        if name == "prochouse" and self.simulator != "prochouse":
            raise ConfigError(
                f"sim.backend=prochouse plays ProcHouse datasets only; {self.name} is played by "
                f"{self.simulator!r}: drop the setting or use --set sim.backend=dataset"
            )
        if hasattr(config, "for_simulator"):  # the habitat block exactly when habitat-sim plays
            config = config.for_simulator(name)
        return plugins.load("simulator", name)(config, self)  # type: ignore[no-any-return]

    def plays(self, config: Any = None) -> str:
        """The simulator that plays these episodes: ``sim.backend``, or :attr:`simulator` for ``dataset``.

        Args:
            config: the ``sim`` config section (``None``: its defaults, ``backend=dataset``).
        """
        backend = getattr(config, "backend", "dataset")
        return self.simulator if backend == "dataset" else backend


def default_cache_dir() -> Path:
    """``$PROCOMPNAV_CACHE`` or ``~/.cache/procompnav``."""
    return Path(os.environ.get("PROCOMPNAV_CACHE") or Path.home() / ".cache" / "procompnav")


def _config(config: Any):
    """The ``sim`` section given (``None``: the defaults); the run's whole ``Config`` is refused."""
    from procompnav.sim.prochouse.config import ProcHouseConfig

    if config is None:
        return ProcHouseConfig()
    if not isinstance(config, ProcHouseConfig):
        raise ConfigError(
            f"a ProcHouse dataset is generated from the sim section (a ProcHouseConfig), got "
            f"{type(config).__name__}; pass cfg.sim"
        )
    return config


#: the most episodes one generated ProcHouse split holds (a few seconds per 100: minutes at most)
MAX_GENERATED_EPISODES = 10_000


def check_generated_size(n_episodes: int) -> None:
    """Refuse a generated split larger than :data:`MAX_GENERATED_EPISODES`, before generating.

    Raises:
        ConfigError: the message says the limit and how to evaluate more episodes.
    """
    if n_episodes > MAX_GENERATED_EPISODES:
        raise ConfigError(
            f"{n_episodes} episodes: a generated ProcHouse split holds at most {MAX_GENERATED_EPISODES} "
            "(generating takes a few seconds per 100); for more, evaluate several splits with "
            "different seeds ('prochouse:val_seen?n=10000&seed=1', ...&seed=2)"
        )


def generate_dataset(
    benchmark: str, split: str | None, n_episodes: int, seed: int, out_dir: str | Path, config: Any = None
) -> Dataset:
    """Generate a ProcHouse split and write scenes, episodes (CoIN or TextNav schema) and a manifest.

    Args:
        benchmark: ``"coin"`` or ``"textnav"``.
        split: ``val_seen`` / ``val_seen_synonyms`` / ``val_unseen`` (coin) or ``val`` (textnav; ``None`` = default).
        n_episodes: number of episodes.
        seed: dataset seed; houses are ``prochouse-s<seed*1000+k>``.
        out_dir: output directory (``scenes/``, ``<split>/``, ``dataset.json``).
        config: the ``sim`` section (``ProcHouseConfig``; ``None`` = defaults).

    Returns:
        The dataset as read back from ``out_dir``.
    """
    from procompnav.sim.formats.coin import write_coin
    from procompnav.sim.formats.textnav import write_textnav
    from procompnav.sim.prochouse.episodes import SPLITS, generate_episodes
    from procompnav.sim.prochouse.scene_io import save_scene

    cfg = _config(config)
    if benchmark not in SPLITS:
        raise DatasetError(f"unknown benchmark {benchmark!r}; choose one of {sorted(SPLITS)}")
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, int) or n_episodes < 1:
        raise ConfigError(f"--episodes {n_episodes!r}: a split needs at least 1 episode")
    check_generated_size(n_episodes)
    split = split or SPLITS[benchmark][0]
    out = Path(out_dir)
    episodes, houses = generate_episodes(benchmark, split, n_episodes, seed, cfg)
    for house in houses.values():
        save_scene(house, out / "scenes")
    if benchmark == "coin":
        write_coin(episodes, out, split, cfg.camera_height)
    else:
        write_textnav(episodes, out, split, cfg.camera_height)
    from procompnav.sim.prochouse.generator import GENERATOR_VERSION

    manifest = {
        "format": _FORMAT,
        "generator_version": GENERATOR_VERSION,
        "benchmark": benchmark,
        "split": split,
        "n_episodes": n_episodes,
        "seed": seed,
        "scenes_dir": "scenes",
        "config": to_dict(cfg),
    }
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return _load_dir(out)


def _load_dir(path: Path) -> Dataset:
    """Read and check a dataset directory: manifest, episodes, scenes, in one pass before any episode runs."""
    from procompnav.sim.formats.coin import read_coin
    from procompnav.sim.formats.textnav import read_textnav
    from procompnav.sim.prochouse.checks import check_against_scenes
    from procompnav.sim.prochouse.simulator import scene_basename

    mpath = path / MANIFEST
    try:
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
    except OSError as exc:
        raise DatasetError(
            f"{path} is not a dataset directory: {MANIFEST} missing ({exc.strerror}); write one with generate_dataset()"
        ) from exc
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{mpath}: not valid JSON: {exc}") from exc
    benchmark, split, gen = _manifest_fields(manifest, mpath)
    if benchmark == "coin":
        episodes = read_coin(path, split, gen["camera_height"])
    else:
        episodes = read_textnav(path, split, gen["camera_height"])
    episodes = [dataclasses.replace(e, scene_id=scene_basename(e.scene_id)) for e in episodes]
    scenes = _scenes_dir(path, manifest, mpath)
    check_against_scenes(
        episodes, scenes, _episode_sources(path / split, episodes), gen["agent_radius"], gen["agent_height"]
    )
    return Dataset(str(path), episodes, scenes, info=manifest)


def _episode_sources(split_dir: Path, episodes: list[Episode]) -> list[str]:
    """``"<content file>: episodes[k]"`` of each episode (the writers put a scene's episodes in ``content/<scene>.json.gz``)."""
    counts: Counter[str] = Counter()
    out = []
    for ep in episodes:
        out.append(f"{split_dir / 'content' / (ep.scene_id + '.json.gz')}: episodes[{counts[ep.scene_id]}]")
        counts[ep.scene_id] += 1
    return out


# manifest config fields the load-time checks read, with the range each must lie in
_MANIFEST_NUMBERS = {"camera_height": (0.0, 10.0), "agent_radius": (0.0, 5.0), "agent_height": (0.0, 10.0)}


def _manifest_fields(manifest: Any, mpath: Path) -> tuple[str, str, dict[str, float]]:
    """``benchmark``, ``split`` and the generation numbers of a manifest, each checked.

    Raises:
        DatasetError: not an object; ``benchmark`` not ``coin``/``textnav``; ``split`` not a plain
            name; ``config`` not an object, or one of its numbers not finite and in range.
    """
    from procompnav.sim.formats.common import need_number
    from procompnav.sim.prochouse.config import ProcHouseConfig

    if not isinstance(manifest, dict):
        raise DatasetError(f"{mpath}: top level must be a JSON object")
    for key in ("benchmark", "split"):
        if key not in manifest:
            raise DatasetError(f"{mpath}: missing field '{key}'")
    benchmark, split = manifest["benchmark"], manifest["split"]
    if benchmark not in ("coin", "textnav"):
        raise DatasetError(f"{mpath}: field 'benchmark' is {benchmark!r}, expected 'coin' or 'textnav'")
    if not isinstance(split, str) or not split or Path(split).name != split or split in (".", ".."):
        raise DatasetError(f"{mpath}: field 'split' must be a folder name such as 'val_seen', got {split!r}")
    cfg = manifest.get("config", {})
    if not isinstance(cfg, dict):
        raise DatasetError(f"{mpath}: field 'config' must be a JSON object, got {cfg!r:.80}")
    defaults = ProcHouseConfig()
    gen = {}
    for key, (lo, hi) in _MANIFEST_NUMBERS.items():
        value = cfg.get(key, getattr(defaults, key))
        gen[key] = need_number(value, str(mpath), f"config.{key}", lo, hi)
    return benchmark, split, gen


def _scenes_dir(path: Path, manifest: dict[str, Any], mpath: Path) -> Path:
    """The manifest's ``scenes_dir``: a relative folder inside the dataset directory that exists.

    Raises:
        DatasetError: not a string, absolute, outside ``path`` (``../..``), or missing.
    """
    raw = manifest.get("scenes_dir", "scenes")
    if not isinstance(raw, str) or not raw:
        raise DatasetError(f"{mpath}: field 'scenes_dir' must be a folder name such as 'scenes', got {raw!r}")
    scenes = (path / raw).resolve()
    if Path(raw).is_absolute() or not scenes.is_relative_to(path.resolve()):
        raise DatasetError(
            f"{mpath}: field 'scenes_dir'={raw!r} must be a folder inside the dataset directory {path}"
        )
    if not scenes.is_dir():
        raise DatasetError(
            f"{mpath}: field 'scenes_dir'={raw!r}: folder {path / raw} is missing; regenerate the dataset "
            "(`procompnav dataset generate`) or restore its scenes"
        )
    return path / raw


def load_dataset(
    spec: str, episodes_dir: str | Path | None = None, cache_dir: str | Path | None = None, config: Any = None
) -> Dataset:
    """Load a dataset by spec (see the module docstring).

    Args:
        spec: ``"prochouse:<split>[?n=N&seed=S]"``, a dataset directory, ``"<kind>:<rest>"`` of
            another kind of ``plugins.DATASET_KINDS``, or ``"package.module:loader:<rest>"``.
        episodes_dir: a directory written by :func:`generate_dataset` to use for ``prochouse:`` specs,
            or the episode files of other kinds.
        cache_dir: cache root for generated splits (default :func:`default_cache_dir`).
        config: ``ProcHouseConfig`` used to generate a missing split (default ``ProcHouseConfig()``).

    Raises:
        DatasetError: a malformed spec, missing files, malformed files.
        UnknownPlugin: an unknown kind; PluginImportError: a loader that does not import.
    """
    if Path(spec).is_dir():
        return _load_dir(Path(spec))
    if ":" not in spec:
        raise DatasetError(
            f"dataset spec {spec!r} is neither a directory nor '<kind>:<split>' (e.g. prochouse:val_seen)"
        )
    kind, rest = plugins.split_dataset_spec(spec)
    loader = plugins.load("dataset kind", kind)
    return loader(  # type: ignore[no-any-return]
        rest,
        episodes_dir=Path(episodes_dir) if episodes_dir else None,
        cache_dir=Path(cache_dir) if cache_dir else None,
        config=config,
    )


def load_prochouse(
    rest: str, *, episodes_dir: Path | None = None, cache_dir: Path | None = None, config: Any = None
) -> Dataset:
    """The ``prochouse`` dataset kind: ``"<split>[?n=N&seed=S]"``, generated on first use and cached.

    Args:
        rest: the spec after ``"prochouse:"``.
        episodes_dir: a directory written by :func:`generate_dataset` to read instead.
        cache_dir: cache root for generated splits (default :func:`default_cache_dir`).
        config: ``ProcHouseConfig`` used to generate a missing split (default ``ProcHouseConfig()``).

    Raises:
        DatasetError: unknown split or parameter, missing or malformed files.
    """
    spec = f"prochouse:{rest}"
    name, _, query = rest.partition("?")
    if name not in _SPLIT_OF:
        raise DatasetError(f"unknown ProcHouse split {name!r} in {spec!r}; choose one of {sorted(_SPLIT_OF)}")
    if episodes_dir is not None:
        return _load_dir(Path(episodes_dir))
    params = {k: v[-1] for k, v in parse_qs(query).items()}
    try:
        n, seed = int(params.pop("n", 100)), int(params.pop("seed", 0))
    except ValueError as exc:
        raise DatasetError(f"{spec!r}: n and seed must be integers ({exc})") from exc
    if params:
        raise DatasetError(f"{spec!r}: unknown parameter(s) {sorted(params)}; allowed: n, seed")
    check_generated_size(n)  # before the cache is looked at or a house generated
    benchmark, split = _SPLIT_OF[name]
    cfg = _config(config)
    full = to_dict(cfg)
    from procompnav.sim.prochouse.generator import GENERATOR_VERSION

    keyed = {"generator_version": GENERATOR_VERSION, **{k: full[k] for k in _GEN_FIELDS}}
    key = hashlib.sha256(json.dumps(keyed, sort_keys=True).encode()).hexdigest()[:12]
    root = Path(cache_dir) if cache_dir else default_cache_dir()
    out = root / f"prochouse-{name}-n{n}-s{seed}-{key}"
    if (out / MANIFEST).is_file():
        ds = _load_dir(out)
    else:
        logger.info(
            "generating %s: %d episodes, a few seconds per 100 (first use; later runs read %s)", spec, n, out
        )
        ds = generate_dataset(benchmark, split, n, seed, out, cfg)
    ds.name = spec
    return ds


def dataset_stats(dataset: Dataset) -> dict[str, Any]:
    """Counts and distributions of a dataset.

    Returns:
        ``episodes``, ``scenes``, ``categories`` (episodes per query category), ``instances_per_category``
        (mean instances of the target category in its house), ``geodesic_distance`` (mean/median/min/max,
        m), ``distractor_histogram`` (distractor count -> episodes).
    """
    eps = dataset.episodes
    inst: dict[str, list[int]] = {}
    for e in eps:
        inst.setdefault(e.canonical_category or e.object_category, []).append(1 + len(e.goal.distractors))
    geo = [e.geodesic_distance for e in eps if e.geodesic_distance is not None]
    hist = Counter(len(e.goal.distractors) for e in eps)
    return {
        "episodes": len(eps),
        "scenes": len({e.scene_id for e in eps}),
        "categories": dict(sorted(Counter(e.object_category for e in eps).items())),
        "instances_per_category": {c: round(sum(v) / len(v), 3) for c, v in sorted(inst.items())},
        "geodesic_distance": {
            "mean": round(statistics.fmean(geo), 3),
            "median": round(statistics.median(geo), 3),
            "min": round(min(geo), 3),
            "max": round(max(geo), 3),
        }
        if geo
        else {},
        "distractor_histogram": {int(k): v for k, v in sorted(hist.items())},
    }

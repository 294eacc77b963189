"""The demo: one ProCompNav episode on ProcHouse end to end, with its picture, animation and collages."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from procompnav.agents.record import jsonable
from procompnav.cfg import override
from procompnav.errors import ConfigError
from procompnav.eval.rundir import check_out_dir, output_error, prepare_out_dir, write_atomic
from procompnav.eval.worker import (
    check_plugins,
    dataset_episodes,
    episode_info,
    episode_seed,
    load_dataset_from_spec,
    make_simulator,
)

__all__ = ["DemoResult", "belief_line", "run_demo"]

logger = logging.getLogger(__name__)

DEMO_DATASET = "prochouse:val_seen"


@dataclass
class DemoResult:
    """What the demo produced: the episode record and the files written."""

    record: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)
    collages: list[Path] = field(default_factory=list)


def belief_line(trace: dict[str, Any], top: int = 3) -> str:
    """A round's belief (``rcj.policy=belief``) for a reader: the likeliest candidates, P(not in pool).

    Example:
        >>> belief_line({"after": {"1": 0.2, "3": 0.7, "out": 0.1}, "gain": 0.52})
        'belief: #3 0.70, #1 0.20 | not in pool 0.10 (question worth 0.52 bits)'
    """
    after = dict(trace.get("after") or {})
    out = float(after.pop("out", 0.0))
    best = sorted(after.items(), key=lambda kv: (-float(kv[1]), int(kv[0])))[:top]
    shown = ", ".join(f"#{cid} {float(p):.2f}" for cid, p in best)
    return (
        f"belief: {shown} | not in pool {out:.2f} (question worth {float(trace.get('gain') or 0):.2f} bits)"
    )


def _maybe(cfg: Any, assignments: dict[str, Any]) -> Any:
    """Apply the assignments whose fields exist in this config (sections evolve independently)."""
    keep = {}
    for key, value in assignments.items():
        section, name = key.split(".", 1)
        if hasattr(getattr(cfg, section, None), name):
            keep[key] = value
    return override(cfg, keep) if keep else cfg


def run_demo(
    cfg: Any,
    out_dir: str | Path,
    *,
    user: Any = "oracle",
    seed: int = 0,
    dataset: Any = DEMO_DATASET,
    episode_id: str | None = None,
    on_event: Callable[[str, dict[str, Any]], None] | None = None,
    gif: bool = True,
    rerun: bool = False,
) -> DemoResult:
    """Run one episode and write ``target.png``, ``record.json``, ``map.png``, ``episode.gif``, collages.

    ``target.png`` is the target object as the VLM user sees it (``user.target_image_*``); its
    path goes to ``on_event("target_image", ...)`` right after ``episode_start``, before the
    first question, with ``user``: the user kind (``user.kind``, or the User object's class name)
    so that a caller can say who answers from it.

    Args:
        cfg: the run config (its agent runs; ``procompnav`` by default).
        out_dir: output directory (created).
        user: ``"oracle"``, ``"human"`` (answers at the terminal), ``"vlm"``, or a User object.
        seed: picks the episode (``seed % len(episodes)``) and seeds it.
        dataset: the dataset spec or object (default ``prochouse:val_seen``).
        episode_id: play this episode instead of the seed's.
        on_event: ``callback(event, payload)`` for live printing (question, answer, decision ...).
        gif: also write the animation.
        rerun: also write ``episode.rrd``, a Rerun recording (needs the ``viz`` extra).

    Raises:
        ConfigError: an unknown episode id or user kind; a plug-in (``module:Name`` user, agent or
        model) that does not import. DatasetError: the dataset cannot load.
        DependencyNotInstalled: ``rerun`` without ``rerun-sdk``. OutputError: ``out_dir`` is
        empty, a file or unwritable, or the disk filled up (checked before the episode runs).
    """
    from procompnav.agents.episode import run_episode
    from procompnav.agents.models import build_models
    from procompnav.eval.episode_viz import FrameRecorder, write_episode_gif
    from procompnav.eval.viz import draw_episode_map, episode_background

    if rerun:  # without the viz extra: stop before anything runs or is written
        from procompnav.eval.recording import require_rerun

        require_rerun()
    user_obj = None
    if isinstance(user, str):
        cfg = _maybe(cfg, {"user.kind": user})
    else:
        user_obj = user
    check_plugins(cfg)  # a plug-in that does not import: its error, nothing written
    out = check_out_dir(out_dir)  # created once the episode can start
    collage_dir = out / "collages"
    cfg = _maybe(cfg, {"agent.write_collages": True, "agent.collage_dir": str(collage_dir)})
    user_kind = str(cfg.user.kind) if user_obj is None else type(user_obj).__name__
    ds = load_dataset_from_spec(dataset, None, None, cfg)
    episodes = dataset_episodes(ds)
    if not episodes:
        raise ConfigError(f"dataset {dataset!r} has no episodes")
    if episode_id is not None:
        chosen = [e for e in episodes if str(e.episode_id) == str(episode_id)]
        if not chosen:
            raise ConfigError(f"episode {episode_id!r} is not in {dataset!r}")
        episode = chosen[0]
    else:
        episode = episodes[seed % len(episodes)]
    models = build_models(cfg)
    # the simulator starts its renderer here: one that cannot start fails before anything is written
    sim = make_simulator(ds, cfg)
    try:
        prepare_out_dir(out)
    except Exception:
        _close(sim)
        raise
    recorder = _recorder(out / "episode.rrd") if rerun else None
    keeper = FrameRecorder()
    ep_seed = episode_seed(seed, str(episode.episode_id))
    files: dict[str, Path] = {}
    target = _write_target_image(sim, episode, cfg, out / "target.png")
    if target is not None:
        files["target"] = target

    def events(event: str, payload: dict[str, Any]) -> None:
        if on_event is None:
            return
        on_event(event, payload)
        if event == "episode_start" and target is not None:  # before the first question
            on_event(
                "target_image",
                {"path": str(target), "category": episode.object_category, "user": user_kind},
            )

    observers: list[Any] = [keeper] if gif else []
    if recorder is not None:
        recorder.start(episode)
        observers.append(recorder)
    progress = _fan_out(events, *(o.on_event for o in observers))
    kwargs: dict[str, Any] = {"seed": ep_seed, "progress": progress}
    if observers:
        kwargs["observer"] = _Observers(observers)
    if user_obj is not None:
        kwargs["user"] = user_obj
    try:
        rec = run_episode(cfg, episode, sim, models, **kwargs)
        record: dict[str, Any] = rec.to_dict()
        record["episode_info"] = episode_info(episode)
        background = _simulator_background(sim)
        if background is None:
            background = episode_background(record, getattr(cfg.sim, "house", None))
    finally:
        _close(sim)
    files["record"] = out / "record.json"
    write_atomic(files["record"], json.dumps(jsonable(record), indent=2, sort_keys=True))
    pictures: list[tuple[str, Path, Callable[[], Path]]] = [
        ("map", out / "map.png", lambda: draw_episode_map(record, out / "map.png", background))
    ]
    if gif:
        pictures.append(
            (
                "gif",
                out / "episode.gif",
                lambda: write_episode_gif(record, out / "episode.gif", keeper.frames, background),
            )
        )
    if recorder is not None:
        pictures.append(("rrd", out / "episode.rrd", lambda: recorder.finish(record)))
    for name, path, write in pictures:
        try:
            files[name] = write()
        except OSError as exc:  # a full disk: one error line, no half-written picture
            path.unlink(missing_ok=True)
            raise output_error(path, exc) from None
    collages = sorted(collage_dir.glob("**/*.png")) if collage_dir.exists() else []
    return DemoResult(record=record, files=files, collages=collages)


def _close(sim: Any) -> None:
    close = getattr(sim, "close", None)
    if callable(close):
        close()


def _write_target_image(sim: Any, episode: Any, cfg: Any, path: Path) -> Path | None:
    """Save the target image the VLM user answers from (``episode.camera_spec``), if there is one."""
    render = getattr(sim, "render_target_image", None)
    if not callable(render) or getattr(episode, "camera_spec", None) is None:
        return None
    from PIL import Image

    try:
        rgb = render(episode, cfg.user.target_image_width, cfg.user.target_image_height)
        Image.fromarray(rgb).save(path)
    except Exception as exc:  # the picture helps a person; the episode runs without it
        logger.warning("the target image could not be written: %s", exc)
        return None
    return path


def _recorder(path: Path) -> Any:
    from procompnav.eval.recording import EpisodeRecorder

    return EpisodeRecorder(path)


@dataclass
class _Observers:
    """Several step observers as one (``agents.base.StepObserver``)."""

    observers: list[Any]

    def on_step(self, state: Any, action: Any, detections: Any) -> None:
        for observer in self.observers:
            observer.on_step(state, action, detections)


def _fan_out(
    *callbacks: Callable[[str, dict[str, Any]], None] | None,
) -> Callable[[str, dict[str, Any]], None]:
    """One progress callback that calls each of ``callbacks`` (``None`` ones skipped)."""
    live = [c for c in callbacks if c is not None]

    def call(event: str, payload: dict[str, Any]) -> None:
        for c in live:
            c(event, payload)

    return call


def _simulator_background(sim: Any) -> Any:
    """The labelled top-down map of the simulator's current house (ProcHouse), if it has one."""
    from procompnav.eval.viz import house_background

    try:
        house = sim.house
    except Exception:  # not ProcHouse, or no scene loaded
        return None
    try:
        return house_background(house)
    except Exception as exc:  # pictures are optional
        logger.info("simulator top-down image failed: %s", exc)
        return None

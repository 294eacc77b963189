"""Per-episode pictures: a top-down map with trajectory, candidates, start and goal, plus the dialogue.

Everything drawn comes from the episode record (trajectory, candidates, dialogue, ``episode_info``);
the background is the simulator's top-down image when one is available (ProcHouse regenerates its
house from the scene id), otherwise plain axes.
"""

from __future__ import annotations

import logging
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.eval.plots import _pyplot, drawn_literally
from procompnav.eval.untrusted import one_line
from procompnav.users.human import short_question

__all__ = [
    "Background",
    "background_from_topdown",
    "draw_episode_map",
    "episode_background",
    "prochouse_background",
]

logger = logging.getLogger(__name__)

TARGET_COLOR = "#2ca02c"
SELECTED_COLOR = "#d62728"
OTHER_COLOR = "#7f7f7f"


@dataclass(frozen=True)
class Background:
    """A top-down image and the world rectangle it covers.

    Attributes:
        image: (H, W, 3) uint8, row 0 at the top (max y).
        extent: (x_min, x_max, y_min, y_max) in metres, world frame (z up).
    """

    image: np.ndarray
    extent: tuple[float, float, float, float]


def background_from_topdown(tdm: Any, image: np.ndarray | None = None) -> Background:
    """A :class:`Background` from a ProcHouse ``TopDownMap`` (its transform; ``image`` replaces its picture)."""
    img = tdm.image if image is None else image
    h, w = img.shape[:2]
    mpp = float(tdm.meters_per_pixel)
    return Background(img, (float(tdm.x0), float(tdm.x0) + w * mpp, float(tdm.y1) - h * mpp, float(tdm.y1)))


def prochouse_background(
    scene_id: str, house_config: Any = None, scenes_dir: str | Path | None = None
) -> Background | None:
    """Regenerate (or load from ``scenes_dir``) a ProcHouse house from its scene id and map it.

    Returns ``None`` for scenes that are not ProcHouse's (e.g. habitat scenes).
    """
    from procompnav.sim.prochouse.generator import generate_house, seed_of_scene
    from procompnav.sim.prochouse.scene_io import load_scene, scene_files
    from procompnav.sim.prochouse.simulator import scene_basename

    name = scene_basename(scene_id)
    if scenes_dir is not None and scene_files(scenes_dir, name)["house"].is_file():
        house = load_scene(scenes_dir, name)
    else:
        seed = seed_of_scene(name)
        if seed is None:
            return None
        house = generate_house(seed, house_config)
    return house_background(house)


def house_background(house: Any) -> Background:
    """The labelled top-down map of a ProcHouse house (room and furniture names) as a background."""
    from procompnav.sim.prochouse.viz import topdown_image

    image, tmap = topdown_image(house, labels=True)
    return background_from_topdown(tmap, image)


def episode_background(
    record: dict[str, Any], house_config: Any = None, scenes_dir: str | Path | None = None
) -> Background | None:
    """The top-down image of the record's scene, or ``None`` if none can be made.

    ProcHouse scenes are regenerated from the seed in their id with ``house_config`` (the run's
    ``sim.house``), or loaded from ``scenes_dir``; any failure is logged and gives ``None``.
    """
    scene_id = str(record.get("scene_id", ""))
    try:
        return prochouse_background(scene_id, house_config, scenes_dir)
    except Exception as exc:  # a missing background must not stop a report or a run, but is visible
        logger.warning(
            "episode %s: no top-down image of scene %s (%s: %s); drawing its map without one",
            record.get("episode_id"),
            scene_id,
            type(exc).__name__,
            exc,
        )
        return None


def _candidate_style(cand: dict[str, Any], selected: Any) -> tuple[str, str]:
    is_sel = selected is not None and cand.get("id") == selected
    if cand.get("is_target"):
        return TARGET_COLOR, "target (selected)" if is_sel else "target"
    if is_sel:
        return SELECTED_COLOR, "selected"
    return OTHER_COLOR, "other candidate"


def _value(x: Any) -> str:
    """A record number for people: "–" where it has none (null / NaN)."""
    return "–" if x is None or (isinstance(x, float) and x != x) else str(x)


def dialogue_lines(record: dict[str, Any], width: int = 48) -> list[str]:
    """The record's header and dialogue as wrapped text lines."""
    head = [
        f"episode {record.get('episode_id')}  ({record.get('split', '')})",
        f"agent {record.get('agent')}  query: {record.get('object_category', '')}",
        f"success {bool(record.get('success'))}  SPL {float(record.get('spl') or 0):.2f}  "
        f"steps {record.get('steps')}",
        f"NQ {_value(record.get('nq'))}  RL {_value(record.get('rl'))}  end: {record.get('termination', '')}",
        "",
    ]
    lines = list(head)
    for turn in record.get("dialogue") or []:
        # the short question a person reads; the record keeps the model's full prompt too
        text = turn.get("question", "")
        if turn.get("attribute"):
            text = short_question(str(record.get("object_category", "object")), str(turn["attribute"]))
        q = f"Q ({turn.get('step', '?')}): {' '.join(str(text).split())}"
        a = f"A: {turn.get('answer', '')}" + (f"  [error: {turn['error']}]" if turn.get("error") else "")
        lines += textwrap.wrap(q, width) + textwrap.wrap(
            a, width, initial_indent="  ", subsequent_indent="  "
        )
    if not record.get("dialogue"):
        lines.append("(no questions asked)")
    if record.get("error"):
        lines += ["", "ERROR:"] + textwrap.wrap(str(record["error"]).splitlines()[0], width)
    return [one_line(line) for line in lines]  # a record's text breaks no line, holds no control


def draw_map_axes(
    ax: Any, record: dict[str, Any], background: Background | None = None, upto: int | None = None
) -> None:
    """Draw the map of one record into matplotlib axes ``ax`` (trajectory up to index ``upto``)."""
    info = record.get("episode_info") or {}
    if background is not None:
        ax.imshow(background.image, extent=background.extent, origin="upper", interpolation="nearest")
    traj = np.asarray(record.get("trajectory") or [], dtype=float).reshape(-1, 3)
    if upto is not None:
        traj = traj[: max(1, upto + 1)]
    if len(traj):
        ax.plot(traj[:, 0], traj[:, 1], "-", color="#1f77b4", lw=1.5, label="trajectory")
        ax.plot(traj[-1, 0], traj[-1, 1], "o", color="#1f77b4", ms=6)
        dx, dy = 0.35 * np.cos(traj[-1, 2]), 0.35 * np.sin(traj[-1, 2])
        ax.arrow(traj[-1, 0], traj[-1, 1], dx, dy, color="#1f77b4", width=0.03, length_includes_head=True)
    start = info.get("start_position")
    if start:
        ax.plot(start[0], start[1], "s", color="black", ms=7, label="start")
    vps = np.asarray(info.get("view_points") or [], dtype=float).reshape(-1, 2)
    if len(vps):
        ax.plot(vps[:, 0], vps[:, 1], ".", color=TARGET_COLOR, ms=3, alpha=0.6, label="goal view points")
    goal = info.get("goal_position")
    if goal:
        ax.plot(goal[0], goal[1], "*", color=TARGET_COLOR, ms=14, mec="black", label="goal")
    dis = np.asarray(info.get("distractors") or [], dtype=float).reshape(-1, 3)
    if len(dis):
        ax.plot(dis[:, 0], dis[:, 1], "^", color="#ff7f0e", ms=8, mec="black", label="distractors")
    seen: set[str] = set()
    for cand in record.get("candidates") or []:
        pos = cand.get("position")
        if not pos:
            continue
        color, kind = _candidate_style(cand, record.get("selected_candidate"))
        ax.plot(
            pos[0], pos[1], "o", mfc="none", mec=color, mew=2.0, ms=12, label=None if kind in seen else kind
        )
        ax.annotate(
            one_line(str(cand.get("id"))),
            (pos[0], pos[1]),
            xytext=(6, 6),
            textcoords="offset points",
            fontsize=7,
        )
        seen.add(kind)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6, loc="best")


@drawn_literally
def draw_episode_map(record: dict[str, Any], path: str | Path, background: Background | None = None) -> Path:
    """Write a PNG: the top-down map (left) and the dialogue as text (right), drawn literally."""
    plt = _pyplot()
    fig, (ax, tx) = plt.subplots(1, 2, figsize=(10.0, 5.0), dpi=110, gridspec_kw={"width_ratios": [3, 2]})
    draw_map_axes(ax, record, background)
    ax.set_title(one_line(f"{record.get('scene_id', '')}: find the {record.get('object_category', '')}"))
    tx.axis("off")
    tx.text(
        0.0, 1.0, "\n".join(dialogue_lines(record)[:40]), va="top", ha="left", family="monospace", fontsize=7
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    plt.close(fig)
    return out

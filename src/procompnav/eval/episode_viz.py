"""An animated GIF of one episode: the top-down map with the agent moving, its camera frame, its own map.

Frames come from a :class:`FrameRecorder` given to ``run_episode`` as its observer (rgb, pose,
the agent's own map and a caption of every step: step, action, current question and answer),
or from a :class:`RecordingSimulator` wrapped around the simulator (rgb and pose only); without
either the animation is rebuilt from the record's trajectory alone (map panel only). Drawn with
Pillow, so it needs no matplotlib figure per frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.eval.untrusted import one_line
from procompnav.eval.viz import OTHER_COLOR, SELECTED_COLOR, TARGET_COLOR, Background

__all__ = ["Frame", "FrameRecorder", "RecordingSimulator", "write_episode_gif"]

PANEL = 320  # pixels per panel side
CAPTION_LINE = 14  # pixels per caption line


@dataclass(frozen=True)
class Frame:
    """One step of the animation.

    Attributes:
        rgb: camera image (H, W, 3) uint8, or ``None``.
        pose: (x, y, yaw) of the agent, metres and radians.
        agent_map: the agent's own map (``Explorer.map_image``, y up), (h, w, 3) uint8, or ``None``.
        caption: text lines shown under the panels (step, action, question, answer).
    """

    rgb: np.ndarray | None
    pose: tuple[float, float, float]
    agent_map: np.ndarray | None = None
    caption: tuple[str, ...] = ()


def _shrink(arr: np.ndarray, max_side: int) -> np.ndarray:
    stride = max(1, int(np.ceil(max(arr.shape[:2]) / max_side)))
    return np.ascontiguousarray(arr[::stride, ::stride, :3])


@dataclass
class FrameRecorder:
    """Keeps every step's frame, the agent's own map and a caption (an ``agents.base.StepObserver``).

    Give it to ``run_episode`` as ``observer`` and :meth:`on_event` as (part of) its ``progress``;
    it only reads the episode state.
    """

    max_side: int = 160  # 500 steps x (160 x 120 frame + 160 x 160 map) x 3 B ~ 67 MB at most
    frames: list[Frame] = field(default_factory=list)
    _question: str = ""
    _answer: str = ""

    def on_step(self, state: Any, action: Any, detections: Any) -> None:
        obs = state.obs
        rgb = None if getattr(obs, "rgb", None) is None else _shrink(np.asarray(obs.rgb), self.max_side)
        pose = (float(obs.pose.x), float(obs.pose.y), float(obs.pose.yaw))
        own = None
        map_image = getattr(state.explorer, "map_image", None)
        if callable(map_image):
            img, _, _ = map_image()
            own = _shrink(np.flipud(np.asarray(img)), self.max_side)
        act = getattr(action, "name", str(action)).lower()
        caption = [f"step {state.step}  {act}  pool {len(state.pool)}"]
        if self._question:
            caption.append(f"Q: {self._question}")
            caption.append(f"A: {self._answer}" if self._answer else "A: ...")
        if state.target is not None:
            caption.append(f"going to candidate {state.target} ({state.termination})")
        self.frames.append(Frame(rgb, pose, own, tuple(caption)))

    def on_event(self, event: str, payload: dict[str, Any]) -> None:
        """Progress events: keep the current question and its answer for the captions."""
        if event == "question":
            self._question, self._answer = " ".join(str(payload.get("question", "")).split()), ""
        elif event == "answer":
            self._answer = str(payload.get("answer", ""))


@dataclass
class RecordingSimulator:
    """Wraps a simulator and keeps a downscaled copy of every observation's rgb and pose.

    Every other attribute (``scene_graph``, ``render_target_image``, ...) is the wrapped
    simulator's, so agents and users see the same simulator.
    """

    simulator: Any
    max_side: int = 160  # keep memory small: 500 steps x 160 px x 120 px x 3 B ~ 29 MB
    frames: list[Frame] = field(default_factory=list)

    def _keep(self, obs: Any) -> Any:
        rgb = getattr(obs, "rgb", None)
        small = None
        if rgb is not None:
            arr = np.asarray(rgb)
            stride = max(1, int(np.ceil(max(arr.shape[:2]) / self.max_side)))
            small = np.ascontiguousarray(arr[::stride, ::stride, :3])
        pose = getattr(obs, "pose", None)
        p = (float(pose.x), float(pose.y), float(pose.yaw)) if pose is not None else (0.0, 0.0, 0.0)
        self.frames.append(Frame(small, p))
        return obs

    def reset(self, episode: Any, seed: int | None = None) -> Any:
        self.frames = []
        return self._keep(self.simulator.reset(episode, seed=seed))

    def step(self, action: Any) -> Any:
        return self._keep(self.simulator.step(action))

    def measure(self) -> Any:
        return self.simulator.measure()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.simulator, name)


def _hex(color: str) -> tuple[int, int, int]:
    return tuple(int(color[i : i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


class _MapCanvas:
    """World (x, y) metres -> panel pixels, with the background pre-scaled once."""

    def __init__(self, record: dict[str, Any], poses: np.ndarray, background: Background | None) -> None:
        from PIL import Image

        info = record.get("episode_info") or {}
        pts = [poses[:, :2]]
        for key in ("view_points",):
            if info.get(key):
                pts.append(np.asarray(info[key], dtype=float).reshape(-1, 2))
        for key in ("goal_position", "start_position"):
            if info.get(key):
                pts.append(np.asarray(info[key], dtype=float)[:2].reshape(1, 2))
        cands = [c["position"][:2] for c in record.get("candidates") or [] if c.get("position")]
        if cands:
            pts.append(np.asarray(cands, dtype=float))
        allp = np.concatenate(pts, axis=0)
        if background is not None:
            x0, x1, y0, y1 = background.extent
        else:
            x0, y0 = allp.min(axis=0) - 1.0
            x1, y1 = allp.max(axis=0) + 1.0
        span = max(x1 - x0, y1 - y0, 1e-3)
        if background is None:
            y1 = y0 + span  # a square world window over everything drawn
        self.x0, self.y1, self.scale = float(x0), float(y1), (PANEL - 1) / span
        if background is not None:
            img = Image.fromarray(np.asarray(background.image, dtype=np.uint8)[..., :3])
            w = max(1, int(round((x1 - x0) * self.scale)))
            h = max(1, int(round((y1 - y0) * self.scale)))
            self.base = Image.new("RGB", (PANEL, PANEL), (255, 255, 255))
            self.base.paste(img.resize((w, h)), (0, 0))
        else:
            self.base = Image.new("RGB", (PANEL, PANEL), (250, 250, 250))
        self.record = record
        self.info = info

    def px(self, x: float, y: float) -> tuple[float, float]:
        return ((x - self.x0) * self.scale, (self.y1 - y) * self.scale)

    def draw(self, poses: np.ndarray) -> Any:
        from PIL import ImageDraw

        img = self.base.copy()
        d = ImageDraw.Draw(img)
        for vp in self.info.get("view_points") or []:
            u, v = self.px(vp[0], vp[1])
            d.point((u, v), fill=_hex(TARGET_COLOR))
        sel = self.record.get("selected_candidate")
        for c in self.record.get("candidates") or []:
            if not c.get("position"):
                continue
            color = (
                TARGET_COLOR
                if c.get("is_target")
                else (SELECTED_COLOR if c.get("id") == sel else OTHER_COLOR)
            )
            u, v = self.px(c["position"][0], c["position"][1])
            d.ellipse((u - 6, v - 6, u + 6, v + 6), outline=_hex(color), width=2)
        if self.info.get("goal_position"):
            u, v = self.px(*self.info["goal_position"][:2])
            d.regular_polygon((u, v, 7), 5, fill=_hex(TARGET_COLOR), outline=(0, 0, 0))
        if len(poses) > 1:
            d.line([self.px(p[0], p[1]) for p in poses], fill=(31, 119, 180), width=2)
        x, y, yaw = poses[-1]
        u, v = self.px(x, y)
        d.ellipse((u - 4, v - 4, u + 4, v + 4), fill=(31, 119, 180))
        d.line((u, v, u + 12 * np.cos(yaw), v - 12 * np.sin(yaw)), fill=(0, 0, 0), width=2)
        return img


def _paste_fit(sheet: Any, img: Any, x0: int) -> None:
    """Scale ``img`` to fill a PANEL x PANEL square at ``x0`` (nearest: frames were stored small)."""
    from PIL import Image

    k = PANEL / max(img.width, img.height)
    img = img.resize((max(1, round(img.width * k)), max(1, round(img.height * k))), Image.Resampling.NEAREST)
    sheet.paste(img, (x0 + (PANEL - img.width) // 2, (PANEL - img.height) // 2))


def _clip(text: str, width: int) -> str:
    """Cut a caption to what the default 6-pixel font fits in ``width`` pixels (one line, no control)."""
    text = one_line(text)
    room = max(8, (width - 12) // 6)
    return text if len(text) <= room else text[: room - 3] + "..."


def write_episode_gif(
    record: dict[str, Any],
    path: str | Path,
    frames: Sequence[Frame] = (),
    background: Background | None = None,
    max_frames: int = 120,
    frame_ms: int = 120,
) -> Path:
    """Write the episode animation as a GIF.

    Args:
        record: the episode record (trajectory, candidates, ``episode_info``).
        path: output ``.gif``.
        frames: recorded steps (:class:`FrameRecorder`, :class:`RecordingSimulator`); empty ->
            rebuilt from ``record["trajectory"]``. Frames with an ``agent_map`` add its panel
            beside the camera's, frames with a ``caption`` a caption strip.
        background: top-down image of the scene, if any.
        max_frames: the animation is subsampled to at most this many frames (file size).
        frame_ms: milliseconds per frame.
    """
    from PIL import Image, ImageDraw

    if frames:
        poses = np.asarray([f.pose for f in frames], dtype=float)
        steps = list(frames)
    else:
        poses = np.asarray(record.get("trajectory") or [(0.0, 0.0, 0.0)], dtype=float).reshape(-1, 3)
        steps = [Frame(None, (float(p[0]), float(p[1]), float(p[2]))) for p in poses]
    canvas = _MapCanvas(record, poses, background)
    idx = np.unique(np.linspace(0, len(poses) - 1, num=min(max_frames, len(poses))).round().astype(int))
    # panels: the top-down map, then the camera and the agent's own map where recorded
    images = [
        kind
        for kind, present in (
            ("rgb", any(f.rgb is not None for f in steps)),
            ("own", any(f.agent_map is not None for f in steps)),
        )
        if present
    ]
    lines = max((len(f.caption) for f in steps), default=0)
    cap_h = CAPTION_LINE * lines + (6 if lines else 0)
    out_frames = []
    for i in idx:
        panel = canvas.draw(poses[: i + 1])
        frame = steps[i]
        if images or cap_h:
            sheet = Image.new("RGB", ((1 + len(images)) * PANEL, PANEL + cap_h), (0, 0, 0))
            sheet.paste(panel, (0, 0))
            for k, kind in enumerate(images, start=1):
                arr = frame.rgb if kind == "rgb" else frame.agent_map
                if arr is not None:
                    _paste_fit(sheet, Image.fromarray(arr), k * PANEL)
            if cap_h:
                draw = ImageDraw.Draw(sheet)
                for j, text in enumerate(frame.caption):
                    draw.text(
                        (6, PANEL + 3 + j * CAPTION_LINE), _clip(text, sheet.width), fill=(255, 255, 255)
                    )
            panel = sheet
        out_frames.append(panel.quantize(colors=128))
    out = Path(path)
    out_frames[0].save(out, save_all=True, append_images=out_frames[1:], duration=frame_ms, loop=0)
    return out

"""An animated GIF of one episode: the top-down map with the agent moving, beside its camera frame.

Frames come from a :class:`RecordingSimulator` wrapped around the simulator during the episode
(rgb and pose of every observation); without them the animation is rebuilt from the record's
trajectory alone (map panel only). Drawn with Pillow, so it needs no matplotlib figure per frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.eval.viz import OTHER_COLOR, SELECTED_COLOR, TARGET_COLOR, Background

__all__ = ["Frame", "RecordingSimulator", "write_episode_gif"]

PANEL = 320  # pixels per panel side


@dataclass(frozen=True)
class Frame:
    """One observation for the animation: camera image (H, W, 3) uint8 or ``None``, pose (x, y, yaw)."""

    rgb: np.ndarray | None
    pose: tuple[float, float, float]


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
        frames: recorded observations; empty -> rebuilt from ``record["trajectory"]``.
        background: top-down image of the scene, if any.
        max_frames: the animation is subsampled to at most this many frames (file size).
        frame_ms: milliseconds per frame.
    """
    from PIL import Image

    if frames:
        poses = np.asarray([f.pose for f in frames], dtype=float)
        rgbs: list[np.ndarray | None] = [f.rgb for f in frames]
    else:
        poses = np.asarray(record.get("trajectory") or [(0.0, 0.0, 0.0)], dtype=float).reshape(-1, 3)
        rgbs = [None] * len(poses)
    canvas = _MapCanvas(record, poses, background)
    idx = np.unique(np.linspace(0, len(poses) - 1, num=min(max_frames, len(poses))).round().astype(int))
    with_cam = any(r is not None for r in rgbs)
    out_frames = []
    for i in idx:
        panel = canvas.draw(poses[: i + 1])
        if with_cam:
            sheet = Image.new("RGB", (2 * PANEL, PANEL), (0, 0, 0))
            sheet.paste(panel, (0, 0))
            rgb = rgbs[i]
            if rgb is not None:
                cam = Image.fromarray(rgb)
                k = PANEL / max(cam.width, cam.height)  # frames were stored downscaled: fill the panel
                cam = cam.resize(
                    (max(1, round(cam.width * k)), max(1, round(cam.height * k))), Image.Resampling.NEAREST
                )
                sheet.paste(cam, (PANEL + (PANEL - cam.width) // 2, (PANEL - cam.height) // 2))
            panel = sheet
        out_frames.append(panel.quantize(colors=128))
    out = Path(path)
    out_frames[0].save(out, save_all=True, append_images=out_frames[1:], duration=frame_ms, loop=0)
    return out

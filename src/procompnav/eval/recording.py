"""Rerun recordings of episodes: what the agent saw, its own map, its pool and why it asked.

One ``.rrd`` file per episode (``procompnav demo --rerun``, ``eval --set eval.write_rrd=true``),
opened with ``procompnav view FILE.rrd``. Everything is logged on the ``step`` timeline (one row
per agent step, the step the action was chosen at); the RCJ rounds, several of which happen within
one step, are also on the ``rcj_round`` timeline (0, 1, ... over the episode).

Entity paths (see :data:`ENTITIES`)::

    world                       z-up world frame (the simulator's)
    world/camera                camera pose (Transform3D) and pinhole (OpenCV axes)
    world/camera/rgb            the RGB frame            world/camera/depth   metric depth (m)
    world/camera/detections     the detector's masks (segmentation, one class per detection)
    world/camera/boxes          the detections' boxes, labelled with score
    world/trajectory            the agent's path so far (3-D, at floor height)
    world/candidates/<id>       each pool candidate's point cloud, coloured by role, with its
                                description: target (ground truth), chosen, other, rejected
    world/rcj/<id>              the same cloud coloured by the last RCJ split: G_c, G_r, out
    map/layers                  the agent's own map: unexplored, free, near obstacle, obstacle,
                                frontier (segmentation with named classes)
    map/value                   the value map (VLFM), viridis, unconfident cells black
    map/trajectory, map/agent   the path and the agent on its own map (map pixels)
    map/plan                    the planned path and its goal on the map
    status                      step, action, exploration mode, pool size, current question
    dialogue                    every question and answer (text log)
    rcj/round                   every RCJ round: G_c, G_r, attribute, scores, question, answer,
                                pruned pool and, with the belief policy, the belief
    stats/pool_size             candidates in the pool
    episode                     the episode (static): ids, query, goal
    outcome                     at the last step: success, termination, SPL, NQ, RL, chosen

``rerun-sdk`` is an optional extra (``pip install "procompnav[viz]"``) and is imported lazily.
A recorder never fails its episode: any logging error is logged once and recording stops.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.errors import EvaluationError, require_package
from procompnav.eval.viz import OTHER_COLOR, SELECTED_COLOR, TARGET_COLOR

__all__ = [
    "ENTITIES",
    "ROLE_COLORS",
    "SPLIT_COLORS",
    "EpisodeRecorder",
    "RecordingSummary",
    "candidate_role",
    "read_recording",
    "recording_name",
    "require_rerun",
    "viewer_command",
]

logger = logging.getLogger(__name__)

STEP = "step"
ROUND = "rcj_round"

# the fixed entity paths (candidates add world/candidates/<id> and world/rcj/<id>)
ENTITIES = (
    "world",
    "world/camera",
    "world/camera/rgb",
    "world/camera/depth",
    "world/camera/detections",
    "world/camera/boxes",
    "world/trajectory",
    "map/layers",
    "map/value",
    "map/trajectory",
    "map/agent",
    "map/plan",
    "status",
    "dialogue",
    "rcj/round",
    "stats/pool_size",
    "episode",
    "outcome",
)

ROLE_COLORS = {
    "target": TARGET_COLOR,  # ground truth: the candidate's majority instance is the goal
    "chosen": SELECTED_COLOR,  # the candidate the agent decided to go to
    "other": OTHER_COLOR,
    "rejected": "#9467bd",  # pruned by an RCJ round (or skipped by AIUTA)
}
SPLIT_COLORS = {"G_c": "#1f77b4", "G_r": "#ff7f0e", "out": "#c7c7c7"}

# map/layers classes: (id, label, colour) as navigation.picture draws them
MAP_CLASSES = (
    (0, "unexplored", (128, 128, 128)),
    (1, "free", (255, 255, 255)),
    (2, "near obstacle", (200, 200, 200)),
    (3, "obstacle", (0, 0, 0)),
    (4, "frontier", (40, 90, 255)),
)
FLUSH_STEPS = 64  # per-step rows buffered before one send per entity (bounds the memory held)
MAX_CLOUD_POINTS = 1500  # per candidate and log call; the pool keeps at most pool.max_points


def _thinned(points: Any) -> np.ndarray:
    """A candidate's points as float32, every k-th one so that at most MAX_CLOUD_POINTS remain."""
    pts = np.asarray(points, dtype=np.float32)
    if len(pts) > MAX_CLOUD_POINTS:
        pts = pts[:: int(np.ceil(len(pts) / MAX_CLOUD_POINTS))]
    return pts


def require_rerun() -> Any:
    """Import ``rerun`` or raise :class:`~procompnav.errors.DependencyNotInstalled` with the pip command."""
    return require_package("rerun", "viz", "episode recordings (.rrd)")


def recording_name(episode_id: str) -> str:
    """The file name of an episode's recording: ``<episode id, path-safe>.rrd``."""
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in episode_id) + ".rrd"


def _blueprint(**time_panel: Any) -> Any:
    """The viewer's default layout: camera | 3-D and the agent's map | why it asked.

    Args:
        time_panel: extra ``rerun.blueprint.TimePanel`` settings (e.g. ``playback_speed``).
    """
    import rerun.blueprint as rrb

    camera = ["world/camera/rgb", "world/camera/detections", "world/camera/boxes"]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(name="camera + detections", origin="world/camera", contents=camera),
                rrb.Spatial2DView(name="depth", origin="world/camera", contents=["world/camera/depth"]),
                rrb.TextDocumentView(name="status", origin="status"),
            ),
            rrb.Vertical(
                rrb.Spatial3DView(
                    name="3-D: pose, path, candidates by role",
                    origin="world",
                    contents=[
                        "+ world/**",
                        "- world/rcj/**",
                        "- world/camera/depth",
                        "- world/camera/detections",
                    ],
                ),
                rrb.Horizontal(
                    rrb.Spatial2DView(name="agent's map", origin="map", contents=["+ map/**", "- map/value"]),
                    rrb.Spatial2DView(
                        name="value map", origin="map", contents=["map/value", "map/agent", "map/trajectory"]
                    ),
                ),
            ),
            rrb.Vertical(
                rrb.TextDocumentView(name="RCJ round", origin="rcj/round"),
                rrb.Spatial3DView(
                    name="last RCJ split: G_c blue, G_r orange",
                    origin="world",
                    contents=["world/rcj/**", "world/trajectory"],
                ),
                rrb.TextLogView(name="dialogue", origin="dialogue"),
                rrb.Tabs(
                    rrb.TextDocumentView(name="outcome", origin="outcome"),
                    rrb.TextDocumentView(name="episode", origin="episode"),
                ),
                rrb.TimeSeriesView(name="pool size", origin="stats"),
            ),
            column_shares=[1, 2, 1.2],
        ),
        rrb.TimePanel(timeline=STEP, **time_panel),
        collapse_panels=True,
    )


def _jpeg(rgb: np.ndarray, quality: int) -> Any:
    """The frame as JPEG bytes (``quality`` 1-100), or a contiguous copy when ``quality`` is 0."""
    arr = np.ascontiguousarray(np.asarray(rgb)[..., :3], dtype=np.uint8)
    if not quality:
        return arr
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(arr).save(out, format="JPEG", quality=int(quality))
    return out.getvalue()


def _rgb(color: str) -> tuple[int, int, int]:
    return (int(color[1:3], 16), int(color[3:5], 16), int(color[5:7], 16))


def candidate_role(cid: int, target_ids: set[int], chosen: int | None, rejected: set[int]) -> str:
    """The role a candidate is drawn with: target > chosen > rejected > other.

    Example:
        >>> candidate_role(2, {2}, 2, set()), candidate_role(3, {2}, 3, set())
        ('target', 'chosen')
    """
    if cid in target_ids:
        return "target"
    if chosen is not None and cid == chosen:
        return "chosen"
    if cid in rejected:
        return "rejected"
    return "other"


_VIRIDIS: np.ndarray | None = None


def _viridis() -> np.ndarray:
    """(256, 3) uint8 viridis lookup table (matplotlib's, computed once)."""
    global _VIRIDIS
    if _VIRIDIS is None:
        from matplotlib import colormaps

        _VIRIDIS = (255 * colormaps["viridis"](np.linspace(0, 1, 256))[:, :3]).astype(np.uint8)
    return _VIRIDIS


@dataclass
class _MapFrame:
    """Crop of the agent's map in image pixels: world -> (u, v), v down, y up."""

    x0: float
    y0: float
    res: float
    height: int

    def px(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        u = (xy[:, 0] - self.x0) / self.res
        v = self.height - (xy[:, 1] - self.y0) / self.res
        return np.stack([u, v], axis=1).astype(np.float32)


@dataclass
class EpisodeRecorder:
    """Writes one episode into a Rerun ``.rrd`` file; an ``agents.base.StepObserver``.

    Pass it as ``observer`` to ``run_episode`` and :meth:`on_event` as (part of) its
    ``progress``; call :meth:`finish` with the record afterwards. It only reads the episode state,
    so the episode's record is the same with or without it.

    Attributes:
        path: the ``.rrd`` file (its folder is created).
        map_every: log the map layers, the value map and the 3-D trajectory every this many
            steps (and at every step with a question, answer, round or decision, and at STOP);
            1 = every step.
        jpeg_quality: JPEG-compress the RGB frames at this quality (1-100; 0 = raw pixels).
        depth_stride: log every n-th depth pixel per axis (depth is smooth; 1 = full size), as
            uint16 millimetres.
    """

    path: Path
    map_every: int = 10
    jpeg_quality: int = 80
    depth_stride: int = 2
    steps_logged: int = 0
    failed: str | None = None
    _rec: Any = None
    _rr: Any = None
    _trajectory: list[tuple[float, float, float]] = field(default_factory=list)
    _detections: dict[int, int] = field(default_factory=dict)  # candidate id -> detections logged
    _roles: dict[int, str] = field(default_factory=dict)
    _rejected: set[int] = field(default_factory=set)
    _chosen: int | None = None
    _question: str = ""
    _answer: str = ""
    _rounds: int = 0
    _step: int = 0
    _events_this_step: bool = False
    _pinhole: tuple[Any, ...] | None = None
    _pool: Any = None
    _had_detections: bool = True  # the first step clears (a step without detections logs nothing)
    _buffer: dict[str, list[Any]] = field(
        default_factory=lambda: {
            k: [] for k in ("step", "translation", "rotation", "rgb", "depth", "pool", "status")
        }
    )

    def __post_init__(self) -> None:
        if self.map_every < 1:
            raise EvaluationError(f"map_every={self.map_every} must be >= 1 step")
        rr = require_rerun()
        self.path = Path(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._rr = rr
        self._rec = rr.RecordingStream("procompnav", recording_id=self.path.stem)
        self._rec.save(str(self.path), default_blueprint=_blueprint())
        self._rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._rec.log(
            "map/layers",
            rr.AnnotationContext([(i, name, color) for i, name, color in MAP_CLASSES]),
            static=True,
        )

    # ------------------------------------------------------------------ the hooks
    def start(self, episode: Any) -> None:
        """Log the episode itself (static): ids, query, the user's instruction and goal."""
        rr = self._rr
        text_goal = getattr(getattr(episode, "text_goal", None), "text", None)
        lines = [
            f"# Episode {episode.episode_id}",
            f"- scene: `{episode.scene_id}`  split: {getattr(episode, 'split', '')}",
            f"- query: find the **{episode.object_category}**",
            f"- goal instance: {episode.goal.object_id}  step limit: {episode.max_steps}",
        ]
        if text_goal:
            lines.append(f"- text goal: {text_goal}")
        self._guard(
            lambda: self._rec.log(
                "episode", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True
            )
        )

    def on_step(self, state: Any, action: Any, detections: Sequence[Any]) -> None:
        """Log this step: frame, depth, masks, pose, trajectory, pool, map (``StepObserver``)."""
        self._guard(lambda: self._log_step(state, action, detections))

    def on_event(self, event: str, payload: dict[str, Any]) -> None:
        """A progress event of the episode: questions, answers, RCJ rounds, decisions."""
        self._guard(lambda: self._log_event(event, payload))

    def finish(self, record: dict[str, Any]) -> Path:
        """Log the outcome and the final candidate roles, close the file, return its path."""
        if self._rec is None:
            return self.path
        rr = self._rr

        def final() -> None:
            self._flush_columns()
            self._rec.set_time(STEP, sequence=max(self._step, 0))
            targets = {int(c["id"]) for c in record.get("candidates") or [] if c.get("is_target")}
            sel = record.get("selected_candidate")
            lines = [
                f"# Outcome: {'success' if record.get('success') else 'failure'}",
                f"- termination: {record.get('termination')}  steps: {record.get('steps')}",
                f"- SPL {float(record.get('spl') or 0):.3f}  distance to goal "
                f"{record.get('distance_to_goal')}",
                f"- NQ {record.get('nq')}  RL {record.get('rl')}  pool {record.get('pool_size')}",
                f"- chosen candidate: {sel}  target candidates: {sorted(targets) or 'none'}",
            ]
            if record.get("error"):
                lines.append(f"- error: `{str(record['error']).splitlines()[0]}`")
            self._rec.log("outcome", rr.TextDocument("\n".join(lines), media_type="text/markdown"))
            for cand in record.get("candidates") or []:
                cid = int(cand["id"])
                role = candidate_role(cid, targets, sel, self._rejected)
                if self._roles.get(cid) != role and cid in self._detections:
                    self._rec.log(
                        f"world/candidates/{cid}",
                        rr.Points3D.from_fields(
                            colors=[_rgb(ROLE_COLORS[role])],
                            labels=[self._label(cid, role, cand.get("description"))],
                        ),
                    )
                    self._roles[cid] = role

        self._guard(final)
        try:
            self._rec.flush()
            self._rec.disconnect()
        except Exception as exc:  # closing is best effort; the file may be short, never the run
            logger.warning("recording %s: closing failed: %s", self.path, exc)
        self._rec = None
        return self.path

    # ------------------------------------------------------------------ internals
    def _guard(self, fn: Callable[[], None]) -> None:
        if self._rec is None or self.failed is not None:
            return
        try:
            fn()
        except Exception as exc:  # a recording must never change or stop the episode
            self.failed = f"{type(exc).__name__}: {exc}"
            logger.warning("recording %s stopped: %s", self.path, self.failed, exc_info=True)

    def _label(self, cid: int, role: str, description: Any) -> str:
        text = " ".join(str(description or "").split())
        return f"#{cid} {role}" + (f": {text[:160]}" if text else "")

    def _log_step(self, state: Any, action: Any, detections: Sequence[Any]) -> None:
        rr, rec = self._rr, self._rec
        obs = state.obs
        step = int(state.step)
        self._step = step
        rec.set_time(STEP, sequence=step)
        # per-step camera data goes into column buffers (one send per entity every FLUSH_STEPS:
        # a log call per row costs ~10x more in rerun's Python layer)
        c2w = np.asarray(obs.camera_to_world, dtype=np.float64)
        h, w = obs.rgb.shape[:2]
        k = obs.intrinsics
        pinhole = (float(k.fx), float(k.fy), float(k.cx), float(k.cy), w, h)
        if pinhole != self._pinhole:
            rec.log(
                "world/camera",
                rr.Pinhole(
                    focal_length=[pinhole[0], pinhole[1]],
                    principal_point=[pinhole[2], pinhole[3]],
                    resolution=[w, h],
                    camera_xyz=rr.ViewCoordinates.RDF,  # OpenCV camera axes (sim/types.py)
                    image_plane_distance=0.4,
                ),
            )
            self._pinhole = pinhole
        buf = self._buffer
        buf["step"].append(step)
        buf["translation"].append(c2w[:3, 3].copy())
        buf["rotation"].append(c2w[:3, :3].copy())
        buf["rgb"].append(_jpeg(obs.rgb, self.jpeg_quality))
        s = self.depth_stride
        depth_mm = np.clip(np.asarray(obs.depth, dtype=np.float32)[::s, ::s] * 1000.0, 0, 65535)
        buf["depth"].append(np.ascontiguousarray(depth_mm.astype(np.uint16)))
        buf["pool"].append(float(len(state.pool)))
        mode = ""
        modes = getattr(getattr(state.explorer, "trace", None), "modes", None)
        if modes:
            mode = str(modes[-1])
        act = getattr(action, "name", str(action)).lower()
        lines = [
            f"step {step}  action: {act}" + (f"  ({mode})" if mode else ""),
            f"pool: {len(state.pool)} candidates",
        ]
        if self._question:
            lines.append(f"question: {self._question}")
            if self._answer:
                lines.append(f"answer: {self._answer}")
        if state.target is not None:
            lines.append(f"going to candidate {state.target} ({state.termination})")
        buf["status"].append("\n".join(lines))
        if len(buf["step"]) >= FLUSH_STEPS:
            self._flush_columns()
        self._log_detections(obs, detections)
        pose = (float(obs.pose.x), float(obs.pose.y), float(obs.pose.yaw))
        self._trajectory.append(pose)
        self._log_pool(state)
        decided = self._events_this_step or getattr(action, "name", "") == "STOP"
        if step % self.map_every == 0 or decided:
            traj = np.asarray(self._trajectory, dtype=np.float32)
            pts3 = np.column_stack([traj[:, :2], np.full(len(traj), 0.05, dtype=np.float32)])
            rec.log("world/trajectory", rr.LineStrips3D([pts3], colors=[(31, 119, 180)], radii=0.03))
            self._log_map(state.explorer, traj)
        self._events_this_step = False
        self.steps_logged += 1

    def _flush_columns(self) -> None:
        """Send the buffered per-step rows (camera pose, frame, depth, status, pool size)."""
        rr, rec, buf = self._rr, self._rec, self._buffer
        n = len(buf["step"])
        if n == 0:
            return
        index = [rr.TimeColumn(STEP, sequence=np.asarray(buf["step"], dtype=np.int64))]
        rec.send_columns(
            "world/camera",
            indexes=index,
            columns=rr.Transform3D.columns(
                translation=np.asarray(buf["translation"]), mat3x3=np.asarray(buf["rotation"])
            ),
        )
        if self.jpeg_quality:
            rgb = rr.EncodedImage.columns(blob=buf["rgb"], media_type=["image/jpeg"] * n)
        else:
            first = buf["rgb"][0]
            fmt = rr.components.ImageFormat(
                width=first.shape[1], height=first.shape[0], color_model="RGB", channel_datatype="U8"
            )
            rgb = rr.Image.columns(buffer=[a.tobytes() for a in buf["rgb"]], format=[fmt] * n)
        rec.send_columns("world/camera/rgb", indexes=index, columns=rgb)
        d0 = buf["depth"][0]
        dfmt = rr.components.ImageFormat(width=d0.shape[1], height=d0.shape[0], channel_datatype="U16")
        rec.send_columns(
            "world/camera/depth",
            indexes=index,
            columns=rr.DepthImage.columns(
                buffer=[d.tobytes() for d in buf["depth"]], format=[dfmt] * n, meter=[1000.0] * n
            ),
        )
        rec.send_columns("status", indexes=index, columns=rr.TextDocument.columns(text=buf["status"]))
        rec.send_columns("stats/pool_size", indexes=index, columns=rr.Scalars.columns(scalars=buf["pool"]))
        for values in buf.values():
            values.clear()

    def _log_detections(self, obs: Any, detections: Sequence[Any]) -> None:
        rr, rec = self._rr, self._rec
        h, w = obs.rgb.shape[:2]
        if not detections:
            if self._had_detections:  # clear once, when the detections stop
                rec.log("world/camera/detections", rr.Clear(recursive=False))
                rec.log("world/camera/boxes", rr.Clear(recursive=False))
            self._had_detections = False
            return
        self._had_detections = True
        seg = np.zeros((h, w), dtype=np.uint8)
        boxes, labels = [], []
        for i, det in enumerate(detections[:255]):
            mask = np.asarray(det.mask, dtype=bool)
            if mask.shape == seg.shape:
                seg[mask] = i + 1
            boxes.append([float(v) for v in det.box])
            labels.append(f"{det.label} {float(det.score):.2f}")
        rec.log("world/camera/detections", rr.SegmentationImage(seg))
        rec.log(
            "world/camera/boxes",
            rr.Boxes2D(
                array=boxes,
                array_format=rr.Box2DFormat.XYXY,
                labels=labels,
                class_ids=list(range(1, len(boxes) + 1)),
            ),
        )

    def _target_ids(self, state: Any) -> set[int]:
        goal = int(state.episode.goal.object_id)
        out = set()
        for cid in state.pool.ids:
            inst = int(getattr(state.pool.get(cid), "instance_id", 0) or 0)
            if inst and inst == goal:
                out.add(int(cid))
        return out

    def _log_pool(self, state: Any) -> None:
        rr, rec = self._rr, self._rec
        pool = state.pool
        self._chosen = state.target
        targets = self._target_ids(state)
        current = set()
        for cid in pool.ids:
            cid = int(cid)
            current.add(cid)
            pc = pool.get(cid)
            n = int(pc.detections)
            role = candidate_role(cid, targets, self._chosen, self._rejected)
            if self._detections.get(cid) == n and self._roles.get(cid) == role:
                continue
            desc = state.descriptions.get(cid) or pc.description
            pts = _thinned(pc.points)
            rec.log(
                f"world/candidates/{cid}",
                rr.Points3D(
                    pts,
                    colors=[_rgb(ROLE_COLORS[role])],
                    radii=0.02,
                    labels=[self._label(cid, role, desc)],
                    show_labels=False,
                ),
            )
            self._detections[cid] = n
            self._roles[cid] = role
        for gone in [c for c in self._detections if c not in current]:  # merged into another
            rec.log(f"world/candidates/{gone}", rr.Clear(recursive=True))
            rec.log(f"world/rcj/{gone}", rr.Clear(recursive=True))
            self._detections.pop(gone)
            self._roles.pop(gone, None)
        self._pool = pool

    def _log_map(self, explorer: Any, traj: np.ndarray) -> None:
        rr, rec = self._rr, self._rec
        gmap = getattr(explorer, "map", None)
        if gmap is None:
            return
        r0, r1, c0, c1 = gmap.crop(4)
        if r1 <= r0 or c1 <= c0:
            return
        explored = gmap.explored[r0:r1, c0:c1]
        layers = np.zeros(explored.shape, dtype=np.uint8)
        layers[explored] = 1
        layers[gmap.inflated[r0:r1, c0:c1] & explored] = 2
        layers[gmap.obstacle[r0:r1, c0:c1]] = 3
        frontiers = getattr(explorer, "_frontiers", None)
        crop = getattr(explorer, "_crop", None)
        if frontiers is not None and crop is not None:
            rr_, cc = np.nonzero(frontiers.labels > 0)
            rr_, cc = rr_ + crop[0] - r0, cc + crop[1] - c0
            ok = (rr_ >= 0) & (rr_ < layers.shape[0]) & (cc >= 0) & (cc < layers.shape[1])
            layers[rr_[ok], cc[ok]] = 4
        rec.log("map/layers", rr.SegmentationImage(np.ascontiguousarray(np.flipud(layers))))
        frame = _MapFrame(
            gmap.origin[0] + c0 * gmap.resolution,
            gmap.origin[1] + r0 * gmap.resolution,
            gmap.resolution,
            r1 - r0,
        )
        vm = getattr(explorer, "value_map", None)
        if vm is not None:
            value = np.asarray(vm.value[r0:r1, c0:c1], dtype=np.float32)
            conf = np.asarray(vm.confidence[r0:r1, c0:c1], dtype=np.float32)
            hi = float(value.max()) if value.size else 0.0
            idx = np.clip(value / hi * 255 if hi > 0 else value * 0, 0, 255).astype(np.uint8)
            img = _viridis()[idx]
            img[conf <= 0] = 0
            rec.log("map/value", rr.Image(np.ascontiguousarray(np.flipud(img))))
        uv = frame.px(traj[:, :2])
        rec.log("map/trajectory", rr.LineStrips2D([uv], colors=[(31, 119, 180)], radii=0.6))
        rec.log("map/agent", rr.Points2D(uv[-1:], colors=[(230, 0, 0)], radii=2.5))
        path = getattr(explorer, "_path", None)
        goal = getattr(explorer, "_target", None)
        if path is not None and len(path) > 1:
            strips = [frame.px(np.asarray(path)[:, :2])]
            rec.log("map/plan", rr.LineStrips2D(strips, colors=[(0, 170, 0)], radii=0.5))
        elif goal is None:
            rec.log("map/plan", rr.Clear(recursive=False))

    def _log_event(self, event: str, payload: dict[str, Any]) -> None:
        rr, rec = self._rr, self._rec
        if event not in ("question", "answer", "rcj_start", "round", "decision", "re_explore", "judged"):
            return
        rec.set_time(STEP, sequence=int(payload.get("step", self._step) or 0))
        self._events_this_step = True
        if event == "question":
            self._question = " ".join(str(payload.get("question", "")).split())
            self._answer = ""
            rec.log("dialogue", rr.TextLog(f"Q [{payload.get('kind', '')}]: {self._question}", level="INFO"))
        elif event == "answer":
            self._answer = str(payload.get("answer", ""))
            err = payload.get("error")
            rec.log(
                "dialogue",
                rr.TextLog(
                    f"A: {self._answer}" + (f"  (error: {err})" if err else ""),
                    level="WARN" if err else "INFO",
                ),
            )
        elif event == "rcj_start":
            self._rejected = set()
            rec.log(
                "dialogue",
                rr.TextLog(f"RCJ run {payload.get('run')}: comparing {payload.get('pool')}", level="DEBUG"),
            )
        elif event == "round":
            self._log_round(payload)
        elif event == "judged":
            if payload.get("action") == "skip":
                self._rejected.add(int(payload["candidate"]))
            rec.log(
                "dialogue",
                rr.TextLog(
                    f"judged candidate {payload.get('candidate')}: {payload.get('action')} (score {payload.get('score')})",
                    level="DEBUG",
                ),
            )
        elif event == "decision":
            self._chosen = payload.get("candidate")
            rec.log(
                "dialogue",
                rr.TextLog(
                    f"decision: candidate {payload.get('candidate')} ({payload.get('termination')})",
                    level="INFO",
                ),
            )
        elif event == "re_explore":
            rec.log(
                "dialogue",
                rr.TextLog(
                    f"no candidate left: exploring again ({payload.get('reason', '')})", level="DEBUG"
                ),
            )

    def _log_round(self, rnd: dict[str, Any]) -> None:
        rr, rec = self._rr, self._rec
        rec.set_time(ROUND, sequence=self._rounds)
        self._rounds += 1
        pool = [int(c) for c in rnd.get("pool") or []]
        g_c = [int(c) for c in (rnd.get("refined_core") or rnd.get("core") or [])]
        g_r = [
            int(c) for c in (rnd.get("refined_remainder") or rnd.get("remainder") or []) if int(c) not in g_c
        ]
        pruned = [int(c) for c in rnd.get("pruned_pool") or []]
        if pruned:
            self._rejected |= set(pool) - set(pruned)
        scores = {int(k): float(v) for k, v in (rnd.get("scores") or {}).items() if v is not None}
        lines = [
            f"## RCJ run {rnd.get('run', 0)}, round {self._rounds - 1} (step {rnd.get('step')})",
            f"- pool U_t: {pool}",
            f"- G_c (core{', refined' if rnd.get('refined_core') else ''}): {g_c}",
            f"- G_r (remainder): {g_r}",
        ]
        if rnd.get("chosen_attribute"):
            lines.append(
                f"- attribute a*: **{rnd['chosen_attribute']}**"
                + (" (fallback)" if rnd.get("fallback_attribute") else "")
            )
        if scores:
            lines.append("- s(d, a*): " + ", ".join(f"{c}: {s:.2f}" for c, s in sorted(scores.items())))
        if rnd.get("question"):
            lines.append(f"- question: {' '.join(str(rnd['question']).split())}")
            lines.append(f"- answer: {rnd.get('answer')}")
        if pruned:
            lines.append(f"- pruned pool U_t+1: {pruned}")
        for key in sorted(k for k in rnd if "belief" in k or "posterior" in k):
            lines.append(f"- {key}: {rnd[key]}")
        if rnd.get("note"):
            lines.append(f"- note: {rnd['note']}")
        rec.log("rcj/round", rr.TextDocument("\n".join(lines), media_type="text/markdown"))
        rec.log(
            "dialogue",
            rr.TextLog(f"round: G_c {g_c} vs G_r {g_r} on {rnd.get('chosen_attribute')!r}", level="DEBUG"),
        )
        pool_obj = getattr(self, "_pool", None)
        for cid in pool:
            if pool_obj is None or cid not in self._detections:
                continue
            side = "G_c" if cid in g_c else ("G_r" if cid in g_r else "out")
            pts = _thinned(pool_obj.get(cid).points)
            score = f" s={scores[cid]:.2f}" if cid in scores else ""
            rec.log(
                f"world/rcj/{cid}",
                rr.Points3D(
                    pts,
                    colors=[_rgb(SPLIT_COLORS[side])],
                    radii=0.025,
                    labels=[f"#{cid} {side}{score}"],
                    show_labels=False,
                ),
            )


def viewer_command(files: Sequence[str | Path], web: bool = False) -> list[str]:
    """The command that opens ``files`` in the Rerun viewer shipped in the ``rerun-sdk`` wheel.

    Raises:
        DependencyNotInstalled: ``rerun-sdk`` is missing.
        EvaluationError: a file does not exist.
    """
    import sys

    require_package("rerun_cli", "viz", "the Rerun viewer")
    missing = [str(f) for f in files if not Path(f).is_file()]
    if missing:
        raise EvaluationError(f"no such recording: {', '.join(missing)}")
    return [sys.executable, "-m", "rerun_cli", *(["--serve-web"] if web else []), *map(str, files)]


@dataclass(frozen=True)
class RecordingSummary:
    """What a ``.rrd`` file holds, read back with ``rerun.chunk.RrdReader``.

    Attributes:
        entities: entity path (without the leading ``/``) -> distinct ``step`` values logged.
        rows: entity path -> rows logged on the timelines (several per step for the dialogue).
        static: entity paths logged as static data.
        timelines: the timelines present.
    """

    entities: dict[str, list[int]]
    rows: dict[str, int]
    static: frozenset[str]
    timelines: frozenset[str]

    def steps(self, entity: str) -> list[int]:
        """The steps at which ``entity`` was logged (ascending)."""
        return self.entities.get(entity, [])


def read_recording(path: str | Path) -> RecordingSummary:
    """Read a ``.rrd`` file back: its entity paths, the steps of each, its timelines.

    Raises:
        DependencyNotInstalled: ``rerun-sdk`` is missing.
        EvaluationError: the file is missing or not a recording.
    """
    require_rerun()
    from rerun.chunk import RrdReader

    p = Path(path)
    if not p.is_file():
        raise EvaluationError(f"no recording at {p}")
    try:
        chunks = RrdReader(p).stream().to_chunks()
    except Exception as exc:  # a corrupt or foreign file
        raise EvaluationError(f"{p} is not a readable Rerun recording: {exc}") from exc
    steps: dict[str, set[int]] = {}
    rows: dict[str, int] = {}
    static: set[str] = set()
    timelines: set[str] = set()
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        if entity.startswith("__"):
            continue
        timelines.update(t for t in chunk.timeline_names if t != "log_time")
        if chunk.is_static:
            static.add(entity)
            continue
        batch = chunk.to_record_batch()
        values = steps.setdefault(entity, set())
        rows[entity] = rows.get(entity, 0) + int(chunk.num_rows)
        if STEP in batch.schema.names:
            values.update(int(v) for v in batch.column(STEP).to_pylist() if v is not None)
    return RecordingSummary(
        {k: sorted(v) for k, v in sorted(steps.items())}, rows, frozenset(static), frozenset(timelines)
    )

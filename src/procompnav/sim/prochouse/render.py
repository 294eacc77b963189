"""Renderers of a ProcHouse house: moderngl on headless EGL (main) and the numpy ray caster (fallback).

Both return, for a camera pose (OpenCV axes) and intrinsics, RGB uint8 with flat Lambert shading,
metric z-depth float32 (0 = no return or beyond ``depth_max``) and instance ids int32 (0 =
structure/background), following the conventions of :mod:`procompnav.sim.types`.
"""

from __future__ import annotations

import logging
import math
import os
from typing import Any

import numpy as np

from procompnav.errors import DependencyNotInstalled, SimulatorError
from procompnav.sim.prochouse.geometry import box_mesh, shade
from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.raycast import raycast_render
from procompnav.sim.types import CameraIntrinsics

__all__ = [
    "EGL_FIX",
    "ModernGLRenderer",
    "RaycastRenderer",
    "camera_to_world",
    "check_renderer",
    "make_renderer",
]

logger = logging.getLogger(__name__)

#: The system packages moderngl's headless EGL path needs (renderer-study.md, recommendation 1).
EGL_FIX = "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri"
_NEAR, _FAR = 0.05, 200.0  # metres; near 5 cm keeps 24-bit depth-buffer precision ~3e-5 m at 5 m

_VS = """
#version 330
uniform mat4 w2c;
uniform vec4 K;
uniform vec2 size;
uniform vec2 nf;
in vec3 in_pos;
in vec3 in_col;
in float in_id;
flat out vec3 v_col;
flat out float v_id;
out float v_z;
void main() {
    vec4 pc = w2c * vec4(in_pos, 1.0);
    float z = pc.z;
    v_z = z;
    v_col = in_col;
    v_id = in_id;
    // OpenCV pinhole straight to clip space; GL row r then equals image row v (no flip needed)
    gl_Position = vec4((2.0 * K.x / size.x) * pc.x + (2.0 * K.z / size.x - 1.0) * z,
                       (2.0 * K.y / size.y) * pc.y + (2.0 * K.w / size.y - 1.0) * z,
                       (nf.y + nf.x) / (nf.y - nf.x) * z - 2.0 * nf.y * nf.x / (nf.y - nf.x),
                       z);
}
"""
_FS = """
#version 330
flat in vec3 v_col;
flat in float v_id;
in float v_z;
layout(location = 0) out vec4 f_col;
layout(location = 1) out vec2 f_zid;
void main() {
    f_col = vec4(v_col, 1.0);
    // linear view z (renderer-study: not the depth buffer) and the id as float (exact below
    // 2^24) share one RG32F target: one read-back instead of two, less fragment output
    f_zid = vec2(v_z, v_id);
}
"""

# The same vertex shader without the colour output: depth and ids only (the colour target is
# most of the fragment writes left once the triangles are set up). Same rasterisation and
# interpolation, so the same depth and ids bit for bit (tests/sim/test_render_deferred.py).
_FS_ZID = """
#version 330
flat in float v_id;
in float v_z;
layout(location = 0) out vec2 f_zid;
void main() {
    f_zid = vec2(v_z, v_id);
}
"""

_CONTEXT: dict[int, object] = {}  # pid -> moderngl context: one per process, created after fork


def camera_to_world(
    position: tuple[float, float, float] | np.ndarray, yaw: float, pitch: float = 0.0
) -> np.ndarray:
    """4x4 camera-to-world matrix with OpenCV axes (x right, y down, z forward).

    Args:
        position: camera centre (x, y, z), world frame (z up).
        yaw: heading in radians, counter-clockwise from +x.
        pitch: radians, positive looks up.
    """
    cp, sp = math.cos(pitch), math.sin(pitch)
    f = (math.cos(yaw) * cp, math.sin(yaw) * cp, sp)
    r = (math.sin(yaw), -math.cos(yaw), 0.0)
    # d = f x r, term by term as np.cross computes it (a product each, then the difference), in
    # Python floats: np.cross's axis handling costs ~0.1 ms per call, once per rendered frame
    d = (f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0])
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = r, d, f, np.asarray(position, dtype=np.float64)
    return m


def _context():
    try:
        import moderngl
    except ImportError as exc:
        raise DependencyNotInstalled(
            'moderngl is missing; install it with: pip install "moderngl>=5.8"'
        ) from exc
    pid = os.getpid()
    ctx = _CONTEXT.get(pid)
    if ctx is None:
        try:
            ctx = moderngl.create_context(standalone=True, backend="egl")
        except Exception as exc:  # glcontext raises plain Exceptions for a missing libEGL / driver
            raise SimulatorError(
                f"cannot create a headless EGL OpenGL context ({exc}). Install Mesa's EGL and software "
                f"driver with: {EGL_FIX} -- or render with the numpy ray caster (about 10x slower): "
                "--set sim.renderer=raycast"
            ) from exc
        logger.info(
            "ProcHouse renderer: moderngl %s, GL_RENDERER=%s, GL_VERSION=%s",
            moderngl.__version__,
            ctx.info.get("GL_RENDERER"),
            ctx.info.get("GL_VERSION"),
        )
        _CONTEXT.clear()
        _CONTEXT[pid] = ctx
    return ctx


class ModernGLRenderer:
    """Rasterise a house with moderngl on headless EGL: RGB, z-depth and ids in one pass (two targets)."""

    def __init__(self, house: House, depth_max: float = 5.0, lp_num_threads: int = 0) -> None:
        if lp_num_threads > 0:
            os.environ["LP_NUM_THREADS"] = str(lp_num_threads)  # read by llvmpipe at context creation
        import moderngl

        self.ctx = _context()
        self.depth_max = depth_max
        pos, nrm, idx = box_mesh(house.boxes)
        cols = shade(np.repeat(house.box_colors, 24, axis=0), nrm).astype(np.float32) / 255.0
        ids = np.repeat(house.box_ids.astype(np.float32), 24)
        verts = np.concatenate([pos.astype(np.float32), cols, ids[:, None]], axis=1)
        self.prog = self.ctx.program(vertex_shader=_VS, fragment_shader=_FS)
        self.vbo = self.ctx.buffer(np.ascontiguousarray(verts, dtype="f4").tobytes())
        self.ibo = self.ctx.buffer(idx.astype("u4").tobytes())
        self.vao = self.ctx.vertex_array(
            self.prog, [(self.vbo, "3f 3f 1f", "in_pos", "in_col", "in_id")], self.ibo
        )
        self.prog_zid = self.ctx.program(vertex_shader=_VS, fragment_shader=_FS_ZID)
        # in_col is unused by that program (optimised out): skip its 12 bytes per vertex
        self.vao_zid = self.ctx.vertex_array(
            self.prog_zid, [(self.vbo, "3f 12x 1f", "in_pos", "in_id")], self.ibo
        )
        self._fbos: dict[tuple[int, int], Any] = {}
        self._fbos_zid: dict[tuple[int, int], Any] = {}
        self._moderngl = moderngl
        self.released = False

    def _fbo(self, w: int, h: int):
        fbo = self._fbos.get((w, h))
        if fbo is None:
            ctx = self.ctx
            fbo = ctx.framebuffer(
                color_attachments=[
                    ctx.renderbuffer((w, h), 4),
                    ctx.renderbuffer((w, h), 2, dtype="f4"),
                ],
                depth_attachment=ctx.depth_renderbuffer((w, h)),
            )
            self._fbos[(w, h)] = fbo
        return fbo

    def _fbo_zid(self, w: int, h: int):
        fbo = self._fbos_zid.get((w, h))
        if fbo is None:
            ctx = self.ctx
            fbo = ctx.framebuffer(
                color_attachments=[ctx.renderbuffer((w, h), 2, dtype="f4")],
                depth_attachment=ctx.depth_renderbuffer((w, h)),
            )
            self._fbos_zid[(w, h)] = fbo
        return fbo

    def _draw(self, fbo: Any, prog: Any, vao: Any, camera_to_world: np.ndarray, K: CameraIntrinsics) -> None:
        if self.released:
            raise SimulatorError(
                "this house's renderer was released (scene cache eviction or close()): an "
                "observation's RGB frame must be read before its simulator moves on to other houses"
            )
        fbo.use()
        self.ctx.enable(self._moderngl.DEPTH_TEST)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        w2c = np.linalg.inv(np.asarray(camera_to_world, dtype=np.float64))
        prog["w2c"].write(w2c.T.astype("f4").tobytes())  # GLSL matrices are column-major
        prog["K"].value = (K.fx, K.fy, K.cx, K.cy)
        prog["size"].value = (float(K.width), float(K.height))
        prog["nf"].value = (_NEAR, _FAR)
        vao.render(self._moderngl.TRIANGLES)

    def _depth_ids(self, zid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        depth = np.empty(zid.shape[:2], dtype=np.float32)
        depth[...] = zid[..., 0]
        depth[depth > np.float32(self.depth_max)] = 0.0  # beyond the sensor range: no return
        # ids are integers below 2^24, stored exactly in float32: the cast is exact
        ids = zid[..., 1].astype(np.int32)
        return depth, ids

    def render_depth_ids(
        self, camera_to_world: np.ndarray, K: CameraIntrinsics
    ) -> tuple[np.ndarray, np.ndarray]:
        """Depth and ids of one frame without its RGB (the same arrays as :meth:`render`'s)."""
        w, h = K.width, K.height
        fbo = self._fbo_zid(w, h)
        self._draw(fbo, self.prog_zid, self.vao_zid, camera_to_world, K)
        zid = np.empty((h, w, 2), dtype=np.float32)
        fbo.read_into(zid, components=2, attachment=0, dtype="f4")
        return self._depth_ids(zid)

    def render(
        self, camera_to_world: np.ndarray, K: CameraIntrinsics
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Render one frame; see the module docstring for the outputs."""
        w, h = K.width, K.height
        fbo = self._fbo(w, h)
        self._draw(fbo, self.prog, self.vao, camera_to_world, K)
        # RGBA reads are ~20x faster than RGB on llvmpipe (no repacking); read into fresh buffers
        rgba = bytearray(w * h * 4)
        fbo.read_into(rgba, components=4, attachment=0)
        src = np.frombuffer(rgba, dtype=np.uint8).reshape(h, w, 4)
        rgb = np.empty((h, w, 3), dtype=np.uint8)
        for c in range(3):  # three strided channel copies: ~5x faster than one (h, w, 3) slice copy
            rgb[..., c] = src[..., c]
        zid = np.empty((h, w, 2), dtype=np.float32)
        fbo.read_into(zid, components=2, attachment=1, dtype="f4")
        depth, ids = self._depth_ids(zid)
        return rgb, depth, ids

    def release(self) -> None:
        """Free the GL objects (the per-process context stays)."""
        if self.released:
            return
        for fbo in (*self._fbos.values(), *self._fbos_zid.values()):
            fbo.release()
        self._fbos.clear()
        self._fbos_zid.clear()
        for obj in (self.vao, self.vao_zid, self.vbo, self.ibo, self.prog, self.prog_zid):
            obj.release()
        self.released = True


class RaycastRenderer:
    """The numpy ray caster behind the renderer interface (no system packages; ~10x slower)."""

    def __init__(self, house: House, depth_max: float = 5.0) -> None:
        self.house = house
        self.depth_max = depth_max

    def render(
        self, camera_to_world: np.ndarray, K: CameraIntrinsics
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Render one frame; see the module docstring for the outputs."""
        h = self.house
        return raycast_render(h.boxes, h.box_ids, h.box_colors, camera_to_world, K, self.depth_max)

    def release(self) -> None:
        """Nothing to free."""


def check_renderer(renderer: str, lp_num_threads: int = 0) -> None:
    """Start what ``renderer`` needs in this process now (moderngl: its EGL context), or fail.

    Called when a simulator is built, so a renderer that cannot start stops a run at worker
    set-up, before any episode is recorded, instead of at the first ``reset()``.

    Raises:
        SimulatorError: moderngl was asked for and no EGL context can be made (the apt fix and
            the ``sim.renderer=raycast`` alternative are in the message). There is no silent
            fall-back: the ray caster renders the same frames about ten times slower.
        DependencyNotInstalled: moderngl is not installed.
    """
    if renderer != "moderngl":
        return
    if lp_num_threads > 0:
        os.environ["LP_NUM_THREADS"] = str(lp_num_threads)  # read by llvmpipe at context creation
    _context()


def make_renderer(house: House, renderer: str = "moderngl", depth_max: float = 5.0, lp_num_threads: int = 0):
    """The renderer named ``renderer`` (``"moderngl"`` or ``"raycast"``) for ``house``.

    Raises:
        SimulatorError: moderngl was asked for and EGL/Mesa is missing (message gives the apt fix).
    """
    if renderer == "moderngl":
        return ModernGLRenderer(house, depth_max, lp_num_threads)
    if renderer == "raycast":
        return RaycastRenderer(house, depth_max)
    raise SimulatorError(f"unknown renderer {renderer!r}; choose 'moderngl' or 'raycast'")

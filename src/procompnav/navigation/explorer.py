"""The Explorer: frontier exploration with the paper's heuristics (App. E) and driving to a chosen candidate."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from procompnav.backends.protocols import ValueScorer
from procompnav.core.embodiment import Embodiment
from procompnav.navigation import driving
from procompnav.navigation.approach import StallRule, approach_target
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.frontier_scores import frontier_scores
from procompnav.navigation.frontiers import FrontierCache, Frontiers
from procompnav.navigation.heuristics import FrontierBlacklist, LoopDetector, RotationTrigger, openness
from procompnav.navigation.maps import GridMap
from procompnav.navigation.picture import draw_map
from procompnav.navigation.planner import GridPlan, approach_goal, plan_from
from procompnav.navigation.value import FrontierSelector, ValueMap
from procompnav.sim.types import Action, AgentPose, Observation

__all__ = ["Coverage", "ExplorationTrace", "Explorer"]

logger = logging.getLogger(__name__)


@dataclass
class ExplorationTrace:
    """Per-step record for visualisation and the episode record."""

    poses: list[tuple[float, float, float]] = field(default_factory=list)  # (x, y, yaw)
    frontier_targets: list[tuple[float, float] | None] = field(default_factory=list)
    loop_scores: list[float] = field(default_factory=list)
    rotations: list[tuple[float, float]] = field(default_factory=list)  # where 360° turns started
    blacklisted: list[tuple[float, float]] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)  # "rotate" | "frontier" | "approach" | "stuck" ...


@dataclass(frozen=True)
class Coverage:
    """How much of the house the agent's own map holds (for stopping rules; no ground truth).

    Attributes:
        explored_m2: area revealed by the fog of war (m²).
        frontier_m: total length of the frontiers left (m; frontier cells times the cell size).
        frontiers: number of frontiers.
    """

    explored_m2: float
    frontier_m: float
    frontiers: int


class Explorer:
    """Frontier exploration with the paper's heuristics, and driving to a chosen candidate.

    Uses only the RGB-D frame, pose, intrinsics and ``camera_to_world`` of each observation (never
    instance ids or a simulator's map). Call :meth:`observe` once per step first, then
    :meth:`explore` or :meth:`approach` for the action.

    Args:
        config: the exploration section.
        body: the embodiment of the simulator it drives (``simulator.embodiment``): its agent
            radius (map inflation, collision marks), forward step and turn angle.
        value_scorer: image-text scorer for the value map, or None for the offline utility.
        rng: for the recovery turns' direction.
    """

    def __init__(
        self,
        config: ExplorationConfig,
        body: Embodiment,
        value_scorer: ValueScorer | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.config = config
        self.body = body
        self.value_scorer = value_scorer
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._loop = LoopDetector(config)
        self._blacklist = FrontierBlacklist(config)
        self._visited = FrontierBlacklist(config)
        self._rotation = RotationTrigger(config)
        self._selector = FrontierSelector(config)
        self.reset("")

    # ------------------------------------------------------------------ episode state
    def reset(self, category: str) -> None:
        """New episode: clear maps, queue the initial 360° turn (App. E / authors' code §3.1)."""
        self.category = category
        self.map: GridMap | None = None
        self.value_map: ValueMap | None = None
        self._trace = ExplorationTrace()
        self._queue: list[tuple[Action, str]] = [(Action.TURN_LEFT, "rotate")] * self.config.initial_turns
        self._pose: AgentPose | None = None
        self._step = 0
        self._last_action: Action | None = None
        self._extract_frontiers = FrontierCache()  # same result while the map crop is unchanged
        # The last frame's frontier inputs (explored and navigable crops, crop corner), extracted
        # on first read: about half the frames are queued turns that never look at them.
        self._frontier_inputs: tuple[np.ndarray, np.ndarray, tuple[int, int]] | None = None
        self._frontiers_now: Frontiers | None = None
        self._frontier_xy_now = np.zeros((0, 2))
        self._plan: GridPlan | None = None
        self._path: np.ndarray | None = None
        self._target: np.ndarray | None = None
        self._plan_step = -(10**9)
        self._plan_version = -1
        self._stall = StallRule()
        self._collisions = driving.CollisionMemory()
        self._collisions_at: dict[tuple[int, int], int] = {}  # collisions per frontier target cell
        self._driving = "explore"  # which of explore()/approach() was called last
        self._loop.reset()
        self._blacklist.reset()
        self._visited.reset()
        self._rotation.reset()
        self._selector.reset()

    @property
    def prompt(self) -> str:
        """The value-map prompt for this episode's category (authors' code §3.2)."""
        return self.config.prompt.format(category=self.category)

    @property
    def trace(self) -> ExplorationTrace:
        return self._trace

    def coverage(self) -> Coverage:
        """Explored area and frontiers left on the map after the last :meth:`observe`."""
        if self.map is None or self._frontiers is None:
            return Coverage(0.0, 0.0, 0)
        res = self.map.resolution
        r0, r1, c0, c1 = self.map.crop(0)
        explored = float(np.count_nonzero(self.map.explored[r0:r1, c0:c1])) * res * res
        return Coverage(explored, float(self._frontiers.sizes.sum()) * res, len(self._frontiers))

    @property
    def pose(self) -> AgentPose | None:
        """The pose of the last observation."""
        return self._pose

    # ------------------------------------------------------------------ sensing
    def observe(self, observation: Observation, last_action: Action | None = None) -> None:
        """Update obstacle/explored maps (and value map) from this frame. Call once per step, first.

        Args:
            observation: the frame after the last action.
            last_action: the action that led to it, if it was not returned by this explorer
                (drives the loop detector's update-on-forward rule, authors' code §3.6).
        """
        cfg = self.config
        pose = observation.pose
        if self.map is None:
            self.map = GridMap(cfg, (pose.x, pose.y), self.body.agent_radius)
            self._rotation.reset((pose.x, pose.y))
            self._loop.reset(pose.xy)
            if self.value_scorer is not None:
                self.value_map = ValueMap(self.map.size, cfg)
        action = last_action if last_action is not None else self._last_action
        self._pose, self._step = pose, observation.step
        if observation.collided:
            self._mark_collision(pose)
            if cfg.collision_blacklist and self._target is not None and self._driving == "explore":
                # Repeated collisions on the way to one frontier (furniture tops below the view):
                # give that frontier up for a while, like a loop (an addition to App. E.1).
                cell = self._blacklist.cell_of(self._target)
                self._collisions_at[cell] = self._collisions_at.get(cell, 0) + 1
                if self._collisions_at[cell] >= cfg.collision_blacklist:
                    self._visited.add(self._target, observation.step, cfg.blacklist_steps)
                    self._collisions_at[cell] = 0
                    self._target = None
        self.map.update(observation.depth, observation.intrinsics, observation.camera_to_world)
        self.map.mark_explored_disk((pose.x, pose.y), self.body.agent_radius)
        if self.value_map is not None and self.value_scorer is not None:
            score = float(self.value_scorer.score(observation.rgb, self.category))
            rows, cols, ang = self.map.last_visible
            self.value_map.update(rows, cols, ang, self.map.last_half_fov, score)
        if action == Action.MOVE_FORWARD:
            self._loop.update(pose.xy)
        r0, r1, c0, c1 = self.map.crop(2)
        self._crop = (r0, c0)
        # this frame's crops, copied: the frontiers are extracted from them when first read
        self._frontier_inputs = (
            self.map.explored[r0:r1, c0:c1].copy(),
            ~self.map.inflated[r0:r1, c0:c1],
            (r0, c0),
        )
        self._trace.poses.append((pose.x, pose.y, pose.yaw))
        self._trace.loop_scores.append(self._loop.loop)

    def _resolve_frontiers(self) -> None:
        """Extract the last observed frame's frontiers if nothing has read them yet."""
        if self._frontier_inputs is None:
            return
        assert self.map is not None
        explored, navigable, (r0, c0) = self._frontier_inputs
        self._frontier_inputs = None
        cfg = self.config
        res2 = cfg.map_resolution**2
        self._frontiers_now = self._extract_frontiers(
            explored, navigable, cfg.frontier_min_area / res2, cfg.frontier_min_length / cfg.map_resolution
        )
        cells = self._frontiers_now.waypoints + np.array([r0, c0])
        self._frontier_xy_now = self.map.cell_to_world(cells) if len(cells) else np.zeros((0, 2))

    @property
    def _frontiers(self) -> Frontiers | None:
        """The frontiers of the map after the last :meth:`observe` (None before the first)."""
        self._resolve_frontiers()
        return self._frontiers_now

    @property
    def _frontier_xy(self) -> np.ndarray:
        """(K, 2) world waypoints of :attr:`_frontiers`."""
        self._resolve_frontiers()
        return self._frontier_xy_now

    def _mark_collision(self, pose: AgentPose) -> None:
        """Blocked forward move: mark the cell just ahead as an obstacle, back off by turning."""
        assert self.map is not None
        cfg = self.config
        self._collisions.mark(self.map, self.body, pose)
        turn = Action.TURN_LEFT if self.rng.random() < 0.5 else Action.TURN_RIGHT
        self._queue = [(turn, "recover")] * cfg.recovery_turns + self._queue
        self._path = None

    # ------------------------------------------------------------------ exploration
    def _emit(self, action: Action | None, mode: str, target: np.ndarray | None = None) -> Action | None:
        self._last_action = action
        self._trace.modes.append(mode)
        self._trace.frontier_targets.append(None if target is None else (float(target[0]), float(target[1])))
        return action

    def _act(self, action: Action, mode: str, target: np.ndarray | None = None) -> Action:
        self._emit(action, mode, target)
        return action

    def _path_blocked(self) -> bool:
        assert self.map is not None
        return driving.path_blocked(self.map, self._path)

    def _frontier_scores(self, plan: GridPlan) -> tuple[np.ndarray, np.ndarray]:
        assert self._frontiers is not None
        xy = self._frontier_xy
        dist = plan.distances(xy)
        bad = self._blacklist.mask(xy, self._step) | self._visited.mask(xy, self._step)
        return frontier_scores(self._frontiers, self._crop, dist, self.value_map, bad, self.config), dist

    def _select_frontier(self) -> None:
        assert self.map is not None and self._pose is not None
        cfg = self.config
        self._plan = plan_from(
            self.map,
            (self._pose.x, self._pose.y),
            cfg.planner_downsample,
            cfg.unknown_traversable,
            clearance=cfg.clearance,
            clearance_penalty=cfg.clearance_penalty,
            unseen_penalty=cfg.unseen_penalty,
        )
        self._plan_step, self._plan_version = self._step, self.map.version
        self._target, self._path = None, None
        if len(self._frontier_xy) == 0:
            self._selector.reset()
            return
        values, dist = self._frontier_scores(self._plan)
        if not np.isfinite(dist).any() and self._collisions.bumps:
            # Collision marks can wall the agent in (e.g. between two tables whose tops it cannot
            # see): forget them once before declaring exploration exhausted.
            logger.debug(
                "no reachable frontier at step %d: clearing %d collision marks",
                self._step,
                len(self._collisions.bumps),
            )
            self._collisions.forget(self.map)
            self._select_frontier()
            return
        i = self._selector.choose(self._frontier_xy, values, dist)
        if i is None:
            return
        self._target = self._frontier_xy[i].copy()
        self._path = self._plan.path_to(self._target)

    def explore(self) -> Action | None:
        """Next exploration action, or None when exploration is exhausted (no reachable frontier)."""
        if self.map is None or self._pose is None:
            raise RuntimeError("Explorer.observe() must be called before explore()")
        cfg = self.config
        pose = self._pose
        self._driving = "explore"
        if self._queue:
            queued = self._pop_queue()
            if queued is not None:
                return queued
        vanished = self._target is not None and (
            len(self._frontier_xy) == 0
            or float(np.min(np.hypot(*(self._frontier_xy - self._target).T))) > cfg.frontier_stick_radius
        )
        if (
            self._target is None
            or vanished
            or self._step - self._plan_step >= cfg.replan_period
            or (self.map.version != self._plan_version and self._path_blocked())
        ):
            self._select_frontier()
        for _ in range(3):  # reached or looping targets are blacklisted, then choose again
            if self._target is None or self._path is None:
                break
            if math.hypot(self._target[0] - pose.x, self._target[1] - pose.y) <= cfg.waypoint_tolerance:
                self._visited.add(self._target, self._step, cfg.blacklist_steps)
            elif self._loop.count_step(self._blacklist.cell_of(self._target)):
                self._blacklist.add(self._target, self._step)
                self._trace.blacklisted.append((float(self._target[0]), float(self._target[1])))
                logger.debug("loop detected at step %d, blacklisting %s", self._step, self._target)
            else:
                break
            self._selector.reset()
            self._select_frontier()
        # Line-of-sight rotation, checked after the frontier choice (authors' code §3.8).
        xy = (pose.x, pose.y)
        if cfg.rotation_turns > 0 and self._rotation.far_enough(xy):
            occ = self.map.obstacle if cfg.rotation_occupancy == "obstacles" else self.map.inflated
            r0, r1, c0, c1 = self.map.crop(2)
            cell = self.map.world_to_cell(np.asarray(xy))
            o = openness(
                occ[r0:r1, c0:c1],
                (int(cell[0]) - r0, int(cell[1]) - c0),
                cfg.map_resolution,
                cfg.rotation_bins,
                cfg.rotation_range,
            )
            if self._rotation.should_rotate(xy, o):
                self._trace.rotations.append(xy)
                self._queue = [(Action.TURN_LEFT, "rotate")] * (cfg.rotation_turns - 1)
                return self._emit(Action.TURN_LEFT, "rotate", self._target)
        if self._target is None or self._path is None:
            return self._emit(None, "exhausted")
        return self._drive(pose, "frontier")

    def _forward_clear(self, pose: AgentPose, heading: float) -> bool:
        """Whether a forward step along ``heading`` (rad) is clear on the agent's own map (:func:`forward_clear`)."""
        assert self.map is not None
        return driving.forward_clear(
            self.map, self.config, self.body, self._collisions.blocked_moves, pose, heading
        )

    def _drive(self, pose: AgentPose, mode: str) -> Action:
        """Follow the current path; swerve to the nearest free heading if the step ahead is blocked."""
        assert self._path is not None
        self._path = driving.trim_path(self._path, pose)
        assert self._path is not None
        s = driving.steer(
            pose, self._path, self.config, self.body, lambda heading: self._forward_clear(pose, heading)
        )
        if not s.avoiding:
            return self._act(s.action, mode, self._target)
        self._queue = list(s.queued) + self._queue
        return self._act(s.action, "avoid", self._target)

    def _pop_queue(self) -> Action | None:
        """Emit the next queued action (a queued forward step is dropped if it became blocked)."""
        pose = self._pose
        assert pose is not None
        queued = driving.next_queued(
            self._queue, self.config, lambda h: self._forward_clear(pose, h), pose.yaw
        )
        return None if queued is None else self._emit(*queued)

    # ------------------------------------------------------------------ approach
    def approach(self, target_points: np.ndarray) -> Action:
        """Next action to reach a navigable point near the candidate; STOP when close enough.

        The candidate is given by its world points ``target_points`` (N, 3) (or (N, 2)).
        Action.STOP comes once within the stop radius of the object (or by the stall rule).

        ``approach="paper"``: the goal is the reachable cell with the shortest path among the
        cells within ``approach.stop_radius`` of the object's points (the nearest reachable cell to
        the object if there is none); STOP when the agent is within it of the nearest point.
        ``"reference"``: the goal is the points' centroid (authors' code §3.10), STOP within
        ``approach.stop_radius`` of it. Both also STOP when the distance has not decreased by more
        than ``stall_epsilon`` for ``stall_steps`` calls, or when the goal cell is reached.
        """
        if self.map is None or self._pose is None:
            raise RuntimeError("Explorer.observe() must be called before approach()")
        cfg = self.config
        pose = self._pose
        self._driving = "approach"
        target = approach_target(target_points, pose, cfg)
        pts = target.points
        if self._stall.retarget(target.key):
            self._path = None
        if target.distance < target.radius:
            return self._act(Action.STOP, "approach")
        blocked = self.map.version != self._plan_version and self._path_blocked()
        if self._path is None or blocked or self._step - self._plan_step >= cfg.replan_period:
            self._plan_approach(pts)
            if blocked:  # a detour may be longer: progress is judged afresh
                self._stall.restart()
        if self._path is None or self._target is None:
            return self._act(Action.STOP, "stuck")
        # Stall rule (authors' code §3.10). The paper mode measures progress along the planned path
        # (a detour around a wall moves away from the object); the reference mode by distance.
        progress = target.distance if cfg.approach.name == "reference" else self._remaining_path(pose)
        if self._stall.stalled(progress, cfg):
            return self._act(Action.STOP, "stuck")
        if (
            math.hypot(self._target[0] - pose.x, self._target[1] - pose.y)
            <= cfg.map_resolution * cfg.planner_downsample
        ):
            # At the goal cell but still outside the radius: nothing closer is reachable.
            return self._act(Action.STOP, "approach")
        # A pending exploration rotation is dropped when approaching; recovery and swerves are kept.
        self._queue = [q for q in self._queue if q[1] in ("recover", "avoid")]
        if self._queue:
            queued = self._pop_queue()
            if queued is not None:
                return queued
        return self._drive(pose, "approach")

    def _remaining_path(self, pose: AgentPose) -> float:
        """Length (m) of the rest of the current path from the agent."""
        self._path = driving.trim_path(self._path, pose)
        assert self._path is not None
        return driving.remaining_path(self._path, pose)

    def _plan_approach(self, pts: np.ndarray) -> None:
        assert self.map is not None and self._pose is not None
        cfg = self.config
        plan = plan_from(
            self.map,
            (self._pose.x, self._pose.y),
            cfg.planner_downsample,
            cfg.unknown_traversable,
            include_xy=pts,
            clearance=cfg.clearance,
            clearance_penalty=cfg.clearance_penalty,
            unseen_penalty=cfg.unseen_penalty,
        )
        self._plan, self._plan_step, self._plan_version = plan, self._step, self.map.version
        self._path, self._target = None, None
        reach = np.isfinite(plan.dist)
        if reach.sum() <= 1 and self._collisions.bumps:  # walled in by collision marks: forget them once
            self._collisions.forget(self.map)
            self._plan_approach(pts)
            return
        goal = approach_goal(plan, pts, cfg)
        if goal is None:
            return
        self._target = goal
        self._path = plan.path_to(goal, snap=0.0)

    # ------------------------------------------------------------------ pictures
    def map_image(self) -> tuple[np.ndarray, tuple[float, float], float]:
        """Picture of the agent's own map: (H, W, 3) uint8 image, world (x0, y0) of pixel (0, 0), m/pixel.

        For per-episode pictures (free/obstacle/unexplored/frontiers).
        The picture covers the touched area; row index grows with y (``np.flipud`` shows y up).
        Colours: unexplored grey, explored free white, within the agent radius of an obstacle
        light grey, obstacles black, frontier cells blue, current path green, target magenta,
        agent red.
        """
        if self.map is None:
            return np.zeros((1, 1, 3), dtype=np.uint8), (0.0, 0.0), self.config.map_resolution
        labels = None if self._frontiers is None else (self._frontiers.labels > 0, self._crop)
        pose = None if self._pose is None else (self._pose.x, self._pose.y)
        return draw_map(self.map, labels, self._path, self._target, pose)

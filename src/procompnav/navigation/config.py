"""Configuration: Exploration and navigation (paper App. E; VLFM)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav.cfg import check_choice, check_positive, check_range
from procompnav.errors import ConfigError

__all__ = ["ExplorationConfig"]


@dataclass(frozen=True)
class ExplorationConfig:
    """Exploration and navigation (paper App. E; VLFM). Owner: the navigation package.

    Distances in metres, angles in degrees, durations in steps. Where the authors' code differs
    from the paper, the paper is the default and the code's behaviour is an option (reference
    §3, §8.11-8.12).
    """

    # --- maps (navigation/maps.py) ---
    # 0.05 m cells: finer than the reference's 1/30 m would cost time, coarser loses 0.8 m doors.
    map_resolution: float = 0.05
    # Fixed square extent centred on the episode start: 40 m covers a 250 m² ProcHouse (DESIGN.md)
    # from any start; the reference uses 1500 px at 30 px/m = 50 m (authors' code §3.3).
    map_extent: float = 40.0
    # Obstacle height band above the floor (z = 0). The reference's 0.61-0.88 m is relative to
    # habitat's camera (authors' code §3.3). Above the floor: 0.05 m skips rugs (ProcHouse rugs are
    # <= 0.02 m) and a few cm of floor noise (raise it to ~0.1 m on noisy scans), yet keeps low
    # furniture; 1.50 m is the agent height 1.41 m (authors' code §3.11) plus a margin, so things
    # above the agent (shelves, lamps) do not block.
    obstacle_min_height: float = 0.05
    obstacle_max_height: float = 1.50
    # The agent's radius (obstacle dilation), forward step and turn angle are not set here: the
    # explorer reads them from the simulator's embodiment (``sim.agent_radius``, ...), so the two
    # always agree (see MOVED below).
    # Extra clearance (m) beyond the agent radius kept from mapped obstacle cells, by the planner's
    # dilation and by the forward-step check. None = half a map cell (0.025 m at 0.05 m cells):
    # a mapped cell centre can be that far from the surface it stands for.
    obstacle_margin: float | None = None
    # Depth range used for mapping: habitat's depth sensor is 0-5 m (authors' code §3.11).
    max_depth: float = 5.0
    min_depth: float = 0.1  # returns closer than this are ignored (habitat's depth sensor min is 0)
    # Depth 0 ("no return") means nothing within the sensor range: ProcHouse reads 0 beyond its
    # 5 m depth_max, and with the paper's 30° FOV the floor is only seen beyond ~4.9 m, so a wall
    # farther than 5 m gives whole columns of zeros. True: such columns are free up to max_depth
    # (for the fog of war only; zeros never make obstacles), as VLFM does when it fills zeros with
    # the maximum depth. False: zeros are ignored (a sensor with holes).
    no_return_as_free: bool = True
    # Use every n-th depth pixel in both axes (speed; 4 on 256x256 = 4096 points).
    depth_stride: int = 4

    # --- frontiers (navigation/frontiers.py) ---
    # Unexplored pockets smaller than this are absorbed: 0.5 m² (authors' code §3.3).
    frontier_min_area: float = 0.5
    # Frontier segments shorter than this (metres of boundary) are dropped.
    frontier_min_length: float = 0.25

    # --- value map (navigation/value.py, VLFM; authors' code §3.2) ---
    prompt: str = "Seems like there is a {category} ahead."  # authors' code §3.2 / §7
    value_min_confidence: float = 0.25  # cos² confidence rescaled to [0.25, 1] (authors' code §3.2)
    value_decision_threshold: float = 0.35  # authors' code §3.2
    # False: confidence-weighted average fusion (authors' code §3.2, use_max_confidence=False).
    value_use_max_confidence: bool = False
    frontier_value_radius: float = 0.5  # frontier value = max within 0.5 m (authors' code §3.4)
    frontier_stickiness: float = 0.01  # keep the previous frontier if value + 0.01 > previous (§3.4)
    frontier_stick_radius: float = 0.5  # "exact or within 0.5 m" (authors' code §3.4)
    # Offline utility without a scorer: unexplored area within this radius / (path length + offset).
    utility_gain_radius: float = 1.5
    utility_distance_offset: float = 1.0

    # --- loop detection and frontier escape (paper App. E.1) ---
    loop_alpha: float = 0.02  # EMA rate α (authors' code §3.6 / §7)
    loop_threshold: float = 0.9  # loop_t ≥ 0.9 (paper App. E.1)
    loop_count: int = 5  # for 5 consecutive steps (paper App. E.1)
    loop_cell: float = 0.5  # blacklist grid cell (authors' code §7)
    loop_epsilon: float = 1e-6  # guards s_t = 0 (authors' code §3.6)
    # Paper: "temporarily" blacklist; the duration is not given, 50 steps = 10 % of a CoIN episode.
    blacklist_steps: int = 50
    blacklist_permanent: bool = False  # the reference's permanent blacklist (§3.7, §8.11)
    # "paper": count consecutive steps with loop ≥ threshold; "reference": also require the same
    # target cell and a non-decreasing loop, and lock until loop drops (authors' code §3.7).
    loop_count_rule: str = "paper"

    # --- line-of-sight rotation (paper App. E.2) ---
    rotation_openness: float = 0.1  # openness ≥ 0.1 (paper App. E.2)
    rotation_strict: bool = False  # True: openness > 0.1 as the reference (§3.8)
    rotation_radius: float = 1.0  # ≥ 1.0 m from the previous rotation point (paper App. E.2)
    # "any": at least rotation_radius from every previous rotation point (authors' code §3.8); the
    # paper's "the previous rotation point" reads either way, and "any" serves its stated aim of
    # avoiding redundant rotations (no re-spins when passing through visited places; on three
    # ProcHouse houses coverage in 500 steps was equal or higher). "previous": only the last one.
    rotation_radius_rule: str = "any"
    rotation_turns: int = 12  # 12 × 30° = 360° (authors' code §3.8)
    rotation_bins: int = 360  # 1° bins (paper App. E.2)
    # A bin is occluded if an obstacle lies in its direction within this range (metres); 0 = no
    # limit, the paper's "the ray in that direction intersects an obstacle" (and the reference).
    # A limit (e.g. the 5 m depth range) makes more places "open" and spins more often.
    rotation_range: float = 0.0
    # "obstacles": raw obstacle cells (paper); "non_navigable": dilated map as the reference (§3.8).
    rotation_occupancy: str = "obstacles"
    initial_turns: int = 12  # 12 × TURN_LEFT at the start (authors' code §3.1)

    # --- planner (navigation/planner.py) ---
    replan_period: int = 4  # replan at least every k steps, and whenever the path is blocked
    planner_downsample: int = 2  # plan on 2×2 blocks (0.10 m) to keep Dijkstra within budget
    unknown_traversable: bool = True  # optimistic planning through unexplored cells
    # Paths keep off walls where there is room: blocks within 0.2 m of the inflated obstacles cost
    # 3x, so a 15° heading error on a 0.25 m step (6.5 cm sideways) does not clip a door frame.
    clearance: float = 0.2
    clearance_penalty: float = 2.0
    # Floor never actually in view (closer than the camera's lowest ray, or unexplored) costs
    # this much extra: low furniture near the agent is below a horizontal camera's view.
    unseen_penalty: float = 1.0
    # Before a forward step, the 0.25 m segment must keep agent_radius + half a cell from obstacle
    # cells of the map (or not get closer if already nearer); otherwise the agent turns to the
    # nearest free heading first.
    safe_forward: bool = True
    lookahead: float = 0.5  # look-ahead point on the path (metres)
    waypoint_tolerance: float = 0.3  # a frontier waypoint counts as reached within this distance
    recovery_turns: int = 2  # turns after a collision before replanning
    # Not in the paper: after this many collisions on the way to one frontier (cell of loop_cell),
    # that frontier is set aside for blacklist_steps, as a loop would be (App. E.1's escape).
    # 0 = off (default): on 20 ProcHouse houses, 3 lowered coverage 0.920 -> 0.904.
    collision_blacklist: int = 0

    # --- approach (driving to a chosen candidate) ---
    # "paper": drive to the nearest reachable free cell within stop_radius of the object's points
    # and STOP within stop_radius of the nearest point; "reference": goal = centroid, STOP within
    # 0.75 m of it or by the stall rule (authors' code §3.10, §8.12).
    approach_mode: str = "paper"
    # 0.8 m of the nearest object point: inside the 1.0 m success distance to a view point
    # (authors' code §3.12) with 0.2 m to spare.
    stop_radius: float = 0.8
    reference_stop_radius: float = 0.75  # authors' code §3.10
    stall_steps: int = 20  # authors' code §3.10
    stall_epsilon: float = 0.02  # authors' code §3.10

    #: Fields that moved to the simulator's embodiment (old name -> where to set it now).
    MOVED: ClassVar[dict[str, str]] = {
        name: f"sim.{name} (ProcHouse) or sim.habitat.{hab} (habitat): the explorer reads the "
        "simulator's embodiment; for more clearance from obstacles set exploration.obstacle_margin"
        for name, hab in (
            ("agent_radius", "agent_radius"),
            ("forward_step", "forward_step"),
            ("turn_angle", "turn_angle_deg"),
        )
    }

    @property
    def clearance_margin(self) -> float:
        """``obstacle_margin`` in metres, half a map cell when it is None."""
        return 0.5 * self.map_resolution if self.obstacle_margin is None else self.obstacle_margin

    def __post_init__(self) -> None:
        check_range("exploration.map_resolution", self.map_resolution, 0.01, 0.5)
        check_range("exploration.map_extent", self.map_extent, 2.0, 500.0)
        check_range("exploration.obstacle_min_height", self.obstacle_min_height, 0.0, 3.0)
        check_range("exploration.obstacle_max_height", self.obstacle_max_height, 0.0, 5.0)
        if self.obstacle_max_height <= self.obstacle_min_height:
            raise ConfigError(
                f"exploration.obstacle_max_height={self.obstacle_max_height} must exceed "
                f"obstacle_min_height={self.obstacle_min_height}"
            )
        if self.obstacle_margin is not None:
            check_range("exploration.obstacle_margin", self.obstacle_margin, 0.0, 0.5)
        check_positive("exploration.max_depth", self.max_depth)
        check_range("exploration.min_depth", self.min_depth, 0.0, self.max_depth)
        check_range("exploration.depth_stride", self.depth_stride, 1, 64)
        check_range("exploration.frontier_min_area", self.frontier_min_area, 0.0, None)
        check_range("exploration.frontier_min_length", self.frontier_min_length, 0.0, None)
        if "{category}" not in self.prompt:
            raise ConfigError(f"exploration.prompt={self.prompt!r} must contain '{{category}}'")
        check_range("exploration.value_min_confidence", self.value_min_confidence, 0.0, 1.0)
        check_range("exploration.value_decision_threshold", self.value_decision_threshold, 0.0, 1.0)
        check_range("exploration.frontier_value_radius", self.frontier_value_radius, 0.0, 10.0)
        check_range("exploration.frontier_stickiness", self.frontier_stickiness, 0.0, None)
        check_range("exploration.frontier_stick_radius", self.frontier_stick_radius, 0.0, 10.0)
        check_positive("exploration.utility_gain_radius", self.utility_gain_radius)
        check_positive("exploration.utility_distance_offset", self.utility_distance_offset)
        check_range("exploration.loop_alpha", self.loop_alpha, 1e-6, 1.0)
        check_range("exploration.loop_threshold", self.loop_threshold, 0.0, 1.0)
        check_range("exploration.loop_count", self.loop_count, 1, None)
        check_positive("exploration.loop_cell", self.loop_cell)
        check_positive("exploration.loop_epsilon", self.loop_epsilon)
        check_range("exploration.blacklist_steps", self.blacklist_steps, 1, None)
        check_choice("exploration.loop_count_rule", self.loop_count_rule, ("paper", "reference"))
        check_range("exploration.rotation_openness", self.rotation_openness, 0.0, 1.0)
        check_range("exploration.rotation_radius", self.rotation_radius, 0.0, None)
        check_choice("exploration.rotation_radius_rule", self.rotation_radius_rule, ("previous", "any"))
        check_range("exploration.rotation_turns", self.rotation_turns, 0, 360)
        check_range("exploration.rotation_bins", self.rotation_bins, 4, 3600)
        check_range("exploration.rotation_range", self.rotation_range, 0.0, None)
        check_choice(
            "exploration.rotation_occupancy", self.rotation_occupancy, ("obstacles", "non_navigable")
        )
        check_range("exploration.initial_turns", self.initial_turns, 0, 360)
        check_range("exploration.replan_period", self.replan_period, 1, None)
        check_range("exploration.planner_downsample", self.planner_downsample, 1, 8)
        check_range("exploration.clearance", self.clearance, 0.0, 2.0)
        check_range("exploration.clearance_penalty", self.clearance_penalty, 0.0, 100.0)
        check_range("exploration.unseen_penalty", self.unseen_penalty, 0.0, 100.0)
        check_positive("exploration.lookahead", self.lookahead)
        check_positive("exploration.waypoint_tolerance", self.waypoint_tolerance)
        check_range("exploration.recovery_turns", self.recovery_turns, 0, 12)
        check_range("exploration.collision_blacklist", self.collision_blacklist, 0, None)
        check_choice("exploration.approach_mode", self.approach_mode, ("paper", "reference"))
        check_positive("exploration.stop_radius", self.stop_radius)
        check_positive("exploration.reference_stop_radius", self.reference_stop_radius)
        check_range("exploration.stall_steps", self.stall_steps, 1, None)
        check_range("exploration.stall_epsilon", self.stall_epsilon, 0.0, None)
        for name in (
            "depth_stride",
            "loop_count",
            "blacklist_steps",
            "rotation_turns",
            "rotation_bins",
            "initial_turns",
            "replan_period",
            "planner_downsample",
            "recovery_turns",
            "collision_blacklist",
            "stall_steps",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"exploration.{name}={value!r} must be an integer")

"""Configuration: Exploration and navigation (paper App. E; VLFM)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav.cfg import check_range, one_of, positive, ranged, validate, variant
from procompnav.errors import ConfigError

__all__ = ["ExplorationConfig", "PaperApproach", "ReferenceApproach"]


@dataclass(frozen=True)
class PaperApproach:
    """``exploration.approach = "paper"``: drive to the candidate's nearest point, STOP within ``stop_radius``.

    Progress for the stall rule is measured along the planned path.
    """

    name: ClassVar[str] = "paper"

    # 0.8 m of the nearest object point: inside the 1.0 m success distance to a view point
    # (authors' code §3.12) with 0.2 m to spare.
    stop_radius: float = positive(0.8)

    def __post_init__(self) -> None:
        validate(self, "exploration.approach")


@dataclass(frozen=True)
class ReferenceApproach:
    """``exploration.approach = "reference"``: the authors' centroid goal, STOP within ``stop_radius`` of it.

    Progress for the stall rule is the straight-line distance to the centroid (authors' code §3.10,
    §8.12).
    """

    name: ClassVar[str] = "reference"

    stop_radius: float = positive(0.75)  # authors' code §3.10

    def __post_init__(self) -> None:
        validate(self, "exploration.approach")


@dataclass(frozen=True)
class ExplorationConfig:
    """Exploration and navigation (paper App. E; VLFM). Owner: the navigation package.

    Distances in metres, angles in degrees, durations in steps. Where the authors' code differs
    from the paper, the paper is the default and the code's behaviour is an option (reference
    §3, §8.11-8.12).
    """

    # keys that became the exploration.approach variant: a config that still sets one is told where
    MOVED: ClassVar[dict[str, str]] = {
        "approach_mode": "set exploration.approach=paper or reference",
        "stop_radius": "set exploration.approach.stop_radius (of the chosen approach)",
        "reference_stop_radius": "set exploration.approach=reference, then exploration.approach.stop_radius",
    }

    # --- maps (navigation/maps.py) ---
    # metres per map cell: coarser loses 0.8 m doors (authors' code §3.3: 1/30 m)
    map_resolution: float = ranged(0.05, 0.01, 0.5)
    # metres: side of the square map centred on the start; covers a 250 m² ProcHouse from any start
    # (docs/prochouse.md; authors' code §3.3: 50 m)
    map_extent: float = ranged(40.0, 2.0, 500.0)
    # metres above the floor: the obstacle height band (skips rugs; above 1.5 m, higher than the
    # 1.41 m agent, nothing blocks; authors' code §3.3, §3.11)
    obstacle_min_height: float = ranged(0.05, 0.0, 3.0)
    obstacle_max_height: float = ranged(1.50, 0.0, 5.0)
    # The agent's radius (obstacle dilation), forward step and turn angle are not set here: the
    # explorer reads them from the simulator's embodiment (``sim.agent_radius``, ...), so the two
    # always agree.
    # Extra clearance (m) beyond the agent radius kept from mapped obstacle cells, by the planner's
    # dilation and by the forward-step check. None = half a map cell (0.025 m at 0.05 m cells):
    # a mapped cell centre can be that far from the surface it stands for.
    obstacle_margin: float | None = ranged(None, 0.0, 0.5)
    # Depth range used for mapping: habitat's depth sensor is 0-5 m (authors' code §3.11).
    max_depth: float = positive(5.0)
    min_depth: float = 0.1  # returns closer than this are ignored (habitat's depth sensor min is 0)
    # depth 0 ("no return") marks free space up to max_depth for the fog of war, as VLFM; never an
    # obstacle. False: zeros are ignored (a sensor with holes)
    no_return_as_free: bool = True
    # Use every n-th depth pixel in both axes (speed; 4 on 256x256 = 4096 points).
    depth_stride: int = ranged(4, 1, 64)

    # --- frontiers (navigation/frontiers.py) ---
    # Unexplored pockets smaller than this are absorbed: 0.5 m² (authors' code §3.3).
    frontier_min_area: float = ranged(0.5, 0.0)
    # Frontier segments shorter than this (metres of boundary) are dropped.
    frontier_min_length: float = ranged(0.25, 0.0)

    # --- value map (navigation/value.py, VLFM; authors' code §3.2) ---
    prompt: str = "Seems like there is a {category} ahead."  # authors' code §3.2 / §7
    # cos² confidence rescaled to [0.25, 1] (authors' code §3.2)
    value_min_confidence: float = ranged(0.25, 0.0, 1.0)
    value_decision_threshold: float = ranged(0.35, 0.0, 1.0)  # authors' code §3.2
    # False: confidence-weighted average fusion (authors' code §3.2, use_max_confidence=False).
    value_use_max_confidence: bool = False
    # frontier value = max within 0.5 m (authors' code §3.4)
    frontier_value_radius: float = ranged(0.5, 0.0, 10.0)
    # keep the previous frontier if value + 0.01 > previous (§3.4)
    frontier_stickiness: float = ranged(0.01, 0.0)
    frontier_stick_radius: float = ranged(0.5, 0.0, 10.0)  # "exact or within 0.5 m" (authors' code §3.4)
    # Offline utility without a scorer: unexplored area within this radius / (path length + offset).
    utility_gain_radius: float = positive(1.5)
    utility_distance_offset: float = positive(1.0)

    # --- loop detection and frontier escape (paper App. E.1) ---
    loop_alpha: float = ranged(0.02, 1e-6, 1.0)  # EMA rate α (authors' code §3.6 / §7)
    loop_threshold: float = ranged(0.9, 0.0, 1.0)  # loop_t ≥ 0.9 (paper App. E.1)
    loop_count: int = ranged(5, 1)  # for 5 consecutive steps (paper App. E.1)
    loop_cell: float = positive(0.5)  # blacklist grid cell (authors' code §7)
    loop_epsilon: float = positive(1e-6)  # guards s_t = 0 (authors' code §3.6)
    # Paper: "temporarily" blacklist; the duration is not given, 50 steps = 10 % of a CoIN episode.
    blacklist_steps: int = ranged(50, 1)
    blacklist_permanent: bool = False  # the reference's permanent blacklist (§3.7, §8.11)
    # "paper": count consecutive steps with loop ≥ threshold; "reference": also require the same
    # target cell and a non-decreasing loop, and lock until loop drops (authors' code §3.7).
    loop_count_rule: str = one_of("paper", ("paper", "reference"))

    # --- line-of-sight rotation (paper App. E.2) ---
    rotation_openness: float = ranged(0.1, 0.0, 1.0)  # openness ≥ 0.1 (paper App. E.2)
    rotation_strict: bool = False  # True: openness > 0.1 as the reference (§3.8)
    rotation_radius: float = ranged(1.0, 0.0)  # ≥ 1.0 m from the previous rotation point (paper App. E.2)
    # "any": at least rotation_radius from every earlier rotation point (authors' code §3.8);
    # "previous": from the last one only (paper App. E.2 reads either way)
    rotation_radius_rule: str = one_of("any", ("previous", "any"))
    rotation_turns: int = ranged(12, 0, 360)  # 12 × 30° = 360° (authors' code §3.8)
    rotation_bins: int = ranged(360, 4, 3600)  # 1° bins (paper App. E.2)
    # metres: a bin is occluded if an obstacle lies in its direction within this range; 0 = no limit,
    # the paper's "the ray in that direction intersects an obstacle" (App. E.2)
    rotation_range: float = ranged(0.0, 0.0)
    # "obstacles": raw obstacle cells (paper); "non_navigable": dilated map as the reference (§3.8).
    rotation_occupancy: str = one_of("obstacles", ("obstacles", "non_navigable"))
    initial_turns: int = ranged(12, 0, 360)  # 12 × TURN_LEFT at the start (authors' code §3.1)

    # --- planner (navigation/planner.py) ---
    replan_period: int = ranged(4, 1)  # replan at least every k steps, and whenever the path is blocked
    planner_downsample: int = ranged(2, 1, 8)  # plan on 2×2 blocks (0.10 m) to keep Dijkstra within budget
    unknown_traversable: bool = True  # optimistic planning through unexplored cells
    # Paths keep off walls where there is room: blocks within 0.2 m of the inflated obstacles cost
    # 3x, so a 15° heading error on a 0.25 m step (6.5 cm sideways) does not clip a door frame.
    clearance: float = ranged(0.2, 0.0, 2.0)
    clearance_penalty: float = ranged(2.0, 0.0, 100.0)
    # Floor never actually in view (closer than the camera's lowest ray, or unexplored) costs
    # this much extra: low furniture near the agent is below a horizontal camera's view.
    unseen_penalty: float = ranged(1.0, 0.0, 100.0)
    # a forward step must keep agent_radius + obstacle_margin from mapped obstacles (or not get
    # closer); otherwise the agent turns to the nearest free heading first
    safe_forward: bool = True
    lookahead: float = positive(0.5)  # look-ahead point on the path (metres)
    waypoint_tolerance: float = positive(0.3)  # a frontier waypoint counts as reached within this distance
    recovery_turns: int = ranged(2, 0, 12)  # turns after a collision before replanning
    # collisions on the way to one frontier before it is set aside for blacklist_steps, as a loop
    # would be (not in the paper; App. E.1's escape); 0 = off
    collision_blacklist: int = ranged(0, 0)

    # --- approach (driving to a chosen candidate) ---
    # either approach also STOPs on a stall: no progress by more than stall_epsilon (m) for this
    # many calls (authors' code §3.10)
    stall_steps: int = ranged(20, 1)
    stall_epsilon: float = ranged(0.02, 0.0)  # authors' code §3.10
    # "paper": STOP within approach.stop_radius of the object's nearest point; "reference": the
    # centroid, STOP within approach.stop_radius of it or on a stall (authors' code §3.10, §8.12)
    approach: PaperApproach | ReferenceApproach = variant(
        "paper", {"paper": PaperApproach, "reference": ReferenceApproach}
    )

    @property
    def clearance_margin(self) -> float:
        """``obstacle_margin`` in metres, half a map cell when it is None."""
        return 0.5 * self.map_resolution if self.obstacle_margin is None else self.obstacle_margin

    def __post_init__(self) -> None:
        validate(self, "exploration")
        if self.obstacle_max_height <= self.obstacle_min_height:
            raise ConfigError(
                f"exploration.obstacle_max_height={self.obstacle_max_height} must exceed "
                f"obstacle_min_height={self.obstacle_min_height}"
            )
        check_range("exploration.min_depth", self.min_depth, 0.0, self.max_depth)
        if "{category}" not in self.prompt:
            raise ConfigError(f"exploration.prompt={self.prompt!r} must contain '{{category}}'")

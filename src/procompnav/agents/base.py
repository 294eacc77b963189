"""The step loop every agent shares: observe, detect, grow the pool, then the strategy decides.

Each step runs ``Explorer.observe`` -> ``Detector.detect`` -> ``CandidatePool.update`` and then asks
the agent's strategy for one action (explore, approach, stop); asking the user happens inside a
step and takes no action (paper Sec. 3: the robot "may optionally ask" at each timestep).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from procompnav.agents.config import EarlyTriggerConfig
from procompnav.agents.dialogue import Dialogue, ProgressFn
from procompnav.agents.models import Models
from procompnav.agents.timing import Timer
from procompnav.core.types import Candidate
from procompnav.perception.config import VerificationConfig
from procompnav.sim.types import Action, Episode, Observation, Simulator

if TYPE_CHECKING:  # the run's Config sits above the agents (it holds eval's section too)
    from procompnav.config import Config

__all__ = ["Agent", "EpisodeState", "StepObserver", "instance_of"]

log = logging.getLogger(__name__)


class StepObserver(Protocol):
    """Watches every step of an episode without changing it (recordings, debugging views)."""

    def on_step(self, state: EpisodeState, action: Action, detections: Sequence[Any]) -> None:
        """Called once per step after the strategy chose ``action`` and before it is executed.

        Args:
            state: the episode state; ``state.obs`` is the observation this step acted on, the
                explorer's map and the pool already include it. Read it, never change it.
            action: the action about to be sent to the simulator.
            detections: this step's ``backends.protocols.Detection`` list.
        """


@dataclass
class EpisodeState:
    """Everything an agent's strategy may read or change during one episode.

    Attributes:
        models: the (timed) back-ends of this episode.
        dialogue: the user, wrapped for NQ/RL/dialogue accounting.
        explorer: the ``navigation.explorer.Explorer`` of this episode.
        pool: the ``perception.pool.CandidatePool`` of this episode.
        category: the category the agent was told (``episode.object_category``).
        step: actions taken so far.
        target: candidate id being approached once the agent has decided, else ``None``.
        termination: why the episode ended (see ``EpisodeRecord.termination``).
        rounds: RCJ rounds and other decisions (dicts) for the record.
        notes: free-form per-agent facts for ``EpisodeRecord.extra``.
        observer: an optional :class:`StepObserver` told about every step (read-only).
    """

    cfg: Config
    episode: Episode
    simulator: Simulator
    models: Models
    dialogue: Dialogue
    explorer: Any
    pool: Any
    timer: Timer
    obs: Observation
    progress: ProgressFn | None = None
    step: int = 0
    target: int | None = None
    termination: str = ""
    stop_now: bool = False
    exhausted_count: int = 0
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)
    rounds: list[dict[str, Any]] = field(default_factory=list)
    notes: dict[str, Any] = field(default_factory=dict)
    # the description d_i each candidate had when the agent last used it (views added later reset
    # the pool's cache; the record keeps what the decision was based on)
    descriptions: dict[int, str] = field(default_factory=dict)
    # pool.verification's verdicts (perception.verification.CandidateVerification), None when off
    vetting: Any = None
    # agent.trigger = "early": the per-episode agents.trigger.EarlyTrigger, else None
    trigger: Any = None
    # the counted pool when the comparison stage first started (ids and their ground-truth
    # instance ids, for the record's pool quality only; never read by a strategy)
    pool_at_trigger: dict[str, Any] | None = None
    # called with every observation (the runner's ground-truth bookkeeping for the record)
    on_observation: Callable[[Observation], None] | None = None
    observer: StepObserver | None = None
    # called once where the pool stage first ends, before the agent's own decision (the prefix
    # cache saves the state there; see Agent.prefix)
    on_prefix_end: Callable[[EpisodeState], None] | None = None

    @property
    def category(self) -> str:
        return self.episode.object_category

    @property
    def is_textnav(self) -> bool:
        """TextNav episodes carry a detailed text goal and allow no user interaction."""
        return self.episode.text_goal is not None

    @property
    def max_steps(self) -> int:
        return int(self.episode.max_steps)

    def emit(self, event: str, **payload: Any) -> None:
        """Send a progress event (``stage``, ``decision``, ...) to the caller's callback."""
        if self.progress is not None:
            self.progress(event, {"step": self.step, **payload})


class Agent:
    """Base class: the shared loop (:meth:`run`) and helpers; subclasses implement :meth:`decide`.

    Args:
        cfg: the run configuration (``cfg.agent`` selects and tunes the strategy).
    """

    name: ClassVar[str] = ""
    #: The stage an agent's ``decide`` consists of until it first ends, when agents share one:
    #: agents declaring the same prefix act alike up to that step (given the same config apart from
    #: ``agent.name`` and ``rcj``, which no step before it may read), so one may resume from the
    #: other's state there (``agents/prefix_cache.py``).
    #: ``"pool_stage"``: ``decide`` is :meth:`pool_stage` until it first returns ``None``, then
    #: :meth:`after_pool_stage`. ``None``: no shared prefix.
    prefix: ClassVar[str | None] = None
    #: Keys of ``state.notes`` that :meth:`begin` creates: a shared prefix's saved state leaves
    #: them out, and :meth:`resume` creates them again through ``begin``.
    own_notes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, cfg: Config) -> None:
        self.cfg = cfg

    # --- the strategy -------------------------------------------------------------------------
    def begin(self, state: EpisodeState) -> None:
        """Reset per-episode strategy state (called once after the simulator reset)."""

    def decide(self, state: EpisodeState, changed: Sequence[int]) -> Action:
        """Return this step's action; ``changed`` = pool ids created or updated this step."""
        raise NotImplementedError

    def after_pool_stage(self, state: EpisodeState) -> Action:
        """The agent's own decision in the step where the shared pool stage first ends.

        Only agents that declare :attr:`prefix` implement it: up to this call their ``decide`` is
        ``pool_stage`` and nothing else, so the prefix cache (``agents/prefix_cache.py``) may
        resume them here from another agent's state.
        """
        raise NotImplementedError(f"{type(self).__name__} declares no shared prefix")

    # --- the loop -----------------------------------------------------------------------------
    def run(self, state: EpisodeState) -> None:
        """Step until STOP or the episode's step limit; fills ``state`` for the record."""
        self.begin(state)
        self._setup_options(state)
        state.trajectory.append(_pose(state.obs))
        self._loop(state)

    def resume(self, state: EpisodeState, detections: Sequence[Any] = ()) -> None:
        """Go on from a state restored where the pool stage first ended (see :attr:`prefix`).

        ``state`` is mid-step: observed, detected and pool-updated, and ``pool_stage`` has just
        returned ``None``; ``detections`` are that step's (for the observer; a saved prefix is
        only used without one).
        """
        prefix_notes, state.notes = state.notes, {}
        self.begin(state)
        state.notes.update(prefix_notes)  # begin's keys first, as in an episode run from its start
        self._setup_options(state)
        self._loop(state, pending=(self._checked(state, self.after_pool_stage(state)), detections))

    @staticmethod
    def _checked(state: EpisodeState, action: Action) -> Action:
        return Action.STOP if state.stop_now else action

    def _loop(self, state: EpisodeState, pending: tuple[Action, Sequence[Any]] | None = None) -> None:
        timer = state.timer
        last_action: Action | None = None
        while state.step < state.max_steps:
            if pending is not None:  # the rest of a step begun before a resume
                (action, detections), pending = pending, None
            else:
                obs = state.obs
                if state.on_observation is not None:
                    state.on_observation(obs)
                with timer("mapping"):
                    # the action sent, which may not be the explorer's own (e.g. a turn while exhausted)
                    state.explorer.observe(obs, last_action=last_action)
                with timer("detection"):
                    detections = state.models.detector.detect(obs, state.category)
                with timer("pool_update"):
                    changed = state.pool.update(obs, detections)
                if state.vetting is not None:
                    with timer("pool_verification"):
                        state.vetting.update(state.pool, state.models.category_verifier, state.step)
                if state.stop_now:
                    action = Action.STOP
                elif state.target is not None:
                    action = self.approach(state, state.target)
                else:
                    action = self._checked(state, self.decide(state, list(changed)))
            if state.observer is not None:
                state.observer.on_step(state, action, detections)
            with timer("render"):
                state.obs = state.simulator.step(action)
            last_action = action
            state.step += 1
            state.trajectory.append(_pose(state.obs))
            if action == Action.STOP:
                if not state.termination:
                    state.termination = "stopped"
                return
        # out of steps: keep what the agent had decided (e.g. "target_found" while still approaching)
        if state.termination:
            state.notes["decision_before_max_steps"] = state.termination
        state.termination = "max_steps"

    def _setup_options(self, state: EpisodeState) -> None:
        """Per-episode state of the optional pool verification and early trigger."""
        verification = getattr(self.cfg.pool, "verification", None)
        if state.vetting is None and isinstance(verification, VerificationConfig):
            from procompnav.perception.verification import CandidateVerification

            state.vetting = CandidateVerification(verification, self.cfg.pool, state.category)
        early = self.cfg.agent.trigger
        if state.trigger is None and isinstance(early, EarlyTriggerConfig):
            from procompnav.agents.trigger import EarlyTrigger

            # TextNav compares with its own verifier and has no belief: no in_pool rule there
            state.trigger = EarlyTrigger(early, state.simulator.embodiment.forward_step, not state.is_textnav)

    # --- helpers for strategies ---------------------------------------------------------------
    def explore(self, state: EpisodeState) -> Action:
        """One exploration action; when no frontier is left, turn in place (and count it)."""
        with state.timer("planning"):
            action = state.explorer.explore()
        if action is None:
            state.exhausted_count += 1
            return Action.TURN_LEFT
        state.exhausted_count = 0
        return action

    def exhausted(self, state: EpisodeState) -> bool:
        """Whether exploration found no frontier for ``agent.exhausted_patience`` steps in a row."""
        return state.exhausted_count >= self.cfg.agent.exhausted_patience

    def approach(self, state: EpisodeState, candidate_id: int) -> Action:
        """One action towards the candidate's points (STOP once there, by the explorer's rules)."""
        points = state.pool.get(candidate_id).points
        with state.timer("planning"):
            return state.explorer.approach(points)

    def go_to(self, state: EpisodeState, candidate_id: int, termination: str, reason: str = "") -> Action:
        """Commit to ``candidate_id``: approach it from now on and stop there.

        ``reason`` (why a ``forced_choice`` was forced) goes to the progress event only.
        """
        state.target = int(candidate_id)
        state.termination = termination
        state.emit("decision", candidate=int(candidate_id), termination=termination, reason=reason)
        log.debug(
            "episode %s: going to candidate %d (%s)", state.episode.episode_id, candidate_id, termination
        )
        return self.approach(state, candidate_id)

    def stop(self, state: EpisodeState, termination: str) -> Action:
        """Stop where the agent is."""
        state.termination = termination
        state.stop_now = True
        state.emit("decision", candidate=None, termination=termination)
        return Action.STOP

    def n_min(self, state: EpisodeState) -> int:
        """Pool size that starts the comparison stage (paper Sec. 5.1; authors' code §0.4 on TextNav)."""
        return self.cfg.agent.n_min_textnav if state.is_textnav else self.cfg.agent.n_min

    def trigger_step(self, state: EpisodeState) -> int:
        """Step by which the comparison stage starts at the latest (paper Sec. 5.1)."""
        return self.cfg.agent.trigger_step_textnav if state.is_textnav else self.cfg.agent.trigger_step

    def mature_count(self, state: EpisodeState) -> int:
        """Candidates that count toward N_min (``pool.maturity_steps``, authors' code §2.7; 0 = all).

        With ``pool.verification`` only the accepted ones among them.
        """
        if state.vetting is None:
            return int(state.pool.mature_count(state.step))
        return len(self.counted_ids(state))

    def counted_ids(self, state: EpisodeState) -> list[int]:
        """Ids of the candidates that count toward N_min (mature and, if verifying, accepted)."""
        ids = list(state.pool.mature_ids(state.step))
        return ids if state.vetting is None else state.vetting.accepted(ids)

    def pool_size(self, state: EpisodeState) -> int:
        """Candidates that may enter comparison: all of the pool, or the accepted ones if verifying."""
        if state.vetting is None:
            return len(state.pool)
        return len(state.vetting.accepted(state.pool.ids))

    def pool_trigger(self, state: EpisodeState) -> str | None:
        """Why the pool construction stage ends now, or None.

        "n_min", "trigger_step", "exhausted" (paper Sec. 5.1, authors' code §2.16) and, with
        ``agent.trigger = "early"``, "in_pool", "saturated" or "budget" (agents/trigger.py).
        """
        counted = self.mature_count(state)
        if state.trigger is not None:
            return self._early_trigger(state, counted)
        if counted >= self.n_min(state):
            return "n_min"
        if state.step >= self.trigger_step(state):
            return "trigger_step"
        if self.cfg.agent.trigger_on_exhausted and self.exhausted(state):
            return "exhausted"
        return None

    def _early_trigger(self, state: EpisodeState, counted: int) -> str | None:
        """``pool_trigger`` with ``agent.trigger = "early"``: the paper's rules, then agents/trigger.py.

        The early rules read the map at every step (their windows need every step).
        """
        why = self.read_map(state, counted)
        if counted >= self.n_min(state):
            return "n_min"
        if state.step >= self.trigger_step(state):
            return "trigger_step"
        if self.cfg.agent.trigger_on_exhausted and self.exhausted(state):
            return "exhausted"
        return why  # type: ignore[no-any-return]

    def read_map(self, state: EpisodeState, counted: int | None = None) -> str | None:
        """One step of the early trigger's rules (agents/trigger.py): their reason to compare.

        Called every pool-stage step, and every re-exploration step (the estimate reads the steps
        since the pool last grew).
        """
        cover = state.explorer.coverage()
        pose = state.obs.pose
        why = state.trigger.reason(
            state.step,
            state.max_steps,
            self.mature_count(state) if counted is None else counted,
            cover.explored_m2,
            cover.frontier_m,
            (float(pose.x), float(pose.y)),
            self._candidate_xy(state),
        )
        return why  # type: ignore[no-any-return]

    def prior_out(self, state: EpisodeState) -> float | None:
        """With ``agent.trigger = "early"``: 1 − the estimated P(target among the counted candidates).

        ``None`` otherwise, and also when the map says the pool is complete (the saturation rule
        holds, or nothing is left to explore), when the steps left only reach the candidates, or
        without a counted candidate: the estimate does not read the map, so the belief policy then
        uses ``rcj.policy.prior_out`` as with the paper's trigger. Reads what the last
        :meth:`read_map` call saw.
        """
        if state.trigger is None or not state.trigger.in_pool_rule:
            return None
        if state.trigger.saturated or self.exhausted(state) or self.budget_low(state):
            return None  # complete, or no steps left to look elsewhere
        p_in = state.trigger.p_in_pool_now
        if p_in <= 0.0:  # no counted candidate: no estimate
            return None
        return min(0.99, max(0.01, 1.0 - p_in))

    def budget_low(self, state: EpisodeState) -> bool:
        """With the early trigger: the steps left only suffice to reach the farthest candidate."""
        if state.trigger is None:
            return False
        pose = state.obs.pose
        return bool(
            state.trigger.budget_low(
                state.step, state.max_steps, (float(pose.x), float(pose.y)), self._candidate_xy(state)
            )
        )

    def _candidate_xy(self, state: EpisodeState) -> list[tuple[float, float]]:
        """Positions of the candidates that may still enter comparison (all but the rejected)."""
        ids = state.pool.ids if state.vetting is None else state.vetting.not_rejected(state.pool.ids)
        out = []
        for cid in ids:
            c = state.pool.get(cid).centroid
            out.append((float(c[0]), float(c[1])))
        return out

    def pool_stage(self, state: EpisodeState) -> Action | None:
        """The pool construction stage: ``None`` once the pool is ready for comparison.

        Otherwise this step's action: explore, or STOP when the trigger fires on an empty pool
        (``agent.zero_candidate_policy``) or nothing is left to explore and the pool is empty.
        """
        reason = self.pool_trigger(state)
        if reason is not None and reason != "n_min" and state.vetting is not None:
            # the stage ends without N_min: the candidates still pending get their category check
            with state.timer("pool_verification"):
                state.vetting.settle(state.pool, state.models.category_verifier, state.step)
        if reason is not None and self.pool_size(state):
            note = {"step": state.step, "reason": reason, "pool": self.pool_size(state)}
            if state.trigger is not None:  # what the early rules read (agent.trigger=early)
                note.update(state.trigger.last)
            state.notes.setdefault("triggers", []).append(note)
            if state.pool_at_trigger is None:
                self._snapshot_pool(state, reason)
                if state.on_prefix_end is not None:  # the shared prefix ends here (prefix cache)
                    state.on_prefix_end(state)
            return None
        if reason is not None:  # triggered with no candidate at all
            if self.cfg.agent.zero_candidate_policy == "stop" or self.exhausted(state):
                return self.stop(state, "stopped_no_candidates")
        return self.explore(state)

    def _snapshot_pool(self, state: EpisodeState, reason: str) -> None:
        """Keep the comparison pool of the first trigger for the record's pool quality."""
        pool = state.pool
        ids = pool.ids if state.vetting is None else state.vetting.accepted(pool.ids)
        vetting, compared = state.vetting, set(ids)
        state.pool_at_trigger = {
            "step": state.step,
            "reason": reason,
            "candidates": {int(i): instance_of(pool, i) for i in ids},
            # the candidates left out of the comparison, with their verdict ("rejected" or "pending")
            "uncounted": {}
            if vetting is None
            else {
                int(i): (instance_of(pool, i), vetting.verdict(i).status)
                for i in pool.ids
                if i not in compared
            },
        }

    def candidates(self, state: EpisodeState, ids: Sequence[int] | None = None) -> list[Candidate]:
        """Descriptions and embeddings of pool candidates (``CandidatePool.build_candidates``).

        Default: every candidate, or with ``pool.verification`` the accepted ones. Their collages
        are written to disk when ``agent.write_collages`` is on.
        """
        if ids is None and state.vetting is not None:
            ids = state.vetting.accepted(state.pool.ids)
        m = state.models
        with state.timer("pool_build"):
            cands = state.pool.build_candidates(m.captioner, m.text_embedder, m.image_embedder, ids)
        state.descriptions.update({c.id: c.description for c in cands})
        if self.cfg.agent.write_collages:
            cands = [self._write_collage(state, c) for c in cands]
        return list(cands)

    def _write_collage(self, state: EpisodeState, cand: Candidate) -> Candidate:
        collage = state.pool.get(cand.id).collage
        if collage is None:
            return cand
        from PIL import Image

        folder = Path(self.cfg.agent.collage_dir) / _safe(state.episode.episode_id)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"candidate_{cand.id}.png"
        Image.fromarray(np.ascontiguousarray(self._collage_for_people(state, cand.id, collage))).save(path)
        return dataclasses.replace(cand, collage_path=str(path))

    def _collage_for_people(self, state: EpisodeState, candidate_id: int, collage: np.ndarray) -> np.ndarray:
        """The candidate's views redrawn with :data:`PEOPLE_CROP_MARGIN` of context around it.

        The models' collage crops tight (``pool.crop_margin``); a person answering "is it next to
        the lamp?" needs to see the lamp. Falls back to the models' collage.
        """
        from procompnav.perception.collage import make_collage

        pc = state.pool.get(candidate_id)
        views = [pc.views[i] for i in getattr(pc, "selected_views", []) if 0 <= i < len(pc.views)]
        if not views or not self.cfg.pool.crop_views:
            return collage
        return make_collage(views, self.cfg.pool.panel_size, PEOPLE_CROP_MARGIN, crop=True)


#: crop margin of the collage files written for people (a fraction of the candidate's box on each
#: side): three box widths of surroundings, enough to see what it is next to, on or under
PEOPLE_CROP_MARGIN = 1.0


def instance_of(pool: Any, cid: int) -> int:
    """Ground-truth instance id of pool candidate ``cid`` (0: none known); for the record only."""
    return int(getattr(pool.get(cid), "instance_id", 0) or 0)


def _pose(obs: Observation) -> tuple[float, float, float]:
    return (float(obs.pose.x), float(obs.pose.y), float(obs.pose.yaw))


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "episode"

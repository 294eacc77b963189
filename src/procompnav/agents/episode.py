"""Run one agent on one episode end to end and return its :class:`EpisodeRecord`."""

from __future__ import annotations

import logging
import time
import traceback
import zlib
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from procompnav.agents import make_agent
from procompnav.agents.base import EpisodeState, StepObserver
from procompnav.agents.dialogue import Dialogue, ProgressFn
from procompnav.agents.models import Models, timed
from procompnav.agents.prefix_cache import PrefixCache
from procompnav.agents.record import EpisodeRecord, jsonable, link_to_dialogue
from procompnav.agents.timing import Timer
from procompnav.core import metrics
from procompnav.errors import DatasetError
from procompnav.sim.types import Episode, Simulator

__all__ = ["SeenInstances", "majority_instance", "pool_quality", "run_episode", "target_stage"]

log = logging.getLogger(__name__)


def _seeds(cfg: Any, episode: Episode, seed: int) -> list[np.random.Generator]:
    """Independent generators (explorer, user) from the master seed, episode seed and episode id.

    ``user.seed`` enters only the user's sequence (child 1 of the episode's entropy plus
    ``user.seed``; the explorer's is child 0 of the entropy plus 0), so a different simulated user
    leaves exploration and every other stream unchanged.
    """
    key = zlib.crc32(f"{episode.scene_id}/{episode.episode_id}".encode())
    entropy = [int(cfg.seed), int(seed), key]
    # Children (0,) and (1,) of one sequence are independent streams. The explorer's entropy ends
    # in a fixed 0, the user's in user.seed: with the default user.seed = 0 both equal the streams
    # of earlier releases (whose evidence in docs/results/ stays reproducible).
    explorer_ss = np.random.SeedSequence([*entropy, 0], spawn_key=(0,))
    user_ss = np.random.SeedSequence([*entropy, int(cfg.user.seed)], spawn_key=(1,))
    return [np.random.default_rng(explorer_ss), np.random.default_rng(user_ss)]


def majority_instance(views: Any) -> int:
    """Majority ground-truth instance id under a candidate's view masks (0 when unknown)."""
    from procompnav.backends.offline.category import majority_view_instance

    return majority_view_instance(views)


class SeenInstances:
    """Ground truth for the record: the step each instance of the category first came into view.

    An instance counts as seen once it covers at least ``min_fraction`` of a frame's pixels (the
    offline detector's ``detector_min_area_frac``), whether or not the detector found it.
    Evaluation only: no strategy reads it.

    Args:
        instance_ids: ids of the category's instances (the target and its distractors).
        min_fraction: share of the frame an instance must cover.
    """

    def __init__(self, instance_ids: Sequence[int], min_fraction: float) -> None:
        self.ids = np.asarray(sorted({int(i) for i in instance_ids if int(i) > 0}), dtype=np.int64)
        self.min_fraction = float(min_fraction)
        self.first_step: dict[int, int] = {}

    def __call__(self, obs: Any) -> None:
        ids = getattr(obs, "instance_ids", None)
        if ids is None or len(self.first_step) == len(self.ids):
            return
        ids = np.asarray(ids)
        need = max(1.0, self.min_fraction * ids.size)
        todo = [int(i) for i in self.ids if int(i) not in self.first_step]
        # one comparison per instance still to see (a few): several times faster than np.isin
        hit = ids == todo[0]
        for i in todo[1:]:
            hit |= ids == i
        if not hit.any():
            return
        vals, counts = np.unique(ids[hit], return_counts=True)
        for v, c in zip(vals.tolist(), counts.tolist(), strict=True):
            if c >= need:
                self.first_step[int(v)] = int(obs.step)

    def seen_by(self, step: int | None) -> int:
        """Instances seen at or before ``step`` (all steps when ``None``)."""
        return sum(1 for s in self.first_step.values() if step is None or s <= step)

    def saw(self, instance_id: int, step: int) -> bool:
        """Whether ``instance_id`` had come into view at or before ``step``."""
        first = self.first_step.get(int(instance_id))
        return first is not None and first <= step


def target_stage(target: int, snapshot: dict[str, Any], seen: SeenInstances | None) -> str | None:
    """Where the target was at the trigger of ``snapshot``: an entry of ``TARGET_STAGES``.

    ``None`` without :class:`SeenInstances` (observations without instance ids): the record
    could not tell a target never detected from one never seen, and a table of stages would
    count the other stages only.
    """
    if seen is None:
        return None
    if target in {int(v) for v in snapshot["candidates"].values()}:
        return "in_pool"
    statuses = {str(st) for inst, st in snapshot.get("uncounted", {}).values() if int(inst) == target}
    for stage in ("rejected", "pending"):
        if stage in statuses:
            return stage
    return "seen_not_detected" if seen.saw(target, int(snapshot["step"])) else "not_seen"


def _target_and_category(episode: Episode) -> tuple[int, set[int]]:
    """The target's instance id and every instance id of its category (target and distractors)."""
    target = int(episode.goal.object_id)
    return target, {target, *(int(d) for d in episode.goal.distractor_ids)}


def pool_quality(
    episode: Episode, snapshot: dict[str, Any] | None, seen: SeenInstances | None, selected_instance: int
) -> dict[str, Any]:
    """The record's pool quality: what the comparison pool held at the first trigger (ground truth).

    Args:
        episode: the episode (target and distractor ids: every instance of the category).
        snapshot: ``EpisodeState.pool_at_trigger`` (None when the agent never compared).
        seen: the episode's :class:`SeenInstances`.
        selected_instance: ground-truth instance id of the selected candidate (0 if none).

    Returns:
        trigger_step/trigger_reason, pool (counted candidates), real (those on an instance of the
        category), instances (distinct such instances), target_in_pool, seen_at_trigger and
        seen (instances of the category seen by then / in the episode), category_instances (in the
        house), selected_is_target, and target_stage (where the target was at the trigger, one of
        :data:`~procompnav.agents.record.TARGET_STAGES`).
    """
    target, category = _target_and_category(episode)
    out: dict[str, Any] = {
        "trigger_step": None,
        "trigger_reason": None,
        "pool": 0,
        "real": 0,
        "instances": 0,
        "target_in_pool": False,
        "seen_at_trigger": None,
        "seen": None if seen is None else seen.seen_by(None),
        "category_instances": len(category),
        "selected_is_target": bool(selected_instance) and selected_instance == target,
        "target_stage": None,
    }
    if snapshot is not None:
        inst = [int(v) for v in snapshot["candidates"].values()]
        real = [i for i in inst if i in category]
        out.update(
            trigger_step=int(snapshot["step"]),
            trigger_reason=str(snapshot["reason"]),
            pool=len(inst),
            real=len(real),
            instances=len(set(real)),
            target_in_pool=target in real,
            seen_at_trigger=None if seen is None else seen.seen_by(int(snapshot["step"])),
            target_stage=target_stage(target, snapshot, seen),
        )
    return out


def run_episode(
    cfg: Any,
    episode: Episode,
    simulator: Simulator,
    models: Models,
    *,
    user: Any = None,
    seed: int = 0,
    progress: ProgressFn | None = None,
    observer: StepObserver | None = None,
    prefix_cache: PrefixCache | None = None,
) -> EpisodeRecord:
    """Run ``cfg.agent.name`` on ``episode`` and return its record.

    Never raises for an in-episode failure: the exception and its traceback are recorded and
    ``termination`` is ``"error"``. A :class:`~procompnav.errors.DatasetError` (an unreadable
    scene file) is raised instead: it is not the episode's doing, and every episode of that scene
    would fail alike.

    Args:
        cfg: the run ``Config``.
        episode: the episode to play.
        simulator: a ``Simulator`` (ProcHouse or habitat); reset here.
        models: the worker's ``Models`` (see :func:`procompnav.agents.models.build_models`).
        user: answers the agent's questions; default: built from ``cfg.user``.
        seed: the episode seed (simulator reset, exploration, user noise).
        progress: optional ``callback(event, payload)``; events: ``episode_start``, ``question``,
            ``answer``, ``rcj_start``, ``round``, ``decision``, ``re_explore``, ``judged``,
            ``episode_end``.
        observer: optional :class:`~procompnav.agents.base.StepObserver` shown every step
            (read-only: the record is the same with or without it).
        prefix_cache: share the steps up to the end of the pool stage with agents of the same
            :attr:`~procompnav.agents.base.Agent.prefix` (see :mod:`procompnav.agents.prefix_cache`):
            resume from their saved state, or save ours there. Not used with ``user``,
            ``progress`` or ``observer``. The record is the same with or without it.

    Returns:
        The filled :class:`EpisodeRecord`; identical for the same seed apart from ``timings``.
    """
    from procompnav.users import make_user

    record = EpisodeRecord(
        episode_id=str(episode.episode_id),
        scene_id=str(episode.scene_id),
        agent=cfg.agent.name,
        split=episode.split,
        object_category=episode.object_category,
        target_id=int(episode.goal.object_id),
        seed=int(seed),
    )
    timer = Timer()
    t0 = time.perf_counter()
    state: EpisodeState | None = None
    dialogue: Dialogue | None = None
    pool: Any = None
    seen: SeenInstances | None = None
    the_user = user
    if progress is not None:
        progress("episode_start", {"episode_id": record.episode_id, "category": episode.object_category})
    try:
        explorer_rng, user_rng = _seeds(cfg, episode, seed)
        agent = make_agent(cfg.agent.name, cfg)
        with timer("render"):
            obs = simulator.reset(episode, seed=seed)
        scene = getattr(simulator, "scene_graph", None)
        if scene is not None:
            models.set_scene(scene)
        share = (
            prefix_cache is not None
            and user is None
            and progress is None
            and observer is None
            and PrefixCache.shares(agent, simulator)
        )
        key = PrefixCache.key(agent, cfg, episode, seed) if share else ""
        restored = None
        if share and prefix_cache is not None and prefix_cache.holds(key):
            restored = prefix_cache.load(key, cfg, episode, simulator, models)
            if restored is None:  # an unusable file (logged): the episode from its start
                with timer("render"):
                    obs = simulator.reset(episode, seed=seed)
        if restored is not None:  # another agent played the shared steps: go on from there
            state = restored.state
            here = sum(timer.seconds.values())  # the reset above
            timer = state.timer  # holds the shared steps' spans
            timer.seconds["prefix_load"] += restored.load_s + here
            timer.seconds["prefix_shared"] += restored.prefix_wall_s
            t0 -= restored.prefix_wall_s  # "total" covers the episode as if played here alone
            dialogue, pool, the_user = state.dialogue, state.pool, state.dialogue.user
            seen = state.on_observation if isinstance(state.on_observation, SeenInstances) else None
            agent.resume(state)
        else:
            if the_user is None:
                the_user = make_user(cfg.user, episode, simulator, models=models, rng=user_rng)
            state, dialogue, pool, seen = _new_state(
                cfg, episode, simulator, models, obs, timer, the_user, explorer_rng, progress, observer
            )
            if share and prefix_cache is not None:
                cache, started = prefix_cache, t0

                def save(at: EpisodeState) -> None:
                    cache.save(key, agent, at, models, time.perf_counter() - started)

                state.on_prefix_end = save
            agent.run(state)
        record.termination = state.termination
    except DatasetError:  # an unreadable scene file: every episode of that scene fails alike
        raise
    except Exception as exc:  # an in-episode failure is data, not a crash of the run
        # info, not warning: the caller reports it (eval once per episode, above its progress bar;
        # the demo with the traceback), and a second copy from here landed in the middle of the bar
        log.info("episode %s failed: %s: %s", episode.episode_id, type(exc).__name__, exc)
        record.error = f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"
        record.termination = "error"
    _fill(record, episode, simulator, state, dialogue, pool, the_user, seen)
    seconds = {**record.timings, **timer.as_dict()}
    seconds["perception"] = seconds.get("detection", 0.0) + seconds.get("pool_update", 0.0)
    seconds["total"] = time.perf_counter() - t0
    record.timings = {k: round(v, 6) for k, v in sorted(seconds.items())}
    if progress is not None:
        progress(
            "episode_end",
            {
                "episode_id": record.episode_id,
                "success": record.success,
                "termination": record.termination,
                "nq": record.nq,
                "rl": record.rl,
            },
        )
    return record


def _new_state(
    cfg: Any,
    episode: Episode,
    simulator: Simulator,
    models: Models,
    obs: Any,
    timer: Timer,
    the_user: Any,
    explorer_rng: np.random.Generator,
    progress: ProgressFn | None,
    observer: StepObserver | None,
) -> tuple[EpisodeState, Dialogue, Any, SeenInstances | None]:
    """The state of an episode at its start: explorer, pool, dialogue and ground-truth bookkeeping."""
    from procompnav.navigation.explorer import Explorer
    from procompnav.perception.pool import CandidatePool

    timed_models = timed(models, timer)
    # one embodiment for both: the explorer drives the body the simulator moves and judges
    explorer = Explorer(cfg.exploration, simulator.embodiment, timed_models.value_scorer, rng=explorer_rng)
    explorer.reset(episode.object_category)
    pool = CandidatePool(cfg.pool, episode.object_category)
    box: list[EpisodeState] = []  # the dialogue reads the step of the state built next
    dialogue = Dialogue(the_user, timer, step=lambda: box[0].step if box else 0, progress=progress)
    state = EpisodeState(
        cfg=cfg,
        episode=episode,
        simulator=simulator,
        models=timed_models,
        dialogue=dialogue,
        explorer=explorer,
        pool=pool,
        timer=timer,
        obs=obs,
        progress=progress,
        observer=observer,
    )
    box.append(state)
    seen = None
    if getattr(obs, "instance_ids", None) is not None:
        seen = SeenInstances(
            (episode.goal.object_id, *episode.goal.distractor_ids),
            cfg.models.offline.detector_min_area_frac,
        )
        state.on_observation = seen
    return state, dialogue, pool, seen


def _fill(
    record: EpisodeRecord,
    episode: Episode,
    simulator: Simulator,
    state: EpisodeState | None,
    dialogue: Dialogue | None,
    pool: Any,
    user: Any,
    seen: SeenInstances | None = None,
) -> None:
    """Copy metrics, dialogue, rounds and candidates into ``record`` (robust to partial state)."""
    try:
        m = simulator.measure()
        kept = metrics.scored(m.success, m.spl, m.distractor_success, failed=record.error is not None)
        record.success, record.spl, record.distractor_success = (
            kept.success,
            kept.spl,
            kept.distractor_success,
        )
        record.distance_to_goal = float(m.distance_to_goal)
        record.steps = int(m.steps)
        record.extra["path_length"] = float(m.path_length)
        record.extra["shortest_path"] = float(m.shortest_path)
        record.extra["stop_called"] = bool(m.stop_called)
    except Exception as exc:  # the simulator may not have been reset
        if record.error is None:
            record.error = f"measure failed: {type(exc).__name__}: {exc}\n{traceback.format_exc()}"
            record.termination = "error"
        record.steps = state.step if state is not None else 0
    if dialogue is not None:
        record.dialogue = [dict(e) for e in dialogue.entries]
        record.nq = dialogue.nq
        record.rl = dialogue.rl
    if state is not None:
        record.rounds = [jsonable(r) for r in state.rounds]
        record.trajectory = list(state.trajectory)
        record.selected_candidate = state.target
        record.extra["notes"] = jsonable(state.notes)
        # layout 2: rounds and RCJ runs point at the dialogue instead of repeating its answers
        record.rounds, record.extra["notes"] = link_to_dialogue(
            record.dialogue, record.rounds, record.extra["notes"]
        )
        modes = getattr(getattr(state.explorer, "trace", None), "modes", None)
        if modes:
            record.extra["exploration_modes"] = dict(sorted(Counter(modes).items()))
    if getattr(user, "flipped", None) is not None:
        record.extra["user_flipped_answers"] = int(user.flipped)
    if pool is not None:
        try:
            record.pool_size = len(pool)
            used = state.descriptions if state is not None else {}
            record.candidates = [_candidate(pool.get(i), episode, used.get(i)) for i in pool.ids]
            vetting = getattr(state, "vetting", None)
            if vetting is not None:  # pool.verification: each candidate's verdict and its reason
                for cand in record.candidates:
                    cand["verification"] = vetting.verdict(int(cand["id"])).as_dict()
            selected = next(
                (int(c["instance_id"]) for c in record.candidates if c["id"] == record.selected_candidate), 0
            )
            snapshot = getattr(state, "pool_at_trigger", None)
            record.extra["pool_quality"] = jsonable(pool_quality(episode, snapshot, seen, selected))
            if vetting is not None:
                record.extra["pool_quality"]["rejected"] = sum(
                    1 for c in record.candidates if c["verification"]["status"] == "rejected"
                )
                record.extra["pool_quality"]["category_checks"] = int(vetting.checks)
            stats = dict(pool.stats())
            # wall-clock stats go to the timings so that the rest of the record is deterministic
            for key in [k for k in stats if k.endswith("_ms")]:
                record.timings[f"pool_{key[:-3]}"] = float(stats.pop(key)) / 1e3
            record.extra["pool_stats"] = jsonable(stats)
        except Exception as exc:  # never let the record's extras hide the episode's result
            record.extra["candidates_error"] = f"{type(exc).__name__}: {exc}"


def _candidate(pc: Any, episode: Episode, used_description: str | None) -> dict[str, Any]:
    # ground truth of the candidate (evaluation only): the pool's count over its detections, else
    # the majority instance id under its stored view masks
    inst = int(getattr(pc, "instance_id", 0) or 0) or majority_instance(pc.views)
    centroid = np.asarray(pc.centroid, dtype=np.float64).tolist() if len(pc.points) else None
    return {
        "id": int(pc.id),
        "position": centroid,
        "description": used_description if used_description is not None else pc.description,
        "first_seen_step": int(pc.first_seen_step),
        "views": len(pc.views),
        "detections": int(pc.detections),
        "instance_id": inst,
        "is_target": bool(inst) and inst == int(episode.goal.object_id),
        "is_distractor": bool(inst) and inst in {int(d) for d in episode.goal.distractor_ids},
    }

"""Share the pool construction stage between agents that act alike until it ends.

ProCompNav and pooled matching build their pool the same way (paper Sec. 4.2, App. A): with the
same config apart from ``agent.name``, the same episode and the same seed they take the same
actions, step for step, until the step where the pool stage first ends (99 % of ProCompNav's
steps on ProcHouse). The first of them to play an episode saves its whole episode state there
(explorer, maps, pool, user, timer, RNG states, the simulator's pose); the other loads it and plays
only its own comparison stage. Its record is the one it would have written from the start:
``scripts/compare_records.py`` finds no difference (timings and runtime aside).

A saved state is a pickle in which the objects the two runs share are named, not copied: the
run config, the episode, the simulator (its pose travels as :meth:`checkpoint` data), the model
back-ends and the current observation (rendered again on load). A state that cannot be pickled is
not saved (the other agent then plays the whole episode). Only agents that declare the same
:attr:`~procompnav.agents.base.Agent.prefix` share, and only without an observer or a progress
callback (their events of the shared steps would be missing). Loading needs a simulator with
``checkpoint``/``restore`` (ProcHouse); others never share.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import logging
import os
import pickle
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from procompnav.agents.base import Agent, EpisodeState

__all__ = ["PrefixCache", "Restored"]

log = logging.getLogger(__name__)

#: bumped whenever what a saved state holds changes: older files are then never read
FORMAT = 1


@dataclasses.dataclass
class Restored:
    """A loaded prefix: the episode state mid-step, and what the other run spent on it.

    Attributes:
        state: the episode state where the pool stage first ended.
        prefix_wall_s: wall seconds the saving run had spent on the episode by then.
        saved_by: the agent that saved it.
        load_s: seconds spent loading it here.
    """

    state: EpisodeState
    prefix_wall_s: float
    saved_by: str
    load_s: float


class _Pickler(pickle.Pickler):
    def __init__(self, file: io.BytesIO, shared: dict[int, str]) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.shared = shared

    def persistent_id(self, obj: Any) -> str | None:
        return self.shared.get(id(obj))


class _Unpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, shared: dict[str, Any]) -> None:
        super().__init__(file)
        self.shared = shared

    def persistent_load(self, pid: Any) -> Any:
        try:
            return self.shared[pid]
        except KeyError:
            raise pickle.UnpicklingError(f"the saved prefix names an unknown shared object {pid!r}") from None


def _shared_objects(state: EpisodeState, models: Any) -> dict[str, Any]:
    """The objects a saved state names instead of holding (the loading run has its own)."""
    named: dict[str, Any] = {
        "cfg": state.cfg,
        "episode": state.episode,
        "simulator": state.simulator,
        "obs": state.obs,
        "models": models,
        "dialogue_step": state.dialogue._step,
    }
    for name in ("scene_graph", "house", "navgrid"):  # the user and the explorer may hold these
        try:
            named[f"simulator.{name}"] = getattr(state.simulator, name)
        except Exception:  # noqa: BLE001 - a simulator without it has nothing to share there
            pass
    for f in dataclasses.fields(models):
        value = getattr(models, f.name)
        if value is not None:
            named[f"models.{f.name}"] = value
    return named


class PrefixCache:
    """A directory of saved prefixes, one file per (prefix, config, episode, seed).

    Args:
        directory: where the files go (created on first save).
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    # -- keys ------------------------------------------------------------------------------------
    @staticmethod
    def shares(agent: Agent, simulator: Any) -> bool:
        """Whether ``agent`` may save or load a prefix on ``simulator``."""
        return agent.prefix is not None and callable(getattr(simulator, "checkpoint", None))

    @staticmethod
    def key(agent: Agent, cfg: Any, episode: Any, seed: int) -> str:
        """The file name of an episode's prefix: the same for agents that act alike until it ends.

        Everything of the config but ``agent.name`` and the ``eval`` section (workers, output)
        enters, so a different preset, user or model never reads another's prefix.
        """
        conf = cfg.to_dict()
        conf.pop("eval", None)
        conf.get("agent", {}).pop("name", None)
        blob = json.dumps(
            {
                "format": FORMAT,
                "prefix": agent.prefix,
                "config": conf,
                "scene": str(episode.scene_id),
                "episode": str(episode.episode_id),
                "seed": int(seed),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.blake2b(blob.encode("utf-8"), digest_size=16).hexdigest()

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.pkl"

    # -- save / load -----------------------------------------------------------------------------
    def save(self, key: str, agent: Agent, state: EpisodeState, models: Any, elapsed_wall_s: float) -> bool:
        """Save ``state`` (mid-step, where the pool stage first ended) unless a file is there.

        Returns whether a file was written. Never raises: a state that cannot be saved only costs
        the other agent the shared steps.
        """
        target = self.path(key)
        if target.exists():
            return False
        shared = _shared_objects(state, models)
        ids = {id(v): k for k, v in shared.items()}
        own = {k: state.notes[k] for k in agent.own_notes if k in state.notes}
        hooks = (state.on_prefix_end, state.progress, state.observer)
        buf = io.BytesIO()
        try:
            for k in own:  # the saving agent's own notes are not part of the shared prefix
                del state.notes[k]
            state.on_prefix_end = state.progress = state.observer = None
            header = {
                "format": FORMAT,
                "saved_by": agent.name,
                "prefix_wall_s": float(elapsed_wall_s),
                "simulator": state.simulator.checkpoint(),  # type: ignore[attr-defined]
            }
            pickle.dump(header, buf, protocol=pickle.HIGHEST_PROTOCOL)  # plain data, read first
            _Pickler(buf, ids).dump(state)
        except Exception as exc:  # noqa: BLE001 - an unpicklable member: nothing shared, nothing lost
            log.debug(
                "episode %s: prefix not saved (%s: %s)", state.episode.episode_id, type(exc).__name__, exc
            )
            return False
        finally:
            state.on_prefix_end, state.progress, state.observer = hooks
            for k, v in own.items():
                state.notes[k] = v
        self.directory.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f"{target.name}.{os.getpid()}.tmp")
        tmp.write_bytes(buf.getvalue())
        os.replace(tmp, target)  # atomic: a reader sees a whole file or none
        return True

    def load(self, key: str, cfg: Any, episode: Any, simulator: Any, models: Any) -> Restored | None:
        """The saved prefix of ``key`` restored onto this run's objects, or ``None`` if there is none.

        ``simulator`` must have been reset to ``episode``; it is moved to the saved pose. A file
        that cannot be read is logged and ignored, and the simulator is reset again (the episode
        is then played from its start).
        """
        target = self.path(key)
        if not target.is_file():
            return None
        t0 = time.perf_counter()
        box: list[Any] = []
        shared: dict[str, Any] = {
            "cfg": cfg,
            "episode": episode,
            "simulator": simulator,
            "obs": None,  # replaced below by the frame rendered at the restored pose
            "models": models,
            "dialogue_step": lambda: box[0].step if box else 0,
        }
        for name in ("scene_graph", "house", "navgrid"):
            try:
                shared[f"simulator.{name}"] = getattr(simulator, name)
            except Exception:  # noqa: BLE001 - as in the saving run
                pass
        for f in dataclasses.fields(models):
            value = getattr(models, f.name)
            if value is not None:
                shared[f"models.{f.name}"] = value
        try:
            stream = io.BytesIO(target.read_bytes())
            header = pickle.load(stream)
            if not isinstance(header, dict) or header.get("format") != FORMAT:
                log.warning("prefix %s is of another format; playing the episode from its start", target)
                return None
            shared["obs"] = simulator.restore(header["simulator"])
            state = _Unpickler(stream, shared).load()
        except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: play from the start
            simulator.reset(episode)  # undo a restore: the episode starts afresh
            log.warning(
                "prefix %s not used (%s: %s); playing the episode from its start",
                target,
                type(exc).__name__,
                exc,
            )
            return None
        box.append(state)
        return Restored(
            state, float(header["prefix_wall_s"]), str(header["saved_by"]), time.perf_counter() - t0
        )

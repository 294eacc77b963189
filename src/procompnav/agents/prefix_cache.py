"""Share the pool construction stage between agents that act alike until it ends.

ProCompNav and pooled matching build their pool the same way (paper Sec. 4.2, App. A): with the
same config apart from ``agent.name`` and the comparison's settings (``rcj``), the same episode
and the same seed they take the same actions, step for step, until the step where the pool
stage first ends (99 % of ProCompNav's steps on ProcHouse). The first of them to play an episode
saves its whole episode state there (explorer, maps, pool, user, timer, RNG states, the
simulator's pose); the other loads it and plays only its own comparison stage. Its record is the one it would have written from the start:
``scripts/compare_records.py`` finds no difference (timings and runtime aside).

A saved state is a pickle in which the objects the two runs share are named, not copied: the
run config, the episode, the simulator (its pose travels as :meth:`checkpoint` data), the model
back-ends and the current observation (rendered again on load). A state that cannot be pickled is
not saved (the other agent then plays the whole episode; a warning says so once per process).
Only agents whose class declares the same :attr:`~procompnav.agents.base.Agent.prefix` share, and
only without an observer or a progress callback (their events of the shared steps would be
missing). Sharing needs a :class:`~procompnav.sim.types.CheckpointableSimulator` (ProcHouse).

The records are the same only if the back-ends answer the same on the same input (the offline
models do; a sampled remote model would not even repeat itself). A saved state is a pickle:
loading it runs code, so keep the directory where only you can write.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
import logging
import os
import pickle
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

from procompnav.agents.record import jsonable
from procompnav.sim.types import CheckpointableSimulator

if TYPE_CHECKING:
    from procompnav.agents.base import Agent, EpisodeState

__all__ = ["PrefixCache", "Restored", "declared_prefix"]

log = logging.getLogger(__name__)

#: bumped whenever what a saved state holds changes: older files are then never read
FORMAT = 1

#: config sections no step before the end of the pool stage reads: ``eval`` (workers, output)
#: and ``rcj`` (read first when the comparison starts); they do not enter a prefix's key
AFTER_PREFIX_SECTIONS = ("eval", "rcj")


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


def _shared_objects(
    cfg: Any, episode: Any, simulator: Any, obs: Any, models: Any, step_source: Any
) -> dict[str, Any]:
    """The objects a saved state names instead of holding: each run passes its own."""
    named: dict[str, Any] = {
        "cfg": cfg,
        "episode": episode,
        "simulator": simulator,
        "obs": obs,
        "models": models,
        "dialogue_step": step_source,
    }
    for name in ("scene_graph", "house", "navgrid"):  # the user and the explorer may hold these
        try:
            named[f"simulator.{name}"] = getattr(simulator, name)
        except Exception:  # noqa: BLE001 - a simulator without it has nothing to share there
            pass
    for f in dataclasses.fields(models):
        value = getattr(models, f.name)
        if value is not None:
            named[f"models.{f.name}"] = value
    return named


@functools.cache
def code_digest() -> str:
    """A digest of this installation's ``procompnav`` sources: a saved state is read by the same code."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.blake2b(digest_size=16)
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode("utf-8"))
        h.update(path.read_bytes())
    return h.hexdigest()


_WARNED: set[str] = set()


def declared_prefix(cls: type) -> str | None:
    """The :attr:`~procompnav.agents.base.Agent.prefix` that ``cls`` declares itself, or ``None``.

    An inherited one does not count: a subclass (a plug-in) may act otherwise before the trigger.
    """
    prefix = cls.__dict__.get("prefix")
    return None if prefix is None else str(prefix)


def _warn_once(message: str) -> None:
    """Log ``message`` as a warning the first time in this process (once per run, not per episode)."""
    if message not in _WARNED:
        _WARNED.add(message)
        log.warning("%s", message)


class PrefixCache:
    """A directory of saved prefixes, one file per (prefix, code, config, episode, seed).

    Args:
        directory: where the files go (created on first save).
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    # -- keys ------------------------------------------------------------------------------------
    @staticmethod
    def shares(agent: Agent, simulator: Any) -> bool:
        """Whether ``agent`` may save or load a prefix on ``simulator``.

        Only a class that declares :attr:`~procompnav.agents.base.Agent.prefix` itself shares: a
        subclass (a plug-in) may act otherwise before the trigger and has to declare it again.
        """
        return declared_prefix(type(agent)) is not None and isinstance(simulator, CheckpointableSimulator)

    @staticmethod
    def key(agent: Agent, cfg: Any, episode: Any, seed: int) -> str:
        """The file name of an episode's prefix: the same for agents that act alike until it ends.

        Everything of the config but ``agent.name``, the ``eval`` section (workers, output) and
        the ``rcj`` section enters, so a preset, user or model that changes anything outside
        ``rcj`` never reads another's prefix; so do the episode's contents and a digest of the
        package's sources (another version of the code never reads it either). The house is
        checked when the state is restored. The comparison's settings (``rcj``: policy, budget, τ,
        the belief policy's options) are read only once the comparison starts, after the prefix
        (agents/procompnav.py, agents/pooled.py), so RCJ variants and ablations share one pool
        stage.
        """
        conf = cfg.to_dict()
        for section in AFTER_PREFIX_SECTIONS:
            conf.pop(section, None)
        conf.get("agent", {}).pop("name", None)
        blob = json.dumps(
            {
                "format": FORMAT,
                "code": code_digest(),
                "prefix": agent.prefix,
                "config": conf,
                "episode": jsonable(episode),
                "seed": int(seed),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.blake2b(blob.encode("utf-8"), digest_size=16).hexdigest()

    def path(self, key: str) -> Path:
        """The file of ``key``."""
        return self.directory / f"{key}.pkl"

    # -- save / load -----------------------------------------------------------------------------
    def save(self, key: str, agent: Agent, state: EpisodeState, models: Any, elapsed_wall_s: float) -> bool:
        """Save ``state`` (mid-step, where the pool stage first ended) unless a file is there.

        Returns whether a file was written. Never raises: a state that cannot be pickled or
        written (a full disk) only costs the other agent the shared steps, with a warning once
        per process. The time it takes goes to ``timings.prefix_save``.
        """
        target = self.path(key)
        if target.exists():
            return False
        t0 = time.perf_counter()
        try:
            return self._write(target, agent, state, models, elapsed_wall_s)
        finally:
            state.timer.seconds["prefix_save"] += time.perf_counter() - t0

    def _write(
        self, target: Path, agent: Agent, state: EpisodeState, models: Any, elapsed_wall_s: float
    ) -> bool:
        shared = _shared_objects(
            state.cfg, state.episode, state.simulator, state.obs, models, state.dialogue.step_source
        )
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
            _warn_once(
                "the pool stage's state cannot be saved, so each agent plays its episodes from the "
                f"start ({type(exc).__name__}: {exc})"
            )
            return False
        finally:
            state.on_prefix_end, state.progress, state.observer = hooks
            for k, v in own.items():
                state.notes[k] = v
        tmp = target.with_name(f"{target.name}.{uuid.uuid4().hex}.tmp")  # unique across hosts too
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            tmp.write_bytes(buf.getvalue())
            os.replace(tmp, target)  # atomic: a reader sees a whole file or none
        except OSError as exc:  # e.g. a full disk
            tmp.unlink(missing_ok=True)
            _warn_once(
                f"the pool stage's state cannot be written to {self.directory} ({type(exc).__name__}: {exc})"
            )
            return False
        return True

    def load(self, key: str, cfg: Any, episode: Any, simulator: Any, models: Any) -> Restored | None:
        """The saved prefix of ``key`` restored onto this run's objects, or ``None``.

        ``simulator`` must have been reset to ``episode``; it is moved to the saved pose. A file
        that cannot be used (damaged, another format, another house under the same scene id) is
        logged and deleted, and ``None`` is returned: the caller must then reset the simulator
        again and play the episode from its start (which saves a new file).
        """
        target = self.path(key)
        if not target.is_file():
            return None
        t0 = time.perf_counter()
        box: list[Any] = []
        # "obs" is filled below with the frame rendered at the restored pose
        shared = _shared_objects(cfg, episode, simulator, None, models, lambda: box[0].step if box else 0)
        try:
            stream = io.BytesIO(target.read_bytes())
            header = pickle.load(stream)
            if not isinstance(header, dict) or header.get("format") != FORMAT:
                raise pickle.UnpicklingError(f"not a saved prefix of format {FORMAT}")
            shared["obs"] = simulator.restore(header["simulator"])
            state = _Unpickler(stream, shared).load()
        except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: play from the start
            log.warning(
                "prefix %s not used (%s: %s); playing the episode from its start",
                target,
                type(exc).__name__,
                exc,
            )
            target.unlink(missing_ok=True)
            return None
        box.append(state)
        return Restored(
            state, float(header["prefix_wall_s"]), str(header["saved_by"]), time.perf_counter() - t0
        )

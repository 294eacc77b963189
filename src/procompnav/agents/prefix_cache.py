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
models do; a sampled remote model would not even repeat itself).

A saved state is a pickle, and loading a pickle runs code, so the cache reads only what it wrote
itself, for this user (docs/trust.md):

- the directory must be the user's own and writable by nobody else (not group- or
  world-writable, not another uid's); otherwise :class:`~procompnav.errors.UntrustedCache` is
  raised before anything is read (the CLI exits 2). A new directory is made ``0700``.
- a random 32-byte key, ``DIR/hmac-key`` (``0600``, made with ``O_EXCL``), signs every file with
  HMAC-SHA256; a file whose signature does not check out (planted, damaged, of another key) is
  never unpickled: it is logged as refused and moved aside as ``NAME.pkl.refused``.
- each file names the identity it was saved for (its :meth:`PrefixCache.key`: code, config
  before the comparison, episode, seed); a file of another identity under this name is refused.

A directory that cannot be used (a file, read-only, gone) costs only the sharing: one warning,
and each agent plays its episodes from the start.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import hmac
import io
import json
import logging
import os
import pickle
import secrets
import stat
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

from procompnav.agents.record import jsonable
from procompnav.errors import UntrustedCache
from procompnav.sim.types import CheckpointableSimulator

if TYPE_CHECKING:
    from procompnav.agents.base import Agent, EpisodeState

__all__ = ["KEY_FILE", "PrefixCache", "Restored", "declared_prefix", "usable_prefix_dir"]

log = logging.getLogger(__name__)

#: bumped whenever what a saved state holds changes: older files are then never read
FORMAT = 2

#: the first bytes of every saved file; the HMAC-SHA256 of the rest (32 bytes) follows
MAGIC = b"procompnav-prefix-%d\n" % FORMAT

#: the cache's signing key, in its directory (32 random bytes, mode 0600)
KEY_FILE = "hmac-key"
_KEY_BYTES = 32
_TAG_BYTES = hashlib.sha256().digest_size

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


class _Refused(Exception):
    """A file this cache did not write for this key (the reason is the message)."""


def _check_directory(directory: Path) -> None:
    """Raise :class:`UntrustedCache` if ``directory`` is another user's or others can write it."""
    st = directory.stat()  # through a link: the directory the files are in
    _check_mode(directory, st, "prefix cache")


def _check_mode(path: Path, st: os.stat_result, what: str) -> None:
    """Raise :class:`UntrustedCache` unless ``path`` (stat ``st``) is this user's and others cannot write it.

    A key file must not be readable by others either (it signs the files). POSIX only: Windows
    has no uid or mode bits to check.
    """
    if not hasattr(os, "getuid"):
        return
    uid = os.getuid()
    if st.st_uid != uid:
        raise UntrustedCache(
            path,
            f"{what} {path} belongs to uid {st.st_uid}, not to you (uid {uid}): a prefix is a pickle "
            "and loading it runs code, so the cache reads only a directory of your own. Use one "
            "(e.g. mkdir -m 700 ~/procompnav-prefixes)",
        )
    is_key = not stat.S_ISDIR(st.st_mode)
    others = st.st_mode & (0o077 if is_key else 0o022)
    if others:
        fix = f"chmod 600 {path}" if is_key else f"chmod go-w {path}"
        can = "read or written" if is_key else "written"
        raise UntrustedCache(
            path,
            f"{what} {path} can be {can} by others (mode {stat.S_IMODE(st.st_mode):o}): a file "
            f"planted there would run code when it is loaded. Make it yours alone ({fix}) or use "
            "another directory (e.g. mkdir -m 700 ~/procompnav-prefixes)",
        )


def _read_key(path: Path) -> bytes:
    """The key in ``path``, checked to be this user's alone (a half-written one is waited for)."""
    for attempt in range(50):  # another worker may be writing it right now (a few bytes)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        try:
            _check_mode(path, os.fstat(fd), "prefix cache key")
            key = os.read(fd, _KEY_BYTES + 1)
        finally:
            os.close(fd)
        if len(key) == _KEY_BYTES:
            return key
        if len(key) > _KEY_BYTES or attempt == 49:
            break
        time.sleep(0.02)
    raise UntrustedCache(
        path,
        f"prefix cache key {path} is damaged ({len(key)} bytes, not {_KEY_BYTES}); delete the "
        f"directory {path.parent} (its prefixes are only a cache) and run again",
    )


def _open_key(directory: Path) -> bytes:
    """The directory's key, made here (random, ``0600``, ``O_EXCL``) if it has none yet."""
    path = directory / KEY_FILE
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
    except FileExistsError:
        return _read_key(path)
    try:
        key = secrets.token_bytes(_KEY_BYTES)
        os.write(fd, key)
        os.fsync(fd)
    finally:
        os.close(fd)
    return key


def usable_prefix_dir(directory: str | Path | None) -> str | None:
    """``directory`` if a :class:`PrefixCache` can keep its prefixes there, else ``None`` (warned once).

    The runner calls it once before any worker starts, so a directory others can write stops
    the run before anything runs, and an unusable one (a file, read-only) costs one warning.

    Raises:
        UntrustedCache: the directory (or its key) is another user's, or others can write it.
    """
    if directory is None:
        return None
    return str(directory) if PrefixCache(directory).usable else None


class PrefixCache:
    """A directory of saved prefixes, one file per (prefix, code, config, episode, seed).

    Opening it checks the directory (module docstring) and reads or makes its key.

    Args:
        directory: where the files go (made ``0700`` if missing).

    Raises:
        UntrustedCache: the directory (or its key) is another user's, or others can write it.
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self._secret: bytes | None = None
        try:
            self.directory.mkdir(mode=0o700, parents=True, exist_ok=True)
            _check_directory(self.directory)
            self._secret = _open_key(self.directory)
        except OSError as exc:  # a file, a read-only place: no sharing, the episodes run alike
            why = (
                "it is not a directory"
                if isinstance(exc, FileExistsError)
                else f"{type(exc).__name__}: {exc}"
            )
            _warn_once(
                f"the prefix cache {self.directory} cannot be used ({why}); each agent plays its "
                "episodes from the start"
            )

    @property
    def usable(self) -> bool:
        """Whether prefixes can be read here (the directory and its key are there)."""
        return self._secret is not None

    def holds(self, key: str) -> bool:
        """Whether a file of ``key`` is there (never raises)."""
        try:
            return self.usable and self.path(key).is_file()
        except OSError:
            return False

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
        if not self.usable or self.holds(key):
            return False
        t0 = time.perf_counter()
        try:
            return self._write(key, agent, state, models, elapsed_wall_s)
        finally:
            state.timer.seconds["prefix_save"] += time.perf_counter() - t0

    def _write(self, key: str, agent: Agent, state: EpisodeState, models: Any, elapsed_wall_s: float) -> bool:
        """Pickle ``state`` into ``key``'s file, signed; never raises (a failure is one warning)."""
        assert self._secret is not None, "save() checks usable first"
        target = self.path(key)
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
                "key": key,  # the identity it is saved for: load() refuses it under another name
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
        payload = buf.getvalue()
        tag = hmac.new(self._secret, MAGIC + payload, hashlib.sha256).digest()
        tmp = target.with_name(f"{target.name}.{uuid.uuid4().hex}.tmp")  # unique across hosts too
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "wb") as fh:
                fh.write(MAGIC + tag + payload)
            os.replace(tmp, target)  # atomic: a reader sees a whole file or none
        except OSError as exc:  # a full disk, a read-only or vanished directory
            with contextlib.suppress(OSError):  # e.g. NotADirectoryError: there is no tmp to remove
                tmp.unlink(missing_ok=True)
            _warn_once(  # once per directory and cause: the message names no file
                f"the pool stage's state cannot be written to {self.directory} "
                f"({type(exc).__name__}: {exc.strerror or exc}); each agent plays its episodes from the start"
            )
            return False
        return True

    def _verified(self, data: bytes, key: str) -> bytes:
        """The pickled payload of a file's ``data``, once its signature proves this cache wrote it."""
        assert self._secret is not None, "load() checks usable first"
        if not data.startswith(MAGIC) or len(data) < len(MAGIC) + _TAG_BYTES:
            raise _Refused(
                f"it is not a signed prefix of format {FORMAT}: this cache did not write it for you "
                "(or it is damaged, or older)"
            )
        tag, payload = data[len(MAGIC) : len(MAGIC) + _TAG_BYTES], data[len(MAGIC) + _TAG_BYTES :]
        if not hmac.compare_digest(tag, hmac.new(self._secret, MAGIC + payload, hashlib.sha256).digest()):
            raise _Refused(
                f"its signature does not match the key {self.directory / KEY_FILE}: this cache did "
                "not write it for you (or it is damaged)"
            )
        return payload

    def _refuse(self, target: Path, reason: str) -> None:
        """Log that ``target`` is refused and move it aside (``.refused``): kept, never read again."""
        aside = target.with_name(f"{target.name}.refused")
        try:
            os.replace(target, aside)
            where = f"moved to {aside}"
        except OSError as exc:
            where = f"left in place ({type(exc).__name__}: {exc})"
        log.warning(
            "prefix %s refused, not loaded: %s; %s; playing the episode from its start", target, reason, where
        )

    def load(self, key: str, cfg: Any, episode: Any, simulator: Any, models: Any) -> Restored | None:
        """The saved prefix of ``key`` restored onto this run's objects, or ``None``.

        ``simulator`` must have been reset to ``episode``; it is moved to the saved pose. A file
        whose signature does not check out, or that was saved for another key, is never
        unpickled: it is logged as refused and moved aside (``NAME.pkl.refused``). One that
        passes but cannot be used (another house under the same scene id) is logged and deleted.
        Either way ``None`` is returned: the caller must then reset the simulator again and
        play the episode from its start (which saves a new file).
        """
        target = self.path(key)
        if not self.holds(key):
            return None
        t0 = time.perf_counter()
        box: list[Any] = []
        # "obs" is filled below with the frame rendered at the restored pose
        shared = _shared_objects(cfg, episode, simulator, None, models, lambda: box[0].step if box else 0)
        try:
            payload = self._verified(target.read_bytes(), key)
            stream = io.BytesIO(payload)
            header = pickle.load(stream)  # signed by this cache: its own data
            if not isinstance(header, dict) or header.get("format") != FORMAT:
                raise pickle.UnpicklingError(f"not a saved prefix of format {FORMAT}")
            if header.get("key") != key:
                raise _Refused(f"it was saved for another identity ({header.get('key')}), not for {key}")
            shared["obs"] = simulator.restore(header["simulator"])
            state = _Unpickler(stream, shared).load()
        except _Refused as exc:  # not this cache's file for this key: never unpickled, kept aside
            self._refuse(target, str(exc))
            return None
        except Exception as exc:  # noqa: BLE001 - our own file, but unusable: play from the start
            log.warning(
                "prefix %s not used (%s: %s); playing the episode from its start",
                target,
                type(exc).__name__,
                exc,
            )
            with contextlib.suppress(OSError):
                target.unlink(missing_ok=True)
            return None
        box.append(state)
        return Restored(
            state, float(header["prefix_wall_s"]), str(header["saved_by"]), time.perf_counter() - t0
        )

"""The per-episode JSONL record store of a run: durable appends, crash-tolerant reads, resume keys.

One JSON object per line, one line per finished episode, appended by a single writer (the parent
process; workers send their records to it) and flushed and fsynced as each episode ends. A run
killed mid-write leaves at most one truncated last line; :meth:`RecordStore.open` drops it with a
warning and truncates the file back to the last complete record, so the episode is simply re-run.
A write that fails (a full disk) is undone at once: the file is cut back to its last complete
record and :class:`~procompnav.errors.OutputError` says what happened; re-running resumes exactly.

Both readers (:func:`read_records`, :class:`RecordStore`) return records in the current layout
(``procompnav.agents.record.RECORD_VERSION``): a record of an older layout is upgraded as it is
read (:func:`~procompnav.agents.record.upgrade_record`), so reports, tables and a resumed run see
one layout; the file itself is never rewritten for that.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from procompnav.agents.record import jsonable, upgrade_record
from procompnav.errors import EvaluationError
from procompnav.eval.rundir import output_error

__all__ = ["RECORDS_FILE", "RecordStore", "dumps_record", "read_records", "record_key"]

logger = logging.getLogger(__name__)

RECORDS_FILE = "episodes.jsonl"
LOCK_FILE = ".episodes.lock"

RecordKey = tuple[str, str, int]


def record_key(record: dict[str, Any]) -> RecordKey:
    """The identity of a record for resume: (episode_id, agent, per-episode seed)."""
    return (str(record["episode_id"]), str(record.get("agent", "")), int(record.get("seed", 0)))


def dumps_record(record: dict[str, Any]) -> str:
    """One record as a single strict-JSON line (no trailing newline), through :func:`jsonable`."""
    return json.dumps(jsonable(record), sort_keys=True, allow_nan=False)


def _scan(path: Path) -> tuple[list[dict[str, Any]], int, str]:
    """Parse ``path``; return (records, byte length of the good prefix, tail state).

    The tail state is ``"ok"``, ``"truncated"`` (an unparseable last line, dropped) or
    ``"no_newline"`` (a complete last record whose newline is missing).

    Raises:
        EvaluationError: a line other than the last is not valid JSON (the file was edited or
            written by something else; refusing is safer than silently dropping episodes).
    """
    data = path.read_bytes()
    records: list[dict[str, Any]] = []
    good_end = 0
    pos = 0
    lines = data.split(b"\n")
    for i, raw in enumerate(lines):
        is_last = i == len(lines) - 1
        end = pos + len(raw) + (0 if is_last else 1)
        if raw.strip():
            try:
                obj = json.loads(raw)
                if not isinstance(obj, dict) or "episode_id" not in obj:
                    raise ValueError("not an episode record")
            except ValueError as exc:
                if is_last:
                    return records, good_end, "truncated"
                raise EvaluationError(
                    f"{path}: line {i + 1} is not a valid episode record ({exc}); only the last line may "
                    "be truncated by a crash. Fix or remove that line, then re-run."
                ) from None
            obj = _current_layout(obj, path, i + 1)
            if is_last:
                # A complete object without its newline: keep it, the writer adds the newline.
                records.append(obj)
                return records, len(data), "no_newline"
            records.append(obj)
        good_end = end
        pos = end
    return records, good_end, "ok"


def _current_layout(record: dict[str, Any], path: Path, line: int) -> dict[str, Any]:
    """``record`` upgraded to the current layout, or a clear refusal for a newer one."""
    try:
        return upgrade_record(record)
    except ValueError as exc:
        raise EvaluationError(f"{path}: line {line}: {exc}") from None


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Read the records of a JSONL file (or of ``RUN_DIR/episodes.jsonl``), never modifying it.

    A truncated last line is skipped with a warning; so is a second record with the key of an
    earlier one (the first is kept), exactly as :class:`RecordStore` does when a run resumes.
    """
    path = Path(path)
    if path.is_dir():
        path = path / RECORDS_FILE
    if not path.exists():
        raise EvaluationError(f"no records at {path}; run `procompnav eval ... --out {path.parent}` first")
    records, _, tail = _scan(path)
    if tail == "truncated":
        logger.warning("%s: ignoring a truncated last line (the run was interrupted)", path)
    return _unique(records, path)


def _unique(records: Iterable[dict[str, Any]], path: Path) -> list[dict[str, Any]]:
    """The records with one per :func:`record_key`, the first kept (what resume and reports count).

    A duplicate can only come from an outside edit (a concatenated or hand-merged file); resume
    skips the episode, so reports must count it once too.
    """
    seen: set[RecordKey] = set()
    out: list[dict[str, Any]] = []
    for rec in records:
        key = record_key(rec)
        if key in seen:
            logger.warning("%s: duplicate record for %s ignored (the first is kept)", path, key)
            continue
        seen.add(key)
        out.append(rec)
    return out


class RecordStore:
    """Append-only JSONL store for one run directory, with a single-writer lock.

    Use as a context manager; the lock (``fcntl.flock`` where available) makes a second
    ``evaluate`` on the same run dir fail fast instead of interleaving lines.

    Example:
        >>> import tempfile
        >>> with RecordStore(tempfile.mkdtemp()) as store:
        ...     _ = store.append({"episode_id": "e1", "agent": "procompnav", "seed": 3})
        ...     sorted(store.keys())
        [('e1', 'procompnav', 3)]
    """

    def __init__(self, run_dir: str | Path, fsync: bool = True) -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / RECORDS_FILE
        self.fsync = fsync
        self._records: list[dict[str, Any]] = []
        self._keys: set[RecordKey] = set()
        self._fh: Any = None
        self._lock_fh: Any = None

    # -- lifecycle -----------------------------------------------------------------------------
    def __enter__(self) -> RecordStore:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Take the lock, load existing records, repair a truncated tail, open for appending.

        Raises:
            EvaluationError: another writer holds the lock; a line other than the last is broken.
            OutputError: the run dir or its records cannot be written.
        """
        try:
            self.run_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise output_error(self.run_dir, exc) from None
        self._acquire_lock()
        try:
            self._load()
            self._fh = open(self.path, "ab", buffering=0)
        except OSError as exc:
            self.close()
            raise output_error(self.path, exc) from None

    def _load(self) -> None:
        if not self.path.exists():
            return
        records, good_end, tail = _scan(self.path)
        size = self.path.stat().st_size
        if tail == "truncated":
            logger.warning(
                "%s: dropping a truncated last line (%d bytes) left by an interrupted run; "
                "that episode will be run again",
                self.path,
                size - good_end,
            )
            with open(self.path, "r+b") as fh:
                fh.truncate(good_end)
                fh.flush()
                os.fsync(fh.fileno())
        elif tail == "no_newline":
            # Complete last object without a newline: add it so the next append starts cleanly.
            with open(self.path, "ab") as fh:
                fh.write(b"\n")
        self._records = _unique(records, self.path)
        self._keys = {record_key(r) for r in self._records}

    def close(self) -> None:
        """Close the file and release the lock."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        if self._lock_fh is not None:
            self._lock_fh.close()
            self._lock_fh = None

    def _acquire_lock(self) -> None:
        try:
            self._lock_fh = open(self.run_dir / LOCK_FILE, "a")
        except OSError as exc:
            raise output_error(self.run_dir / LOCK_FILE, exc) from None
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: rely on the single-writer design alone
            return
        try:
            fcntl.flock(self._lock_fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_fh.close()
            self._lock_fh = None
            raise EvaluationError(
                f"another evaluation is writing to {self.run_dir}; wait for it or use another --out"
            ) from None

    # -- content -------------------------------------------------------------------------------
    def keys(self) -> set[RecordKey]:
        """Keys of the records already stored."""
        return set(self._keys)

    def __contains__(self, key: RecordKey) -> bool:
        return key in self._keys

    def __len__(self) -> int:
        return len(self._records)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(list(self._records))

    def records(self) -> list[dict[str, Any]]:
        """All stored records, in file order."""
        return list(self._records)

    @property
    def last(self) -> dict[str, Any] | None:
        """The last record in the store, as stored (after the strict-JSON round trip)."""
        return self._records[-1] if self._records else None

    def append(self, record: dict[str, Any]) -> bool:
        """Write one record as a line, flush and (if enabled) fsync; skip a key already stored.

        Returns:
            ``True`` if written, ``False`` if the key was already recorded.

        Raises:
            OutputError: the line could not be written (a full disk): the file is cut back to the
                records before it, so a re-run resumes exactly.
        """
        if self._fh is None:
            raise EvaluationError("RecordStore.append called on a closed store")
        key = record_key(record)
        if key in self._keys:
            return False
        line = dumps_record(record) + "\n"
        data = line.encode("utf-8")
        fd = self._fh.fileno()
        start = os.lseek(fd, 0, os.SEEK_END)
        try:
            view = memoryview(data)
            while view:  # a raw write may write less than asked
                view = view[os.write(fd, view) :]
            if self.fsync:
                os.fsync(fd)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, start)  # no half line: the records before it stay whole
            raise output_error(self.path, exc) from None
        self._keys.add(key)
        self._records.append(json.loads(line))
        return True

    def move_aside(self, folder: str | Path) -> None:
        """Move the records file into ``folder`` and go on with an empty store (``--force``)."""
        if self._fh is not None:
            self._fh.close()
        if self.path.exists():
            os.replace(self.path, Path(folder) / RECORDS_FILE)
        self._records, self._keys = [], set()
        self._fh = open(self.path, "ab", buffering=0)

    def remove(self, keys: Iterable[RecordKey]) -> int:
        """Rewrite the file without the given keys (atomically); returns how many were removed.

        Raises:
            OutputError: the new file cannot be written; the old one is left as it was.
        """
        drop = set(keys) & self._keys
        if not drop:
            return 0
        kept = [r for r in self._records if record_key(r) not in drop]
        tmp = self.path.with_suffix(".jsonl.tmp")
        try:
            with open(tmp, "w", encoding="utf-8") as fh:
                for rec in kept:
                    fh.write(dumps_record(rec) + "\n")
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise output_error(self.path, exc) from None
        if self._fh is not None:
            self._fh.close()
        os.replace(tmp, self.path)
        self._fh = open(self.path, "ab", buffering=0)
        self._records = kept
        self._keys = {record_key(r) for r in kept}
        return len(drop)

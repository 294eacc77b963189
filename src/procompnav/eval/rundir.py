"""The files that describe a run directory: ``run.json`` (identity), ``config.yaml``, versions.

``run.json`` holds what makes two runs the same run: the config minus execution settings
(:data:`procompnav.eval.config.EXECUTION_FIELDS`), the dataset, agent, seed and user, and its
digest, the run id (:func:`run_id`), which every record of the run carries too (``run_id``).
Resuming into a run dir whose identity differs is refused, unless forced: then the old run moves
aside. So are records of another run id, whether or not ``run.json`` is there, and records without
a run id (written before records carried it) unless ``run.json`` vouches for them
(:func:`check_run_dir`); a report refuses a run dir whose records come from several runs
(:func:`check_run_records`). docs/runs.md tells what a user sees in each case.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import logging
import os
import platform
import sys
import tempfile
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from procompnav.backends.remote.config import ChatEndpointConfig
from procompnav.cfg import to_dict
from procompnav.errors import EvaluationError, OutputError
from procompnav.eval.config import EXECUTION_FIELDS

__all__ = [
    "CONFIG_FILE",
    "RUN_FILE",
    "RUN_ID_FIELD",
    "SUMMARY_FILE",
    "check_out_dir",
    "check_run_dir",
    "check_run_records",
    "identity_diff",
    "output_error",
    "prepare_out_dir",
    "read_run_meta",
    "run_id",
    "run_identity",
    "versions",
    "write_atomic",
]

logger = logging.getLogger(__name__)

CONFIG_FILE = "config.yaml"
RUN_FILE = "run.json"
SUMMARY_FILE = "summary.json"
#: the record field (and ``run.json`` field) that holds the run id of the run that wrote it
RUN_ID_FIELD = "run_id"


def run_identity(
    cfg: Any, dataset: str, agent: str, seed: int, user: Any, episodes_dir: Any
) -> dict[str, Any]:
    """What identifies a run; two calls with equal identities produce the same records."""
    conf = to_dict(cfg)
    conf["eval"] = {k: v for k, v in conf.get("eval", {}).items() if k not in EXECUTION_FIELDS}
    return {
        "config": conf,
        "dataset": dataset,
        "agent": agent,
        "seed": int(seed),
        "user": user if (user is None or isinstance(user, str)) else type(user).__name__,
        "episodes_dir": None if episodes_dir is None else str(episodes_dir),
    }


def _normalised(identity: dict[str, Any]) -> dict[str, Any]:
    """The identity as runs are compared.

    ``user: None`` means the configured ``user.kind``: ``--user oracle`` resumes a run without it.
    The chat servers' execution settings (:attr:`ChatEndpointConfig.EXECUTION_FIELDS`: address,
    key variable, timeouts, retries) are left out: ``--shard`` parts of one run served at other
    ports are one run, and a run resumes against a server that moved.
    """
    conf = identity.get("config")
    if isinstance(conf, dict):
        remote = (conf.get("models") or {}).get("remote")
        if isinstance(remote, dict):
            endpoints = {
                role: {k: v for k, v in ep.items() if k not in ChatEndpointConfig.EXECUTION_FIELDS}
                if isinstance(ep, dict)
                else ep
                for role, ep in remote.items()
            }
            conf = {**conf, "models": {**conf["models"], "remote": endpoints}}
            identity = {**identity, "config": conf}
        if identity.get("user") is None:
            kind = conf.get("user", {}).get("kind")
            if kind is not None:
                return {**identity, "user": kind}
    return identity


def run_id(identity: dict[str, Any]) -> str:
    """The digest of a run identity (16 hex digits): equal for equal identities, in any process.

    The identity is read as ``run.json`` stores it (a JSON round trip) and normalised as
    :func:`identity_diff` compares it, so a run started without ``--user`` and resumed with the
    configured ``--user oracle`` keeps its id.

    Example:
        >>> a = {"config": {"user": {"kind": "oracle"}}, "agent": "procompnav", "seed": 0, "user": None}
        >>> run_id(a) == run_id({**a, "user": "oracle"}), run_id(a) == run_id({**a, "seed": 1})
        (True, False)
    """
    stored = json.loads(json.dumps(identity, sort_keys=True, default=str))
    text = json.dumps(_normalised(stored), sort_keys=True, separators=(",", ":"))
    return hashlib.blake2b(text.encode("utf-8"), digest_size=8).hexdigest()


def _diff(a: Any, b: Any, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _diff(a.get(k), b.get(k), f"{path}.{k}" if path else str(k))
        return out
    return [] if a == b else [f"{path}: recorded {a!r}, now {b!r}"]


def identity_diff(recorded: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """The fields in which two run identities differ, as ``"field: recorded X, now Y"`` lines."""
    return _diff(_normalised(recorded), _normalised(now))


def read_run_meta(run_dir: Path) -> dict[str, Any]:
    """The content of ``run_dir/run.json`` (``{}`` when there is none).

    Raises:
        EvaluationError: the file is not a JSON object (edited by hand or half-copied).
    """
    path = run_dir / RUN_FILE
    if not path.exists():
        return {}
    try:
        meta: Any = json.loads(path.read_text(encoding="utf-8"))
        problem = "" if isinstance(meta, dict) else f"a JSON {type(meta).__name__}, not an object"
    except (OSError, ValueError) as exc:
        problem = str(exc)
    if problem:
        raise EvaluationError(
            f"{path} is not a valid run description ({problem}); restore it, or delete it only if "
            "the records in this directory came from the command you are running now"
        )
    return meta


def check_run_dir(
    out: Path,
    identity: dict[str, Any],
    cfg: Any,
    label: str | None,
    force: bool,
    records: Sequence[dict[str, Any]] = (),
) -> Path | None:
    """Refuse a run dir holding another run (unless ``force``), then write ``run.json`` and ``config.yaml``.

    Another run is there when ``run.json``'s identity differs from ``identity``, when a record in
    ``records`` (those already in the dir) carries another run id, or when records carry no run
    id (written before records carried it) and no ``run.json`` says which run wrote them. Records
    without a run id are adopted, with a warning, when ``run.json`` matches: that file is the
    only evidence left of which run they came from.

    With ``force``, the other run's files (``run.json``, ``config.yaml``, ``summary.json``,
    ``maps/``, ``recordings/``) move into a new ``out/replaced-<UTC time>/`` folder; the caller moves the records
    there too (:meth:`~procompnav.eval.records.RecordStore.move_aside`), so one run dir never
    holds the records of two runs.

    Returns:
        The folder the other run's files went to, or ``None`` when nothing was replaced.

    Raises:
        EvaluationError: another run is there; the message lists the differing fields or the
            records' run ids, and says what ``--force`` does.
    """
    import yaml

    run_file = out / RUN_FILE
    backup: Path | None = None
    own = run_id(identity)
    has_meta = run_file.exists()
    diffs = identity_diff(read_run_meta(out).get("identity", {}), identity) if has_meta else []
    foreign = Counter(str(r[RUN_ID_FIELD]) for r in records if r.get(RUN_ID_FIELD) not in (None, own))
    unmarked = sum(1 for r in records if r.get(RUN_ID_FIELD) is None)
    reasons = list(diffs)
    if foreign:
        reasons.append(
            f"{sum(foreign.values())} record(s) written by another run ({_ids(foreign)}); this run is {own}"
        )
    if unmarked and not has_meta:
        reasons.append(
            f"{unmarked} record(s) without a run id (written by an older procompnav) and no {RUN_FILE} "
            "to say which run wrote them"
        )
    if reasons and not force:
        what = "a run with a different configuration" if diffs else "records of another run"
        shown = "\n  ".join(reasons[:10])
        raise EvaluationError(
            f"{out} holds {what}:\n  {shown}\n"
            "Use another --out for a new run, or --force to move that run's records aside "
            f"(into {out / 'replaced-<time>'}) and start the new run here."
        )
    if reasons:
        backup = _move_aside(out)
        logger.warning(
            "%s held another run (%s); --force moved its records and summary to %s",
            out,
            "; ".join(reasons[:3]) + ("; ..." if len(reasons) > 3 else ""),
            backup,
        )
    elif unmarked:
        logger.warning(
            "%s: adopting %d record(s) without a run id (written by an older procompnav) because %s "
            "describes this run; records written from now on carry run id %s",
            out,
            unmarked,
            run_file,
            own,
        )
    out.mkdir(parents=True, exist_ok=True)
    meta = {"identity": identity, RUN_ID_FIELD: own, "label": label, "versions": versions()}
    write_atomic(run_file, json.dumps(meta, indent=2, sort_keys=True, default=str))
    write_atomic(out / CONFIG_FILE, yaml.safe_dump(to_dict(cfg), sort_keys=False))
    return backup


def _ids(counts: Counter[str]) -> str:
    """``"3 by run 1a2b..., 1 by run 3c4d..."``, the most frequent first."""
    return ", ".join(f"{n} by run {rid}" for rid, n in counts.most_common(3)) + (
        ", ..." if len(counts) > 3 else ""
    )


def check_run_records(run_dir: Path, records: Sequence[dict[str, Any]], meta: dict[str, Any]) -> None:
    """Refuse a run dir whose records come from more than one run (a report reads one run per dir).

    The records' run ids must be one (records without one, written by an older procompnav, are
    counted with it), equal to ``run.json``'s ``run_id`` where it has one, and the records must
    be of one agent (all that tells the runs of old records apart).

    Raises:
        EvaluationError: the message names the dir, the runs or agents found, and what to do.
    """
    ids = Counter(str(r[RUN_ID_FIELD]) for r in records if r.get(RUN_ID_FIELD) is not None)
    agents = sorted({str(r.get("agent", "")) for r in records})
    expected = meta.get(RUN_ID_FIELD)
    problems = []
    if len(ids) > 1:
        problems.append(f"records of {len(ids)} runs ({_ids(ids)})")
    elif ids and expected is not None and set(ids) != {str(expected)}:
        problems.append(f"records of run {next(iter(ids))}, but its {RUN_FILE} describes run {expected}")
    if len(agents) > 1:
        problems.append(f"records of the agents {agents}")
    if problems:
        raise EvaluationError(
            f"{run_dir} mixes the records of different runs: {'; '.join(problems)}. A report reads "
            "one run per directory: move the other run's records into a directory of their own, or "
            "re-run the run you want there with `procompnav eval ... --force` (it moves the others aside)"
        )


def _move_aside(out: Path) -> Path:
    """Move a run's description, summary and maps into a fresh ``out/replaced-<UTC time>[-k]/``."""
    import time

    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    backup = out / f"replaced-{stamp}"
    k = 1
    while backup.exists():
        k += 1
        backup = out / f"replaced-{stamp}-{k}"
    backup.mkdir(parents=True)
    for name in (RUN_FILE, CONFIG_FILE, SUMMARY_FILE, "maps", "recordings"):
        if (out / name).exists():
            os.replace(out / name, backup / name)
    return backup


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half-written).

    Raises:
        OutputError: the file cannot be written (disk full, read-only); the temporary file is
            removed and ``path`` keeps its old content.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise output_error(path, exc) from None


def output_error(path: Path | str, exc: OSError) -> OutputError:
    """The :class:`OutputError` of an ``OSError`` met writing ``path``, in one line."""
    why = exc.strerror or str(exc)
    hint = {
        errno.ENOSPC: "free some space",
        errno.EDQUOT: "free some space",
        errno.EROFS: "choose a writable --out",
        errno.EACCES: "choose a writable --out",
        errno.EPERM: "choose a writable --out",
    }.get(exc.errno or 0, "fix that")
    return OutputError(
        f"cannot write {path}: {why}; {hint} and re-run the same command (complete files, "
        "records of finished episodes included, are kept)"
    )


def check_out_dir(out: str | os.PathLike[str], flag: str = "--out") -> Path:
    """Refuse an ``out`` that cannot become an output directory, creating nothing (call it first).

    Raises:
        OutputError: ``out`` is empty, names an existing file or lies under one, or its nearest
            existing folder cannot be written by this process (read-only, no permission).
    """
    text = os.fspath(out)
    if not text.strip():
        raise OutputError(f"{flag} {text!r} names no directory; give one, e.g. {flag} runs/my_run")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{flag} {path} is a file, not a directory; give a directory (created if missing)")
    nearest = next((p for p in [path, *path.parents] if p.exists()), Path.cwd())
    if not nearest.is_dir():
        raise OutputError(f"{flag} {path} lies under a file; give a writable directory")
    if not os.access(nearest, os.W_OK | os.X_OK):
        raise OutputError(
            f"{flag} {path} cannot be written ({nearest} is read-only for this user); give a writable directory"
        )
    return path


def prepare_out_dir(out: str | os.PathLike[str], flag: str = "--out") -> Path:
    """``out`` as a directory this process can write into, created if missing (:func:`check_out_dir` first).

    A test file is written and removed; a directory that had to be created and then turns out
    unwritable is removed again.

    Raises:
        OutputError: see :func:`check_out_dir`; or ``out`` cannot be created or written (a
            read-only mount, a full disk).
    """
    path = check_out_dir(out, flag)
    missing = [p for p in [path, *path.parents] if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        for created in missing:  # deepest first: leave no empty directory behind
            with contextlib.suppress(OSError):
                created.rmdir()
        what = (
            "lies under a file"
            if isinstance(exc, (NotADirectoryError, FileExistsError))
            else f"cannot be written ({exc.strerror or exc})"
        )
        raise OutputError(f"{flag} {path} {what}; give a writable directory") from None
    return path


def versions() -> dict[str, str]:
    """Versions of what produced a run: python, numpy, procompnav, platform."""
    import numpy as np

    import procompnav

    return {
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "procompnav": procompnav.__version__,
        "platform": platform.platform(),
    }

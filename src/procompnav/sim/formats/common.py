"""Shared helpers of the episode readers and writers: gzip JSON with typed errors, field access."""

from __future__ import annotations

import gzip
import io
import json
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from procompnav.errors import DatasetError

__all__ = ["need", "need_vec", "read_json", "read_json_gz", "write_json_gz"]


def read_json(path: str | Path, what: str) -> Any:
    """Read a plain JSON file; ``what`` names it in errors ("scene graph", "house file").

    Raises:
        DatasetError: missing, truncated or malformed file; names the file (and the line).
    """
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise DatasetError(f"cannot read {what} {path}: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: not valid JSON (truncated?) at line {exc.lineno}: {exc.msg}") from exc


def read_json_gz(path: str | Path) -> Any:
    """Read a ``.json.gz`` (or plain ``.json``) file.

    Raises:
        DatasetError: missing file, bad gzip stream (truncated) or bad JSON; names the file.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DatasetError(f"cannot read episode file {path}: {exc.strerror}") from exc
    if path.suffix == ".gz":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as exc:
            raise DatasetError(
                f"{path}: not a valid gzip file (truncated or corrupt download?): {exc}"
            ) from exc
    try:
        return json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{path}: not valid JSON (truncated?): {exc}") from exc


def write_json_gz(path: str | Path, data: Any) -> None:
    """Write ``data`` as gzip JSON, byte-identical for equal data (sorted keys, mtime 0, no name)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, mtime=0, compresslevel=6) as gz:
        gz.write(json.dumps(data, sort_keys=True, separators=(",", ":")).encode("utf-8"))
    path.write_bytes(buf.getvalue())


def need(obj: Any, key: str, source: str, where: str) -> Any:
    """``obj[key]`` or a :class:`DatasetError` naming ``source`` and the field path ``where.key``."""
    if not isinstance(obj, Mapping) or key not in obj:
        raise DatasetError(f"{source}: missing field '{where}{key}'")
    return obj[key]


def need_vec(obj: Any, key: str, n: int, source: str, where: str) -> tuple[float, ...]:
    """A numeric vector field of length ``n``; a wrong type or length raises :class:`DatasetError`."""
    v = need(obj, key, source, where)
    if not isinstance(v, Sequence) or isinstance(v, str) or len(v) != n:
        raise DatasetError(f"{source}: field '{where}{key}' must be a list of {n} numbers, got {v!r}")
    try:
        return tuple(float(x) for x in v)
    except (TypeError, ValueError) as exc:
        raise DatasetError(
            f"{source}: field '{where}{key}' must be a list of {n} numbers, got {v!r}"
        ) from exc

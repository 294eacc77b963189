"""Device, dtype and offline-first model loading shared by the transformers back-ends."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

from procompnav.errors import BackendError, require_package

__all__ = ["from_pretrained", "resolve_device", "resolve_dtype", "torch"]

logger = logging.getLogger(__name__)


def torch() -> Any:
    """Import torch or fail with the ``models`` extra hint."""
    return require_package("torch", "models", "in-process models")


def transformers() -> Any:
    """Import transformers or fail with the ``models`` extra hint."""
    return require_package("transformers", "models", "in-process models")


def resolve_device(device: str) -> str:
    """``auto`` -> ``cuda`` when available, else ``cpu``; anything else unchanged."""
    if device != "auto":
        return device
    return "cuda" if torch().cuda.is_available() else "cpu"


def resolve_dtype(dtype: str, device: str) -> Any:
    """``auto`` -> bfloat16 on CUDA (authors' code §0.3), float32 elsewhere; else the named dtype."""
    t = torch()
    if dtype == "auto":
        return t.bfloat16 if device.startswith("cuda") else t.float32
    return getattr(t, dtype)


def from_pretrained(loader: Callable[..., Any], model: str, allow_download: bool, **kwargs: Any) -> Any:
    """Call ``loader.from_pretrained`` offline-first and turn failures into an actionable error.

    Args:
        loader: a transformers class with ``from_pretrained`` (``AutoModel``, ``AutoTokenizer``...).
        model: local directory or Hugging Face model id (looked up in the local HF cache).
        allow_download: allow transformers to fetch missing files from the Hub.
        **kwargs: passed through.

    Raises:
        BackendError: the model is not available locally (or cannot be loaded).
    """
    local = Path(model).expanduser()
    source = str(local) if local.exists() else model
    try:
        return loader.from_pretrained(source, local_files_only=not allow_download, **kwargs)  # type: ignore[attr-defined]
    except (OSError, ValueError, KeyError) as exc:
        hint = (
            f"download it once with `hf download {model}` (huggingface_hub's command line), "
            "point the config at a local directory, or allow downloads (allow_download=true)"
        )
        raise BackendError(
            f"cannot load {model!r} with {getattr(loader, '__name__', loader)}: {exc}; {hint}"
        ) from exc

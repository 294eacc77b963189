"""The exceptions ProCompNav raises, in one tree.

Anything a user can cause (a bad config value, a malformed episode file, a missing extra, a model
server that keeps failing) raises one of these with a message that says what was wrong and how to
fix it. ``assert`` is kept for internal invariants only.

::

    ProCompNavError
    ├── ConfigError                 a config value or preset is invalid
    │   ├── UnknownPlugin           ... a name no plug-in table (procompnav.plugins) holds
    │   └── PluginImportError       ... a plug-in's "module:Name" does not import
    ├── DependencyNotInstalled      an optional extra is missing (message holds the pip command)
    ├── DatasetError                an episode or scene file is missing, malformed or truncated
    ├── BackendError                a model back-end failed
    │   ├── BackendTimeout          ... by timing out after all retries
    │   └── MalformedResponse       ... by answering something that cannot be parsed
    ├── SimulatorError              a simulator or renderer cannot start or was misused
    ├── UntrustedCache              a cache directory (or its key) others can write or own: not read
    ├── OutputError                 an output path cannot be written (a file, read-only, disk full)
    └── EvaluationError             an evaluation run cannot proceed (e.g. a config mismatch on resume)
        └── WorkerCrashed           a worker process died mid-run (finished episodes are kept)
"""

from __future__ import annotations

__all__ = [
    "BackendError",
    "BackendTimeout",
    "ConfigError",
    "DatasetError",
    "DependencyNotInstalled",
    "EvaluationError",
    "MalformedResponse",
    "OutputError",
    "PluginImportError",
    "ProCompNavError",
    "SimulatorError",
    "UnknownPlugin",
    "UntrustedCache",
    "WorkerCrashed",
    "WorkerSetupFailed",
    "require_package",
]


class ProCompNavError(Exception):
    """Base class of every error ProCompNav raises on purpose."""


class ConfigError(ProCompNavError, ValueError):
    """A configuration value is invalid; the message names the field and the allowed values."""


class UnknownPlugin(ConfigError):
    """A name is in no plug-in table and is not a ``"package.module:Name"`` path.

    Attributes:
        table: the table asked (``"agent"``, ``"user"``, ``"dataset kind"``, ``"models.detector"``, ...).
        name: the name given.
        known: the table's names.
    """

    def __init__(
        self, table: str, name: object, known: list[str], malformed: bool = False, field: str = ""
    ) -> None:
        self.table, self.name, self.known = table, name, list(known)
        if malformed:
            message = f"{table} {name!r} is not a class path; write it as 'package.module:Name'"
        else:
            message = f"unknown {table} {name!r}; choose one of {self.known} or write 'package.module:Name'"
        super().__init__(f"{field}: {message}" if field else message)


class PluginImportError(ConfigError):
    """A plug-in's ``"package.module:Name"`` names a module that does not import, or no such attribute.

    Attributes:
        table: the table the path was given for.
        path: the ``"module:Name"`` path.
    """

    def __init__(self, table: str, path: str, reason: str) -> None:
        self.table, self.path = table, path
        super().__init__(
            f"{table} {path!r}: {reason} (is the module on PYTHONPATH or in the working directory?)"
        )


class DependencyNotInstalled(ProCompNavError, ImportError):
    """An optional dependency is missing; the message gives the exact install command."""


class DatasetError(ProCompNavError):
    """An episode or scene file is missing, malformed or truncated; the message names file and field."""


class BackendError(ProCompNavError):
    """A model back-end (server or in-process model) failed."""


class BackendTimeout(BackendError):
    """A model back-end did not answer in time, after all retries."""


class MalformedResponse(BackendError):
    """A model back-end answered, but the answer cannot be parsed; ``raw`` holds what it said."""

    def __init__(self, message: str, raw: str = "") -> None:
        super().__init__(message)
        self.raw = raw


class SimulatorError(ProCompNavError):
    """A simulator or renderer could not start, or was used out of order."""


class UntrustedCache(ProCompNavError):
    """A cache directory that others can write or that another user owns: nothing in it is loaded.

    A saved prefix is a pickle, and loading a pickle runs code: a file planted there would run
    as the user who evaluates. The message names the directory and the fix.

    Attributes:
        path: the directory (or the key file in it) that was refused.
    """

    def __init__(self, path: object, message: str) -> None:
        self.path = path
        super().__init__(message)


class OutputError(ProCompNavError):
    """An output path cannot be written: ``--out`` is a file, empty, read-only, or the disk is full.

    Nothing half-written is left behind; what was complete before (records of finished episodes)
    stays, so re-running the same command after the fix resumes.
    """


class EvaluationError(ProCompNavError):
    """An evaluation run cannot proceed as asked."""


class WorkerCrashed(EvaluationError):
    """A worker process died (a crash or out of memory); re-running the command resumes."""


class WorkerSetupFailed(EvaluationError):
    """A worker could not build the dataset, models or simulator, so no episode can run.

    The run stops at once: episodes recorded before are kept, nothing is recorded for the rest,
    and re-running the command after the fix resumes where it stopped.
    """


def require_package(module: str, extra: str, purpose: str = "") -> object:
    """Import ``module`` or raise :class:`DependencyNotInstalled` naming the extra to install.

    Args:
        module: the importable module name, e.g. ``"transformers"``.
        extra: the ProCompNav extra that provides it, e.g. ``"models"``.
        purpose: what needs it, for the message.

    Returns:
        The imported module.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        need = f" (needed for {purpose})" if purpose else ""
        raise DependencyNotInstalled(
            f"The optional package '{module}' is not installed{need}. "
            f'Install it with: pip install "procompnav[{extra}]"'
        ) from exc

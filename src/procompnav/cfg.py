"""Machinery for frozen, validated configuration dataclasses (stdlib only).

Every config section in ProCompNav is a ``@dataclass(frozen=True)``. A field's allowed values are
declared with it, as field metadata written by :func:`ranged`, :func:`positive` and :func:`one_of`;
the section's ``__post_init__`` calls :func:`validate`, the one generic check, so a bad value fails on
construction with a message naming the field path, the value and the allowed range or choices.
Rules that relate several fields (``max_rooms >= min_rooms``) stay explicit code after it, using
the ``check_*`` helpers.

A section that comes in variants (the RCJ policy, the comparison trigger, the implementation of a
model seam) is a field declared with :func:`variant`: a name selects one of its dataclasses
(``rcj.policy: belief``, ``--set rcj.policy=belief``), the fields below it belong to the chosen one
only (``--set rcj.policy.stop_probability=0.9``), and a run's config holds just that one, with its
name as ``name``. A variant field may also take names outside its table (a plug-in's
``"package.module:Class"``), each as one more dataclass that keeps the name it was given.

This module also turns nested dicts (from YAML) into such dataclasses, applies ``--set a.b.c=value``
overrides by dotted path, and turns configs back into plain dicts for records.

Example:
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Inner:
    ...     tau: float = ranged(0.9, 0.0, 1.0)
    ...     def __post_init__(self):
    ...         validate(self, "inner")
    >>> @dataclass(frozen=True)
    ... class Outer:
    ...     inner: Inner = Inner()
    >>> override(Outer(), ["inner.tau=0.5"]).inner.tau
    0.5
    >>> Inner(tau=1.5)
    Traceback (most recent call last):
    ...
    procompnav.errors.ConfigError: inner.tau=1.5 is out of range; allowed: [0.0, 1.0]
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

from procompnav.errors import ConfigError

__all__ = [
    "allowed_values",
    "check_choice",
    "check_finite",
    "check_positive",
    "check_range",
    "from_dict",
    "load_yaml",
    "merge",
    "one_of",
    "override",
    "positive",
    "ranged",
    "to_dict",
    "validate",
    "variant",
    "variant_choices",
]

T = TypeVar("T")


def check_finite(name: str, value: float) -> None:
    """Raise :class:`ConfigError` if ``value`` is NaN or infinite (no config field gives them a meaning).

    NaN passes every comparison unnoticed and ``inf`` passes every open upper bound, so both are
    refused wherever a number is read: in :func:`check_range`, :func:`check_positive` and in
    :func:`from_dict` for every ``float`` field.
    """
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{name}={value!r} must be a finite number (NaN and infinity are not allowed)")


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None) -> None:
    """Raise :class:`ConfigError` unless ``lo <= value <= hi`` (either bound may be ``None``) and finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} must be a number, got {value!r}")
    check_finite(name, value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        lo_s = "-inf" if lo is None else repr(lo)
        hi_s = "inf" if hi is None else repr(hi)
        raise ConfigError(f"{name}={value!r} is out of range; allowed: [{lo_s}, {hi_s}]")


def check_positive(name: str, value: float) -> None:
    """Raise :class:`ConfigError` unless ``value > 0``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ConfigError(f"{name}={value!r} must be a positive number")
    check_finite(name, value)


def check_choice(name: str, value: object, choices: Iterable[object]) -> None:
    """Raise :class:`ConfigError` unless ``value`` is one of ``choices``."""
    allowed = list(choices)
    if value not in allowed:
        raise ConfigError(f"{name}={value!r} is not allowed; choose one of {allowed}")


# Field metadata keys read by :func:`validate`.
_RANGE, _POSITIVE, _CHOICES, _VARIANTS, _OTHER = "range", "positive", "choices", "variants", "other"


def ranged(default: Any, lo: float | None = None, hi: float | None = None) -> Any:
    """A dataclass field with ``default`` whose value must lie in ``[lo, hi]`` (``None``: unbounded).

    A ``None`` value passes (for ``float | None`` fields whose ``None`` means "derived").
    """
    return dataclasses.field(default=default, metadata={_RANGE: (lo, hi)})


def positive(default: Any) -> Any:
    """A dataclass field with ``default`` whose value must be a finite number ``> 0``."""
    return dataclasses.field(default=default, metadata={_POSITIVE: True})


def one_of(default: Any, choices: Iterable[object]) -> Any:
    """A dataclass field with ``default`` whose value must be one of ``choices``."""
    return dataclasses.field(default=default, metadata={_CHOICES: tuple(choices)})


def variant(default: str, choices: Mapping[str, type], other: type | None = None) -> Any:
    """A section field chosen by name among ``choices`` (name -> frozen config dataclass).

    Each choice declares its name as ``name: ClassVar[str]``. The field holds an instance of one of
    them (``default``'s by default); a name given instead (``RCJConfig(policy="belief")``, YAML
    ``policy: belief``) becomes that choice with its defaults, a mapping with ``name`` that choice
    with those fields.

    Args:
        default: the name of the default choice.
        choices: name -> dataclass.
        other: a dataclass with an ordinary field ``name: str`` that takes every other name (a
            plug-in's ``"package.module:Class"``); its ``__post_init__`` or the owning section
            checks the name. ``None``: a name outside ``choices`` is refused.
    """
    table = dict(choices)
    for name, cls in table.items():
        if getattr(cls, "name", None) != name:
            raise TypeError(f"variant {name!r}: {cls.__name__}.name must be {name!r}")
    if other is not None and "name" not in {f.name for f in dataclasses.fields(other)}:
        raise TypeError(f"variant other={other.__name__} must have a field 'name'")
    return dataclasses.field(default_factory=table[default], metadata={_VARIANTS: table, _OTHER: other})


def variant_choices(f: dataclasses.Field[Any]) -> tuple[dict[str, type], type | None]:
    """A :func:`variant` field's table (name -> dataclass) and its ``other`` class (or ``None``)."""
    return dict(f.metadata[_VARIANTS]), f.metadata.get(_OTHER)


def allowed_values(f: dataclasses.Field[Any]) -> str:
    """The allowed values a field declares, for help texts: ``"[0.0, 1.0]"``, ``"> 0"``, ``"one of [...]"``, or ``""``."""
    meta = f.metadata
    if _RANGE in meta:
        lo, hi = meta[_RANGE]
        return f"[{'-inf' if lo is None else repr(lo)}, {'inf' if hi is None else repr(hi)}]"
    if _POSITIVE in meta:
        return "> 0"
    if _CHOICES in meta:
        return f"one of {list(meta[_CHOICES])}"
    if _VARIANTS in meta:
        more = " or 'package.module:Class'" if meta.get(_OTHER) is not None else ""
        return f"one of {list(meta[_VARIANTS])}{more}"
    return ""


def _is_int_field(f: dataclasses.Field[Any]) -> bool:
    return f.type in ("int", int)


def validate(cfg: Any, section: str) -> None:
    """Check every field of the dataclass ``cfg`` against the range, sign or choices it declares.

    Call it first in ``__post_init__``. Fields annotated ``int`` with a declared range must hold an
    integer (not a bool).

    Args:
        cfg: a config dataclass instance.
        section: its dotted path in the run config (``"exploration"``, ``"sim.house"``), which
            prefixes every field name in the messages.

    Raises:
        ConfigError: the first field whose value is not allowed, naming ``section.field``, the
            value and what is allowed.
    """
    for f in dataclasses.fields(cfg):
        meta = f.metadata
        if not meta:
            continue
        name = f"{section}.{f.name}" if section else f.name
        value = getattr(cfg, f.name)
        if _VARIANTS in meta:
            table, other = meta[_VARIANTS], meta.get(_OTHER)
            object.__setattr__(cfg, f.name, _variant_value(table, value, name, None, other))
        elif _CHOICES in meta:
            check_choice(name, value, meta[_CHOICES])
        elif value is None:
            continue
        elif _POSITIVE in meta:
            check_positive(name, value)
        elif _RANGE in meta:
            if _is_int_field(f) and (isinstance(value, bool) or not isinstance(value, int)):
                raise ConfigError(f"{name}={value!r} must be an integer")
            check_range(name, value, *meta[_RANGE])


def _variant_value(
    table: Mapping[str, type], value: Any, path: str, default: type | None, other: type | None = None
) -> Any:
    """The instance a variant field holds for ``value`` (an instance, a name, or a mapping)."""
    if isinstance(value, tuple(table.values())) or (other is not None and isinstance(value, other)):
        return value
    if isinstance(value, str):
        if value in table:
            return table[value]()
        if other is not None:
            return from_dict(other, {"name": value}, _path=path)
        raise ConfigError(f"{path}={value!r} is not allowed; choose one of {list(table)}")
    if isinstance(value, Mapping):
        name = value.get("name")
        if name is None and default is not None:
            name = default.name  # type: ignore[attr-defined]
        if isinstance(name, str) and name not in table and other is not None:
            return from_dict(other, value, _path=path)
        if not isinstance(name, str) or name not in table:
            raise ConfigError(f"{path}.name={name!r} is not allowed; choose one of {list(table)}")
        rest = {k: v for k, v in value.items() if k != "name"}
        cls = table[name]
        try:
            return from_dict(cls, rest, _path=path)
        except ConfigError as exc:
            own = {f.name for f in dataclasses.fields(cls)}
            other = [
                n
                for n, c in table.items()
                if n != name and set(rest) - own <= {f.name for f in dataclasses.fields(c)}
            ]
            if set(rest) - own and other:
                raise ConfigError(f"{exc} (those are fields of {path}={other[0]}: set it first)") from None
            raise
    raise ConfigError(f"{path}: expected one of {list(table)} or a mapping with 'name', got {value!r}")


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [arg for arg in args if arg is not type(None)]
        if len(options) == 1:  # X | None: X's own message
            return _convert(options[0], value, path)
        errors = []
        for arg in options:
            try:
                return _convert(arg, value, path)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(f"{path}: {value!r} does not fit {tp}: {'; '.join(errors)}")
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path}: expected a mapping for {tp.__name__}, got {value!r}")
        return from_dict(tp, value, _path=path)
    if origin in (tuple, list):
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        item_tp = args[0] if args else Any
        items = [_convert(item_tp, v, f"{path}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path}: expected a mapping, got {value!r}")
        return dict(value)
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{path}={value!r} is not allowed; choose one of {list(args)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        check_finite(path, float(value))
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    return value


def from_dict(cls: type[T], data: Mapping[str, Any], _path: str = "") -> T:
    """Build the config dataclass ``cls`` from a (nested) mapping, rejecting unknown keys.

    Raises:
        ConfigError: an unknown key, a value of the wrong type, or a value ``cls`` rejects.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        where = _path or cls.__name__
        moved = getattr(cls, "MOVED", None) or {}
        went = [f"{where}.{key} moved: {moved[key]}" for key in unknown if key in moved]
        if went:
            raise ConfigError("; ".join(went) + " (docs/configuration.md lists the moved paths)")
        raise ConfigError(f"{where}: unknown field(s) {unknown}; known fields: {sorted(fields)}")
    kwargs = {}
    for name, value in data.items():
        path = f"{_path}.{name}" if _path else name
        table = fields[name].metadata.get(_VARIANTS)
        if table is not None:
            default = fields[name].default_factory  # type: ignore[misc]
            other = fields[name].metadata.get(_OTHER)
            kwargs[name] = _variant_value(table, value, path, default, other)  # type: ignore[arg-type]
        else:
            kwargs[name] = _convert(hints[name], value, path)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if _path and not str(exc).startswith(_path):
            raise ConfigError(f"{_path}.{exc}") from None
        raise


def to_dict(cfg: Any) -> Any:
    """Turn a config dataclass (or nested structure) into plain JSON/YAML-able data."""
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        out = {}
        for f in dataclasses.fields(cfg):
            value = getattr(cfg, f.name)
            out[f.name] = to_dict(value)
            if _VARIANTS in f.metadata:  # the chosen variant's name first, then its fields
                out[f.name] = {"name": value.name, **out[f.name]}
        return out
    if isinstance(cfg, (list, tuple)):
        return [to_dict(v) for v in cfg]
    if isinstance(cfg, Mapping):
        return {str(k): to_dict(v) for k, v in cfg.items()}
    if isinstance(cfg, Path):
        return str(cfg)
    return cfg


def _parse_scalar(text: str) -> Any:
    try:
        import yaml
    except ImportError:  # pragma: no cover - pyyaml is a base dependency
        return text
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def merge(base: dict[str, Any], patch: Mapping[str, Any], cls: type | None = None) -> dict[str, Any]:
    """``base`` with ``patch`` merged in, section by section (``patch`` wins); neither is changed.

    With ``cls`` (the config dataclass both describe), a :func:`variant` field merges by its name:
    naming the variant it holds keeps its fields, naming another drops them, and fields without a
    name go to the variant named before.
    """
    return _merge(base, patch, cls)


def _merge(base: dict[str, Any], patch: Mapping[str, Any], cls: type | None = None) -> dict[str, Any]:
    out = dict(base)
    known = (
        {f.name: f for f in dataclasses.fields(cls)}
        if cls is not None and dataclasses.is_dataclass(cls)
        else {}
    )
    hints = typing.get_type_hints(cls) if known else {}
    for key, value in patch.items():
        old = out.get(key)
        f = known.get(key)
        table = f.metadata.get(_VARIANTS) if f is not None else None
        if table is not None:
            out[key] = _merge_variant(old, value)
        elif isinstance(value, Mapping) and isinstance(old, Mapping):
            sub = hints.get(key)
            out[key] = _merge(
                dict(old), value, sub if isinstance(sub, type) and dataclasses.is_dataclass(sub) else None
            )
        else:
            out[key] = value
    return out


def _merge_variant(old: Any, value: Any) -> Any:
    """A variant field's data after ``value`` is merged into ``old`` (each a name or a mapping)."""
    before = old if isinstance(old, str) else old.get("name") if isinstance(old, Mapping) else None
    if isinstance(value, str):
        return old if value == before and isinstance(old, Mapping) else value  # named again: kept
    if isinstance(value, Mapping):
        after = value.get("name", before)
        if after == before and isinstance(old, Mapping):
            return {**old, **value}
        return dict(value) if after is None else {**value, "name": after}  # another one: fresh
    return value


def override(cfg: T, assignments: Iterable[str] | Mapping[str, Any]) -> T:
    """Return a copy of ``cfg`` with dotted-path assignments applied and re-validated.

    Args:
        cfg: a config dataclass instance.
        assignments: strings ``"rcj.tau=0.9"`` (values parsed as YAML scalars) or a mapping
            ``{"rcj.tau": 0.9}``, or a nested mapping ``{"rcj": {"tau": 0.9}}``.

    Raises:
        ConfigError: a malformed assignment, an unknown path or an invalid value.
    """
    patch: dict[str, Any] = {}
    items: Iterable[tuple[str, Any]]
    if isinstance(assignments, Mapping):
        items = assignments.items()
    else:
        pairs = []
        for text in assignments:
            if "=" not in text:
                raise ConfigError(f"override {text!r} must look like 'section.field=value'")
            key, raw = text.split("=", 1)
            pairs.append((key.strip(), _parse_scalar(raw.strip())))
        items = pairs
    for key, value in items:
        node = patch
        parts = key.split(".")
        if not all(parts):
            raise ConfigError(f"override key {key!r} is not a dotted field path")
        for part in parts[:-1]:
            if isinstance(node.get(part), str):  # a variant named, then one of its fields
                node[part] = {"name": node[part]}
            node = node.setdefault(part, {})
        if isinstance(value, str) and isinstance(node.get(parts[-1]), dict):
            node[parts[-1]]["name"] = value  # its fields set first, then the variant named
        else:
            node[parts[-1]] = value
    merged = _merge(to_dict(cfg), patch, type(cfg))
    return from_dict(type(cfg), merged)


def _yaml_problem(exc: Exception) -> str:
    """``" at line L, column C: <problem>"`` of a YAML error, on one line."""
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
    return f"{where}: {problem}"


def _check_extends_cycle(path: Path, chain: tuple[Path, ...]) -> None:
    """Raise :class:`ConfigError` if ``path`` is already on the ``extends:`` chain that led to it."""
    here = path.resolve()
    seen = [p.resolve() for p in chain]
    if here in seen:
        loop = " -> ".join(p.name for p in (*chain[seen.index(here) :], path))
        raise ConfigError(f"{chain[-1]}: 'extends:' forms a cycle ({loop}); a preset cannot extend itself")


def load_yaml(path: str | Path, cls: type | None = None, _chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Read a YAML mapping with the safe loader; ``extends:`` (a file or a list) merges bases first.

    With ``cls`` (the config dataclass the file describes) the bases merge as :func:`merge` does
    with it: a :func:`variant` field by its name (a file that names another variant than its base
    drops the base's fields of it; one that sets fields without a name sets the base's variant's).

    Raises:
        ConfigError: the file is missing, is not valid YAML, or is not a mapping; or its
            ``extends:`` chain comes back to a file already on it (the message shows the cycle).
    """
    import yaml

    path = Path(path)
    _check_extends_cycle(path, _chain)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc.strerror}") from exc
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path} is not valid YAML{_yaml_problem(exc)}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold a mapping at the top level")
    bases = data.pop("extends", None) or []
    if isinstance(bases, str):
        bases = [bases]
    merged: dict[str, Any] = {}
    for base in bases:  # later bases override earlier ones; the file itself overrides them all
        merged = _merge(merged, load_yaml(_base_path(path, str(base)), cls, (*_chain, path)), cls)
    return _merge(merged, data, cls)


def _base_path(path: Path, base: str) -> Path:
    """Where ``extends: base`` in ``path`` points: a file next to ``path``, else a shipped preset.

    A bare name (``paper``, ``tau_0.7``: no ``.yaml`` suffix, no directory) that is not a file next
    to ``path`` names a preset shipped in ``procompnav/presets``, as ``--preset`` does.
    """
    local = path.parent / base
    if local.exists() or Path(base).suffix in (".yaml", ".yml") or Path(base).name != base:
        return local
    from importlib import resources

    shipped = Path(str(resources.files("procompnav") / "presets")) / f"{base}.yaml"
    if not shipped.exists():
        raise ConfigError(
            f"{path}: extends: {base!r} is neither a file next to it ({local}) nor a shipped preset; "
            "see `procompnav config presets`"
        )
    return shipped

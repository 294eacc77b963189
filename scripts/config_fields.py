"""Count the configuration's fields: the leaves of a run's resolved Config, by section.

A run's config holds only the chosen variant of each variant section (``rcj.policy``,
``agent.trigger``, ``pool.verification``, ``exploration.approach``, each ``models.<seam>``); the
name of the variant counts as one field, and so does a section that is ``null`` (``sim.habitat``
until habitat-sim plays). ``--schema`` counts every field a config could hold instead: all
variants of every section.

Usage::

    PYTHONPATH=src python scripts/config_fields.py                      # the paper defaults
    PYTHONPATH=src python scripts/config_fields.py --preset robust --sections
    PYTHONPATH=src python scripts/config_fields.py --all-presets        # one line per preset
    PYTHONPATH=src python scripts/config_fields.py --schema
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from collections import Counter
from typing import Any


def leaves(data: Any, prefix: str = "") -> list[str]:
    """Dotted paths of the scalar and list values of nested mappings."""
    if not isinstance(data, dict):
        return [prefix]
    out: list[str] = []
    for key, value in data.items():
        out += leaves(value, f"{prefix}.{key}" if prefix else str(key))
    return out


def _sections(annotation: Any) -> list[type]:
    """The config dataclasses an annotation names: itself, or the members of ``X | None``."""
    if isinstance(annotation, type) and dataclasses.is_dataclass(annotation):
        return [annotation]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return [a for a in typing.get_args(annotation) if isinstance(a, type) and dataclasses.is_dataclass(a)]
    return []


def schema_fields(cls: type, prefix: str = "") -> list[str]:
    """Every field a config of ``cls`` could hold: nested sections walked, all variants of each."""
    hints = typing.get_type_hints(cls)
    out: list[str] = []
    for f in dataclasses.fields(cls):
        path = f"{prefix}.{f.name}" if prefix else f.name
        table = f.metadata.get("variants")
        if table is not None:
            out.append(f"{path}.name")
            for variant in table.values():
                out += schema_fields(variant, path)
        elif _sections(hints[f.name]):  # a section, or one that may be null (sim.habitat)
            for sub in _sections(hints[f.name]):
                out += schema_fields(sub, path)
        else:
            out.append(path)
    return sorted(set(out))


def section(path: str) -> str:
    parts = path.split(".")
    return ".".join(parts[:2]) if len(parts) > 2 else parts[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default=None, help="preset name or YAML path (default: the paper defaults)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], help="section.field=value")
    ap.add_argument("--sections", action="store_true", help="also the count per section")
    ap.add_argument("--all-presets", action="store_true", help="one line per shipped preset")
    ap.add_argument("--schema", action="store_true", help="every field of every variant")
    args = ap.parse_args(argv)

    from procompnav.config import Config, available_presets, load_config

    if args.schema:
        paths = schema_fields(Config)
        print(f"schema: {len(paths)} fields")
    elif args.all_presets:
        for name in ["(defaults)", *available_presets()]:
            cfg = load_config(None if name == "(defaults)" else name, args.overrides)
            print(f"{name:24s} {len(leaves(cfg.to_dict()))}")
        return 0
    else:
        paths = leaves(load_config(args.preset, args.overrides).to_dict())
        print(f"{args.preset or '(defaults)'}: {len(paths)} fields")
    if args.sections:
        for name, n in sorted(Counter(map(section, paths)).items(), key=lambda kv: -kv[1]):
            print(f"  {name:24s} {n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

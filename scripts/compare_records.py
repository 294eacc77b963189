"""Check that two run directories hold the same episode records, apart from timings.

A refactor must keep behaviour: run the same fixed-seed ``procompnav eval`` before and after the
change, each into its own run directory, then::

    python scripts/compare_records.py RUN_BEFORE RUN_AFTER

Exit 0 when every episode's record is equal (ignoring ``timings``, ``runtime``, ``run_id`` and any
other field named with ``--ignore``), 1 with the first differing fields of each episode otherwise, 2
on a usage error. Records are matched by (episode_id, agent, seed), so worker count and order do not matter.
``--subset`` accepts an AFTER run of only some of BEFORE's episodes (e.g. the first 20 of 100).

Records are read with ``procompnav.eval.records.read_records``, the reader every report uses, so
both runs are compared in its normalised form: the current record layout, whatever layout each
run was written in (a run from before record layout 2 compares equal to the same behaviour
recorded in layout 2; a round whose answer copy disagrees with its dialogue keeps the copy, so
the difference shows). Run it with the package importable (``PYTHONPATH=src`` in a checkout).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

# Fields that measure the machine, not the agent's behaviour, and the id of the run that wrote
# the record (a digest of its config: two configs that behave alike still differ in it).
VOLATILE = ("timings", "runtime", "run_id")


def read_records(run_dir: Path) -> dict[tuple[str, str, Any], dict[str, Any]]:
    """The complete records of ``run_dir/episodes.jsonl`` in the reader's layout, keyed like resume."""
    from procompnav.errors import EvaluationError
    from procompnav.eval.records import RECORDS_FILE, record_key
    from procompnav.eval.records import read_records as read_normalised

    path = run_dir / RECORDS_FILE
    if not path.is_file():
        raise SystemExit(f"error: {path} does not exist (is {run_dir} a run directory?)")
    try:
        return {record_key(rec): rec for rec in read_normalised(path)}
    except EvaluationError as exc:
        raise SystemExit(f"error: {exc}") from None


def _strip(value: Any, ignore: set[str]) -> Any:
    if isinstance(value, dict):
        return {k: _strip(v, ignore) for k, v in value.items() if k not in ignore}
    if isinstance(value, list):
        return [_strip(v, ignore) for v in value]
    return value


def differences(a: Any, b: Any, path: str = "") -> list[str]:
    """Dotted paths at which ``a`` and ``b`` differ (the first few are enough to debug)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out: list[str] = []
        for key in sorted(set(a) | set(b)):
            sub = f"{path}.{key}" if path else str(key)
            if key not in a or key not in b:
                out.append(f"{sub} (only in {'after' if key not in a else 'before'})")
            else:
                out.extend(differences(a[key], b[key], sub))
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path} (length {len(a)} vs {len(b)})"]
        out = []
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            out.extend(differences(x, y, f"{path}[{i}]"))
        return out
    return [] if a == b else [f"{path}: {a!r} != {b!r}"[:300]]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--ignore", action="append", default=[], help="another field name to ignore")
    parser.add_argument(
        "--subset",
        action="store_true",
        help="AFTER may hold fewer episodes than BEFORE (a quick check on the first N of a long run)",
    )
    args = parser.parse_args(argv)
    ignore = set(VOLATILE) | set(args.ignore)
    before, after = read_records(args.before), read_records(args.after)
    missing = sorted((set(after) - set(before)) if args.subset else (set(before) ^ set(after)))
    bad = 0
    for key in missing:
        print(f"{key}: only in {'before' if key in before else 'after'}")
    for key in sorted(set(before) & set(after)):
        diff = differences(_strip(before[key], ignore), _strip(after[key], ignore))
        if diff:
            bad += 1
            print(f"{key}: {len(diff)} field(s) differ: " + "; ".join(diff[:5]))
    same = len(set(before) & set(after)) - bad
    print(f"{same} identical, {bad} different, {len(missing)} unmatched")
    return 0 if bad == 0 and not missing else 1


if __name__ == "__main__":
    sys.exit(main())

"""A new benchmark (dataset kind): "crowded" ProcHouse episodes, many look-alikes of the target.

Run it with ``procompnav eval ... --dataset examples.plugins.benchmark:crowded:3``. A dataset-kind
plug-in is a loader ``loader(rest, episodes_dir=..., cache_dir=..., config=sim_cfg)`` returning a
:class:`procompnav.sim.datasets.Dataset` (episodes plus the name of the simulator that plays
them); it is called in every worker, so it must give the same episodes each time (here: a fixed
generated split, filtered).
"""

from __future__ import annotations

from typing import Any

from procompnav.errors import DatasetError
from procompnav.sim.datasets import Dataset, load_prochouse

#: the generated split the episodes are drawn from, and how many are generated
SOURCE = "val_unseen?n=40&seed=7"


def crowded(rest: str, **kwargs: Any) -> Dataset:
    """Episodes of :data:`SOURCE` whose target has at least ``int(rest)`` same-category distractors."""
    try:
        least = int(rest or 2)
    except ValueError as exc:
        raise DatasetError(f"crowded:{rest!r}: give the least number of distractors, e.g. crowded:3") from exc
    source = load_prochouse(SOURCE, **kwargs)
    episodes = [e for e in source.episodes if len(e.goal.distractors) >= least]
    if not episodes:
        raise DatasetError(f"crowded:{least}: no episode of prochouse:{SOURCE} has {least} distractors")
    return Dataset(
        name=f"crowded:{least}",
        episodes=episodes,
        scenes_dir=source.scenes_dir,
        info={**source.info, "benchmark": "crowded", "least_distractors": least},
        simulator="prochouse",
    )

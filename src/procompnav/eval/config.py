"""Configuration of evaluation runs: workers, back-end, record durability, reports."""

from __future__ import annotations

from dataclasses import dataclass

from procompnav.cfg import one_of, ranged, validate
from procompnav.errors import ConfigError

__all__ = ["EXECUTION_FIELDS", "EvalConfig"]

# Fields that change how a run executes or is reported but not what it computes; a run may be
# resumed with different values of these (e.g. more workers) without tripping the config-mismatch
# check.
EXECUTION_FIELDS = (
    "workers",
    "backend",
    "progress",
    "fsync",
    "gpus_per_worker",
    "write_maps",
    "maps_limit",
    "step_bin",
    "write_rrd",
    "rrd_limit",
)


@dataclass(frozen=True)
class EvalConfig:
    """Evaluation runs: workers, output, resume. Owner: the eval package.

    Attributes:
        workers: parallel episode workers (processes locally, Ray tasks on a cluster).
        backend: ``"local"`` (a spawn-context process pool) or ``"ray"``.
        progress: show a progress bar with running SR/NQ/RL.
        fsync: fsync ``episodes.jsonl`` after every record, so a killed run loses at most the
            episode in flight.
        gpus_per_worker: GPUs reserved per Ray worker (0 = CPU only).
        write_maps: write a top-down picture per episode into the run dir as it finishes.
        maps_limit: how many per-episode maps ``report`` draws by default.
        step_bin: width of the termination-step histogram bins (paper Fig. 4: 100 steps).
        write_rrd: write a Rerun recording (``recordings/<episode>.rrd``) of the first
            ``rrd_limit`` episodes of the run as they play (needs the ``viz`` extra).
        rrd_limit: how many episodes ``write_rrd`` records (the run's first ones, in order).
    """

    workers: int = ranged(1, 1, 1024)
    backend: str = one_of("local", ("local", "ray"))
    progress: bool = True
    fsync: bool = True
    gpus_per_worker: float = ranged(0.0, 0.0, 64.0)
    write_maps: bool = False
    maps_limit: int = ranged(20, 0)
    step_bin: int = ranged(100, 1)  # paper Fig. 4: termination steps in 100-step bins, max step separate
    write_rrd: bool = False
    rrd_limit: int = ranged(5, 0)  # a recording is ~10 kB per step: a few episodes to watch, not a whole run

    def __post_init__(self) -> None:
        validate(self, "eval")
        if not isinstance(self.workers, int) or isinstance(self.workers, bool):
            raise ConfigError(f"eval.workers={self.workers!r} must be an integer")

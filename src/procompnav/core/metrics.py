"""Navigation and user-burden metrics as pure functions over per-episode values (paper Sec. 5.1).

SR and SPL follow Anderson et al. 2018 ("On Evaluation of Embodied Navigation Agents") as
implemented by habitat-lab; NQ and RL are the paper's user-burden metrics (Sec. 5.1, Tables 1-3),
averaged as the authors' ``compute_info_averages.py`` does (authors' code §6.5).

Conventions: rates are fractions in [0, 1] (the paper's tables print them ×100); a mean over no
episodes is NaN (undefined, never a silent 0.0).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

__all__ = [
    "DISTRACTOR_MARGIN_M",
    "EpisodeResult",
    "Outcome",
    "distractor_success",
    "distractor_success_rate",
    "mean_nq",
    "mean_rl",
    "mean_spl",
    "outcome",
    "spl",
    "success",
    "success_rate",
]

# CoIN's distractor success adds 0.1 m to the success radius (authors' code §6.4; benchmarks §1)
DISTRACTOR_MARGIN_M = 0.1


@dataclass(frozen=True)
class EpisodeResult:
    """Per-episode values the aggregate metrics need.

    Attributes:
        success: stop called within the success radius of the target (see :func:`success`).
        spl: success weighted by path length of this episode, in [0, 1].
        nq: number of (valid) questions asked to the user.
        rl: total user-response length in tokens.
        steps: actions taken.
        distractor_success: stopped near a distractor instead (see :func:`distractor_success`).
    """

    success: bool
    spl: float
    nq: int = 0
    rl: int = 0
    steps: int = 0
    distractor_success: bool = False


def success(distance: float, stop_called: bool, radius: float) -> bool:
    """Success of one episode: ``stop`` was called with ``distance < radius`` (habitat-lab Success).

    Args:
        distance: geodesic distance to the nearest goal view point at the end, in metres.
        stop_called: whether the agent executed ``stop``.
        radius: success distance r in metres (paper Sec. 5.1: 1.0 m; CoIN's release 0.25 m).

    Example:
        >>> success(0.8, True, 1.0), success(0.8, False, 1.0), success(1.0, True, 1.0)
        (True, False, False)
    """
    return bool(stop_called) and distance < radius


def distractor_success(
    distance_to_distractor: float, stop_called: bool, radius: float, margin: float = DISTRACTOR_MARGIN_M
) -> bool:
    """Stopped within ``radius + margin`` of a distractor (CoIN, authors' code §6.4: margin 0.1 m).

    Args:
        distance_to_distractor: geodesic distance (m) to the nearest distractor at the end.
        stop_called: whether the agent executed ``stop``.
        radius: the success distance r (m).
        margin: added to ``radius``: CoIN's 0.1 m, because objects on walls are out of reach.

    Example:
        >>> distractor_success(1.05, True, 1.0), distractor_success(1.1, True, 1.0)
        (True, False)
        >>> distractor_success(0.5, False, 1.0)
        False
    """
    return bool(stop_called) and distance_to_distractor < radius + margin


def spl(success: bool, shortest: float, path_length: float) -> float:
    """SPL of one episode: S · ℓ / max(ℓ, p) (Anderson et al. 2018; authors' code §6.3).

    Args:
        success: the episode's success.
        shortest: geodesic distance ℓ from the start to the nearest goal view point, metres.
        path_length: length p of the path actually taken (sum of step displacements), metres.

    Returns:
        SPL in [0, 1]; an episode that succeeds with ℓ = p = 0 (started at the goal) scores 1.

    Example:
        >>> spl(True, 5.0, 10.0), spl(False, 5.0, 5.0)
        (0.5, 0.0)
    """
    if shortest < 0 or path_length < 0:
        raise ValueError(f"distances must be >= 0, got shortest={shortest}, path_length={path_length}")
    if not success:
        return 0.0
    denom = max(shortest, path_length)
    return 1.0 if denom == 0 else shortest / denom


@dataclass(frozen=True)
class Outcome:
    """Success, SPL and distractor success of one episode (the definitions every caller uses)."""

    success: bool
    spl: float
    distractor_success: bool


def outcome(
    distance_to_goal: float,
    distance_to_distractor: float,
    stop_called: bool,
    shortest: float,
    path_length: float,
    success_distance: float,
    distractor_margin: float = DISTRACTOR_MARGIN_M,
) -> Outcome:
    """Judge one episode: :func:`success`, :func:`spl` and :func:`distractor_success` together.

    Args:
        distance_to_goal: geodesic distance (m) to the nearest goal view point at the end.
        distance_to_distractor: geodesic distance (m) to the nearest distractor (``inf``: none).
        stop_called: whether the agent executed ``stop``.
        shortest: geodesic distance ℓ (m) from the start to the nearest goal view point.
        path_length: length p (m) of the path taken.
        success_distance: the success radius (paper Sec. 5.1: 1.0 m).
        distractor_margin: added to it for distractor success (CoIN: 0.1 m).

    Example:
        >>> outcome(0.5, 3.0, True, 4.0, 8.0, 1.0)
        Outcome(success=True, spl=0.5, distractor_success=False)
        >>> outcome(2.0, 1.05, True, 4.0, 8.0, 1.0)
        Outcome(success=False, spl=0.0, distractor_success=True)
    """
    ok = success(distance_to_goal, stop_called, success_distance)
    return Outcome(
        ok,
        spl(ok, shortest, path_length),
        distractor_success(distance_to_distractor, stop_called, success_distance, distractor_margin),
    )


def scored(success: bool, spl: float, distractor_success: bool, failed: bool) -> Outcome:
    """What an episode record keeps: an episode that failed with an error scores nothing.

    Example:
        >>> scored(True, 0.7, False, failed=True)
        Outcome(success=False, spl=0.0, distractor_success=False)
    """
    ok = bool(success) and not failed
    return Outcome(ok, float(spl) if ok else 0.0, bool(distractor_success) and not failed)


def _mean(values: Iterable[float]) -> float:
    vals = [float(v) for v in values]
    return math.fsum(vals) / len(vals) if vals else math.nan


def success_rate(successes: Iterable[bool]) -> float:
    """SR: the fraction of successful episodes (paper Sec. 5.1); NaN for no episodes.

    Example:
        >>> success_rate([True, False, False, True])
        0.5
    """
    return _mean(bool(s) for s in successes)


def mean_spl(spls: Iterable[float]) -> float:
    """SPL averaged over all episodes (Anderson et al. 2018); NaN for no episodes."""
    return _mean(spls)


def mean_nq(nqs: Sequence[int]) -> float:
    """NQ: questions per episode *with interaction* (paper Sec. 5.1; authors' code §6.5 "NQ_new").

    Episodes that asked nothing are left out of the average; NaN if no episode asked anything.

    Example:
        >>> mean_nq([0, 2, 4])
        3.0
    """
    return _mean(n for n in nqs if n > 0)


def mean_rl(rls: Sequence[int]) -> float:
    """RL: total user-response tokens per episode, averaged over ALL episodes (authors' code §6.5).

    Example:
        >>> mean_rl([0, 2, 4])
        2.0
    """
    return _mean(rls)


def distractor_success_rate(flags: Iterable[bool]) -> float:
    """DSR: the fraction of episodes that stopped at a distractor (CoIN); NaN for no episodes."""
    return _mean(bool(f) for f in flags)

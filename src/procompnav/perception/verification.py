"""Optional candidate verification: evidence thresholds and a category check before a candidate counts.

Not in the paper, whose pool takes every detection as it comes (Sec. 4.2); the authors' code
filters each detection with an MLLM yes/no question (authors' code §2.2). With
``pool.verification=verified`` a candidate counts towards N_min and enters comparison only once

1. it has enough evidence: ``min_views`` stored views, ``min_points`` cloud points and at least
   one view taken within ``max_view_distance_m`` of its centroid (until then it is *pending*);
2. the :class:`~procompnav.backends.protocols.CategoryVerifier` said it is a ``category``
   (``category_check``; asked once, on a collage of its largest views).

When the comparison stage starts for another reason than N_min (the trigger step, exhausted
exploration, the early trigger), the agent must compare with what it has: :meth:`settle` then
asks the category check about every candidate still pending, so that an instance glimpsed once is
not lost (on ProcHouse many real instances are seen in a single frame at the paper's 30 deg FOV).
The evidence thresholds thus decide what may reach N_min early; the category check decides what
enters comparison.

A "no" rejects the candidate for the episode; it stays in the pool (detections keep merging into
it, so a false positive does not come back as a new candidate) and in the record with the reason.
A check that fails (server error, unparsable reply) accepts the candidate and records why: a
flaky server should not empty the pool. When candidates merge, the survivor keeps its verdict.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from procompnav.errors import BackendError, ConfigError
from procompnav.perception.candidate import PoolCandidate
from procompnav.perception.collage import make_collage
from procompnav.perception.config import VerificationConfig

__all__ = ["CandidateVerification", "Verdict", "VerificationConfig"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Verdict:
    """The verification state of one candidate.

    Attributes:
        status: "pending" (not enough evidence yet), "accepted" or "rejected".
        reason: why: the missing evidence, the category check's answer, or its failure.
        step: the step of the decision (of the last evidence check while pending).
        answer: the category check's answer (``None``: not asked, or the check failed); not in
            :meth:`as_dict`, whose reason already says it.
    """

    status: str
    reason: str
    step: int
    answer: bool | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "reason": self.reason, "step": self.step}


class CandidateVerification:
    """Verdicts on the candidates of one pool (one episode).

    Args:
        config: ``pool.verification``.
        pool_config: the pool's settings (collage panel size and crops).
        category: the queried category c.
    """

    def __init__(self, config: VerificationConfig, pool_config: Any, category: str) -> None:
        self.config = config
        self.pool_config = pool_config
        self.category = category
        self._decided: dict[int, Verdict] = {}
        self._pending: dict[int, Verdict] = {}
        self.checks = 0

    def evidence_gap(self, cand: PoolCandidate) -> str | None:
        """What evidence ``cand`` still lacks, or ``None`` when it has enough."""
        cfg = self.config
        if len(cand.views) < cfg.min_views:
            return f"{len(cand.views)} view(s) < {cfg.min_views}"
        if len(cand.points) < cfg.min_points:
            return f"{len(cand.points)} point(s) < {cfg.min_points}"
        if cfg.max_view_distance_m is not None:
            c = cand.centroid
            nearest = min(math.hypot(v.pose.x - c[0], v.pose.y - c[1]) for v in cand.views)
            if nearest > cfg.max_view_distance_m:
                return f"nearest view {nearest:.2f} m > {cfg.max_view_distance_m} m"
        return None

    def update(self, pool: Any, verifier: Any, step: int) -> list[int]:
        """Judge every undecided candidate of ``pool`` whose evidence now suffices.

        Args:
            pool: the ``CandidatePool``.
            verifier: a ``CategoryVerifier`` (used only with ``category_check``).
            step: the current step.

        Returns:
            Ids decided this call, ascending.

        Raises:
            ConfigError: ``category_check`` is on and no verifier was built.
        """
        alive = set(pool.ids)
        self._decided = {k: v for k, v in self._decided.items() if k in alive}  # merged-away ids
        self._pending = {}
        decided: list[int] = []
        for cid in pool.ids:
            if cid in self._decided:
                continue
            cand = pool.get(cid)
            gap = self.evidence_gap(cand)
            if gap is not None:
                self._pending[cid] = Verdict("pending", gap, int(step))
                continue
            self._decided[cid] = self._check(cand, verifier, int(step))
            decided.append(cid)
        return decided

    def settle(
        self, pool: Any, verifier: Any, step: int, ids: list[int] | None = None, when: str = "at the trigger"
    ) -> list[int]:
        """Judge every pending candidate now, whatever its evidence (the stage ends without N_min).

        Args:
            pool: the ``CandidatePool``.
            verifier: a ``CategoryVerifier`` (used only with ``category_check``).
            step: the current step.
            ids: only these candidates (``None``: every pending one of ``pool``).
            when: why it is judged early, for the verdict's reason.

        Returns:
            Ids decided this call, ascending.
        """
        decided: list[int] = []
        only = None if ids is None else set(ids)
        for cid in pool.ids:
            if cid in self._decided or (only is not None and cid not in only):
                continue
            gap = self.evidence_gap(pool.get(cid)) or "enough evidence"
            verdict = self._check(pool.get(cid), verifier, int(step))
            reason = f"{verdict.reason} ({when}; {gap})"
            self._decided[cid] = Verdict(verdict.status, reason, verdict.step, verdict.answer)
            self._pending.pop(cid, None)
            decided.append(cid)
        return decided

    def _check(self, cand: PoolCandidate, verifier: Any, step: int) -> Verdict:
        if not self.config.category_check:
            return Verdict("accepted", "evidence", step)
        if verifier is None:
            raise ConfigError(
                "pool.verification.category_check is on but models.category_verifier built nothing; "
                "set models.category_verifier (offline | vlm) or pool.verification.category_check=false"
            )
        order = np.argsort([-info.area for info in cand.view_info], kind="stable")
        views = [cand.views[int(i)] for i in sorted(order[: self.config.check_views].tolist())]
        cfg = self.pool_config
        collage = make_collage(views, cfg.panel_size, cfg.crop_margin, cfg.crop_views)
        self.checks += 1
        try:
            ok = bool(verifier.is_category(collage, views, self.category))
        except BackendError as exc:  # MalformedResponse and timeouts included
            logger.warning("category check of candidate %d failed: %s", cand.id, exc)
            return Verdict("accepted", f"category check failed ({type(exc).__name__}: {exc})", step)
        if ok:
            return Verdict("accepted", f"category check: a {self.category}", step, True)
        return Verdict("rejected", f"category check: not a {self.category}", step, False)

    def accepted(self, ids: list[int]) -> list[int]:
        """The accepted ones among ``ids`` (order kept)."""
        return [i for i in ids if i in self._decided and self._decided[i].status == "accepted"]

    def not_rejected(self, ids: list[int]) -> list[int]:
        """The accepted and pending ones among ``ids`` (order kept)."""
        return [i for i in ids if i not in self._decided or self._decided[i].status != "rejected"]

    def verdict(self, cid: int) -> Verdict:
        """The verdict of candidate ``cid`` ("pending" if never judged)."""
        if cid in self._decided:
            return self._decided[cid]
        return self._pending.get(cid, Verdict("pending", "not judged yet", -1))

"""The embedded world's stand-in for a VLM category check: "is this a {category}?" from ground truth.

:class:`OfflineCategoryVerifier` answers for the instance that covers most pixels under the
candidate's view masks (the ground-truth ids ProcHouse stores with each view): yes iff that
object's canonical category is the queried one (synonyms match). It errs like a VLM asked a yes/no
existence question, at configured rates (``models.offline.category_false_accept_rate`` and
``category_false_reject_rate``). An object of a look-alike category of the query (the detector's
confusion table, :func:`~procompnav.backends.offline.confusion.confusable_categories`: a dresser
asked "is this a cabinet?") is accepted at its own, higher rate
(``models.offline.category_lookalike_accept_rate``): the objects a detector confuses with the query
are the ones a VLM's check confuses too. The error is drawn once per (scene, instance, category), so
the same object gets the same answer every time it is asked, as a model's systematic mistake would.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from procompnav.backends.offline.confusion import confusable_categories
from procompnav.backends.offline.seeding import stable_rng
from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary
from procompnav.backends.protocols import View
from procompnav.errors import BackendError
from procompnav.sim.scenegraph import SceneGraph

__all__ = ["OfflineCategoryVerifier", "majority_view_instance"]


def majority_view_instance(views: Sequence[View]) -> int:
    """The ground-truth id covering most pixels under the views' masks (ties: lowest id; 0 = none)."""
    counts: dict[int, int] = {}
    for view in views:
        ids = getattr(view, "instance_ids", None)  # a real camera has none
        if ids is None:
            continue
        under = np.asarray(ids)[np.asarray(view.mask, dtype=bool)]
        under = under[under > 0]
        if under.size:
            vals, n = np.unique(under, return_counts=True)
            for v, c in zip(vals.tolist(), n.tolist(), strict=True):
                counts[int(v)] = counts.get(int(v), 0) + int(c)
    if not counts:
        return 0
    return min(counts, key=lambda k: (-counts[k], k))


class OfflineCategoryVerifier:
    """Category check from the scene graph, with a VLM's yes/no error rates.

    Args:
        seed: seed of the errors.
        false_accept_rate: probability of "yes" for an object of another category.
        false_reject_rate: probability of "no" for an object of the queried category.
        vocab: the word lists (category synonyms).
        lookalike_accept_rate: probability of "yes" for an object whose category the detector
            confuses with the queried one (``confusable_categories``); ``None``: the same as
            ``false_accept_rate`` (look-alikes are not told apart from other objects).
    """

    def __init__(
        self,
        seed: int = 0,
        false_accept_rate: float = 0.0,
        false_reject_rate: float = 0.0,
        vocab: Vocabulary | None = None,
        lookalike_accept_rate: float | None = None,
    ) -> None:
        self.seed = int(seed)
        self.false_accept_rate = float(false_accept_rate)
        self.false_reject_rate = float(false_reject_rate)
        self.lookalike_accept_rate = (
            self.false_accept_rate if lookalike_accept_rate is None else float(lookalike_accept_rate)
        )
        self.vocab = vocab or default_vocabulary()
        self._scene: SceneGraph | None = None
        self._category_of: dict[int, str] = {}

    def set_scene(self, scene: SceneGraph) -> None:
        """Use ``scene`` as the ground truth for the coming episode."""
        self._scene = scene
        self._category_of = {o.id: self.vocab.category(o.category) for o in scene.objects}

    def is_category(self, collage: np.ndarray, views: Sequence[View], category: str) -> bool:
        """Whether the candidate of ``views`` is a ``category`` (the collage is not looked at).

        Raises:
            BackendError: no scene was set, or the views carry no instance ids.
        """
        if self._scene is None:
            raise BackendError("OfflineCategoryVerifier.set_scene(scene) must be called before is_category()")
        oid = majority_view_instance(views)
        if oid == 0:
            raise BackendError(
                "OfflineCategoryVerifier needs views with ground-truth instance ids (ProcHouse keeps "
                "them); with another simulator set models.category_verifier='vlm'"
            )
        wanted = self.vocab.category(category)
        actual = self._category_of.get(oid)
        rng = stable_rng(self.seed, "category_check", self._scene.scene_id, oid, wanted)
        if actual == wanted:
            return not rng.random() < self.false_reject_rate
        return bool(rng.random() < self.accept_rate(actual, wanted))

    def accept_rate(self, actual: str | None, wanted: str) -> float:
        """Probability of "yes" when an object of category ``actual`` is asked about ``wanted``."""
        if actual is not None and actual in confusable_categories(wanted, self.vocab):
            return self.lookalike_accept_rate
        return self.false_accept_rate

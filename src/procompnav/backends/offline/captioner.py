"""The embedded world's stand-in for the paper's MLLM captioner: describes what the chosen views show.

:class:`SceneGraphCaptioner` reads ground truth, but only what is visible: the candidate is the
instance under the views' masks (majority id), and a related object (scene-graph relation
``on_top_of`` / ``under`` / ``next_to``) is mentioned only if it covers at least
``min_visible_px`` pixels in at least one of the given views. Six diverse views therefore
mention more neighbours than one view, as the paper's multi-view description intends (Sec. 4.2).

What is said follows the paper's "Multi-view Object Description" prompt (App. J): the object's
appearance, then the nearby objects with colour, shape and relation. The prompt asks for "color,
shape" only; the default adds material, because ProcHouse draws it as the colour of the object's
parts (legs, doors, frames), a visible feature a multimodal model names when it describes
appearance ("a wooden cabinet"), and because look-alikes in ProcHouse differ in it. Size is left
out (an absolute size cannot be judged from the frames). ``attributes=("color", "shape")`` is the
prompt's literal reading. This is the embedded default, never presented as the paper's Qwen3-VL.

Noise (all off by default; the ``realistic`` preset sets the rates a VLM shows, docs/models.md
"The realistic profile"): facts left out (``omit_rate``, the own colour at ``color_omit_rate``), an object that
is not there (``hallucination_rate``), a colour said as a confusable one, a material or shape
said wrong, a relation said wrong, and paraphrase (a colour or material said with another word,
:mod:`~procompnav.backends.offline.drift`). Every draw is seeded by the views' content (the
candidate's id and the ids the views show), so the same views always get the same description.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from procompnav.backends.offline.drift import COLOR_DRIFT, MATERIAL_DRIFT
from procompnav.backends.offline.facts import INVERSE_RELATION
from procompnav.backends.offline.language import Nearby, ObjectFacts, render_description
from procompnav.backends.offline.seeding import stable_rng
from procompnav.backends.offline.vocabulary import (
    CONFUSABLE_COLORS,
    OWN_SLOTS,
    Vocabulary,
    default_vocabulary,
)
from procompnav.backends.protocols import View
from procompnav.errors import BackendError, ConfigError
from procompnav.sim.scenegraph import SceneGraph, SceneObject

__all__ = ["DEFAULT_ATTRIBUTES", "SceneGraphCaptioner", "object_facts", "related_objects"]

#: Own attributes a description states: the App. J prompt's colour and shape, plus material.
DEFAULT_ATTRIBUTES: tuple[str, ...] = ("color", "shape", "material")

logger = logging.getLogger(__name__)

_HALLUCINATED = ("box", "vase", "book", "lamp", "plant", "bottle", "basket", "clock", "bowl", "picture")


def _attr(vocab: Vocabulary, obj: SceneObject, slot: str) -> str | None:
    raw = obj.attributes.get(slot)
    if raw is None:
        return None
    return vocab.canonical(slot, str(raw)) or str(raw).lower()


def related_objects(scene: SceneGraph, target_id: int) -> list[tuple[str, int]]:
    """(relation seen from the target, other id) for every scene-graph relation of ``target_id``.

    ``Relation("on_top_of", box, cabinet)`` gives ``("on_top_of", box)`` for the cabinet (a box
    is on top of it) and ``("under", cabinet)`` for the box.
    """
    out: list[tuple[str, int]] = []
    for r in scene.relations_of(target_id):
        if r.subject == target_id and r.object != target_id:
            out.append((INVERSE_RELATION.get(r.kind, r.kind), r.object))
        elif r.object == target_id and r.subject != target_id:
            out.append((r.kind, r.subject))
    return sorted(set(out))


def object_facts(
    scene: SceneGraph,
    target_id: int,
    vocab: Vocabulary | None = None,
    attributes: Sequence[str] = OWN_SLOTS,
    visible: set[int] | None = None,
) -> ObjectFacts:
    """The ground-truth facts of one object in the fact language.

    Args:
        scene: the scene graph.
        target_id: the object's instance id.
        vocab: the word lists.
        attributes: which own slots to include ("room" is the room type of the object's room).
        visible: if given, only neighbours whose id is in it are included.
    """
    vocab = vocab or default_vocabulary()
    obj = scene.object(target_id)
    own: dict[str, str] = {}
    for slot in attributes:
        if slot == "room":
            room = scene.room(obj.room)
            if room is not None:
                own["room"] = vocab.canonical("room", room.type) or room.type.lower()
        else:
            value = _attr(vocab, obj, slot)
            if value:
                own[slot] = value
    nearby = []
    for rel, other_id in related_objects(scene, target_id):
        other = scene.get(other_id)
        if other is None or (visible is not None and other_id not in visible):
            continue
        nearby.append(
            Nearby(
                rel,
                vocab.category(other.category),
                _attr(vocab, other, "color"),
                _attr(vocab, other, "shape"),
            )
        )
    return ObjectFacts.make(own, nearby)


class SceneGraphCaptioner:
    """Multi-view description from the scene graph, restricted to what the views show.

    Args:
        seed: seed of the wording and of the noise.
        attributes: own slots to describe (default colour, shape, material; see the module docstring).
        min_visible_px: pixels a neighbour must cover in one view to count as visible.
        omit_rate: probability that each fact is left out (a model missing a detail).
        hallucination_rate: probability of adding one nearby object that is not there.
        color_confusion_rate: probability that each colour is replaced by a confusable one
            (:data:`~procompnav.backends.offline.vocabulary.CONFUSABLE_COLORS`, e.g. red → orange).
        color_omit_rate: probability that the object's own colour is left out (``None`` = ``omit_rate``).
        paraphrase_rate: probability that each colour or material value is said with another
            word (:data:`~procompnav.backends.offline.drift.COLOR_DRIFT`), one word per description.
        attribute_error_rate: probability that the object's material or shape is said as another value.
        relation_error_rate: probability that each nearby object's relation is said as another one.
        vocab: the word lists.
    """

    def __init__(
        self,
        seed: int = 0,
        attributes: Sequence[str] = DEFAULT_ATTRIBUTES,
        min_visible_px: int = 20,
        omit_rate: float = 0.0,
        hallucination_rate: float = 0.0,
        color_confusion_rate: float = 0.0,
        color_omit_rate: float | None = None,
        paraphrase_rate: float = 0.0,
        attribute_error_rate: float = 0.0,
        relation_error_rate: float = 0.0,
        vocab: Vocabulary | None = None,
    ) -> None:
        bad = [a for a in attributes if a not in OWN_SLOTS]
        if bad:
            raise ConfigError(f"captioner attributes {bad} are unknown; choose from {list(OWN_SLOTS)}")
        self.seed = int(seed)
        self.attributes = tuple(attributes)
        self.min_visible_px = int(min_visible_px)
        self.omit_rate = float(omit_rate)
        self.hallucination_rate = float(hallucination_rate)
        self.color_confusion_rate = float(color_confusion_rate)
        self.color_omit_rate = self.omit_rate if color_omit_rate is None else float(color_omit_rate)
        self.paraphrase_rate = float(paraphrase_rate)
        self.attribute_error_rate = float(attribute_error_rate)
        self.relation_error_rate = float(relation_error_rate)
        self.vocab = vocab or default_vocabulary()
        self._scene: SceneGraph | None = None

    def set_scene(self, scene: SceneGraph) -> None:
        """Use ``scene`` as the ground truth for the coming episode."""
        self._scene = scene

    def candidate_id(self, views: Sequence[View]) -> int:
        """The instance the views show: the majority non-zero id under the masks, over all views.

        Raises:
            BackendError: no view carries instance ids, or no object lies under the masks.
        """
        counts: dict[int, int] = {}
        for v in views:
            if v.instance_ids is None:
                continue
            ids = np.asarray(v.instance_ids)[np.asarray(v.mask, dtype=bool)]
            vals, cnt = np.unique(ids[ids > 0], return_counts=True)
            for i, c in zip(vals.tolist(), cnt.tolist(), strict=True):
                counts[i] = counts.get(i, 0) + c
        if not any(v.instance_ids is not None for v in views):
            raise BackendError(
                "SceneGraphCaptioner needs ground-truth instance ids in the views (ProcHouse gives them); "
                "for a simulator without them set models.captioner='vlm'"
            )
        if not counts:
            raise BackendError("SceneGraphCaptioner: no object lies under the candidate's masks in any view")
        return max(sorted(counts), key=lambda i: counts[i])  # ties → the smaller id

    def visible_ids(self, views: Sequence[View]) -> set[int]:
        """Ids covering at least ``min_visible_px`` pixels in at least one of ``views``."""
        seen: set[int] = set()
        for v in views:
            if v.instance_ids is None:
                continue
            vals, cnt = np.unique(np.asarray(v.instance_ids), return_counts=True)
            seen.update(int(i) for i, c in zip(vals, cnt, strict=True) if i > 0 and c >= self.min_visible_px)
        return seen

    def facts(self, views: Sequence[View]) -> tuple[int, ObjectFacts]:
        """(candidate id, the facts the description will state, noise applied)."""
        if self._scene is None:
            raise BackendError("SceneGraphCaptioner.set_scene(scene) must be called before describe()")
        target = self.candidate_id(views)
        if self._scene.get(target) is None:
            raise BackendError(
                f"instance {target} under the candidate's mask is not in scene {self._scene.scene_id!r}"
            )
        visible = self.visible_ids(views)
        facts = object_facts(self._scene, target, self.vocab, self.attributes, visible)
        key = (self._scene.scene_id, target, tuple(sorted(visible)))
        facts = self._noisy(facts, stable_rng(self.seed, "caption", *key))
        return target, self._misstated(facts, stable_rng(self.seed, "misstate", *key))

    def _misstated(self, facts: ObjectFacts, rng: np.random.Generator) -> ObjectFacts:
        """Material or shape said as another value, relations said as another relation."""
        if not (self.attribute_error_rate or self.relation_error_rate):
            return facts
        own = dict(facts.own)
        for slot in ("material", "shape"):
            if slot in own and rng.random() < self.attribute_error_rate:
                options = [v for v in self.vocab.values.get(slot, ()) if v != own[slot]]
                if options:
                    own[slot] = options[int(rng.integers(len(options)))]
        nearby = []
        for n in facts.nearby:
            if n.relation is not None and rng.random() < self.relation_error_rate:
                others = [r for r in ("on_top_of", "under", "next_to") if r != n.relation]
                n = Nearby(others[int(rng.integers(2))], n.category, n.color, n.shape)
            nearby.append(n)
        return ObjectFacts.make(own, nearby, facts.absent, facts.not_own)

    def surface_words(self, facts: ObjectFacts, rng: np.random.Generator) -> dict[tuple[str, str], str]:
        """(slot, value) → the word this description says instead of the canonical one (paraphrase)."""
        if not self.paraphrase_rate:
            return {}
        values = [("color", v) for s, v in facts.own if s == "color"]
        values += [("material", v) for s, v in facts.own if s == "material"]
        values += [("color", n.color) for n in facts.nearby if n.color]
        out: dict[tuple[str, str], str] = {}
        for slot, v in dict.fromkeys(values):
            options = (COLOR_DRIFT if slot == "color" else MATERIAL_DRIFT).get(v, ())
            if options and rng.random() < self.paraphrase_rate:
                out[(slot, v)] = options[int(rng.integers(len(options)))]
        return out

    def _noisy(self, facts: ObjectFacts, rng: np.random.Generator) -> ObjectFacts:
        if not (
            self.omit_rate or self.hallucination_rate or self.color_confusion_rate or self.color_omit_rate
        ):
            return facts

        def confuse(color: str | None) -> str | None:
            if color and color in CONFUSABLE_COLORS and rng.random() < self.color_confusion_rate:
                options = CONFUSABLE_COLORS[color]
                return options[int(rng.integers(len(options)))]
            return color

        own = {
            s: (confuse(v) if s == "color" else v)
            for s, v in facts.own
            if rng.random() >= (self.color_omit_rate if s == "color" else self.omit_rate)
        }
        nearby = [
            Nearby(n.relation, n.category, confuse(n.color), n.shape)
            for n in facts.nearby
            if rng.random() >= self.omit_rate
        ]
        if rng.random() < self.hallucination_rate:
            colors = self.vocab.values.get("color", ("red",))
            nearby.append(
                Nearby(
                    ("on_top_of", "under", "next_to")[int(rng.integers(3))],
                    _HALLUCINATED[int(rng.integers(len(_HALLUCINATED)))],
                    colors[int(rng.integers(len(colors)))],
                )
            )
        return ObjectFacts.make({k: v for k, v in own.items() if v}, nearby)

    def describe(self, collage: np.ndarray, views: Sequence[View], category: str) -> str:
        """Describe the candidate the ``views`` show, calling it ``category`` (``collage`` is unused).

        Raises:
            BackendError: no scene was set, or the views carry no instance ids.
        """
        target, facts = self.facts(views)
        assert self._scene is not None
        wording = stable_rng(self.seed, "wording", self._scene.scene_id, target)
        if not self.paraphrase_rate:
            return render_description(facts, category, wording, self.vocab)
        visible = tuple(sorted(self.visible_ids(views)))
        surface = self.surface_words(
            facts, stable_rng(self.seed, "paraphrase", self._scene.scene_id, target, visible)
        )
        return render_description(facts, category, wording, self.vocab, surface=surface)

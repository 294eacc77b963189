"""Everything true about the target instance, read from the scene graph, for the oracle user.

:class:`OracleKnowledge` (what :class:`procompnav.users.oracle.OracleUser` asks) holds the
target's full ground truth (own colour, material, size, shape, room and every related object,
visible or not) in the offline captioner's vocabulary, and judges attribute phrases under the
closed-world rule: what the scene graph does not state about the target is false. It reads the
scene through the offline back-ends' fact language (``procompnav.backends.offline``, the layer
beside this one), so the oracle and the offline captioner share one vocabulary.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from procompnav.backends.offline.captioner import object_facts, related_objects
from procompnav.backends.offline.language import (
    ENTAILED,
    Nearby,
    ObjectFacts,
    judge_all,
    parse_claims,
    render_description,
)
from procompnav.backends.offline.questions import answer_sentence, asked_topics
from procompnav.backends.offline.vocabulary import (
    CONFUSABLE_COLORS,
    OWN_SLOTS,
    Vocabulary,
    default_vocabulary,
)
from procompnav.sim.scenegraph import SceneGraph

__all__ = ["FILLER_SENTENCES", "OracleKnowledge", "PerceptionErrors"]

#: Sentences a VLM's open answer carries besides the facts; none names anything the parser reads
#: (``tests/backends/test_realistic.py`` checks that each parses to no fact).
FILLER_SENTENCES: tuple[str, ...] = (
    "Based on what I can see in the image, here is what I can tell you about it.",
    "The view shows it fairly clearly, so I am quite confident about these details.",
    "I hope this description helps you find the right one in the house.",
    "Let me know if you need any further details to tell it apart from similar ones.",
    "The lighting in the image is even, which makes the details easy to make out.",
    "It appears to be in good condition, and nothing about it looks unusual or damaged.",
    "From this angle I cannot see every side of it, but the visible parts are clear.",
    "These are the main details I notice when I look at the image.",
)


@dataclass(frozen=True)
class PerceptionErrors:
    """How often a VLM user misjudges what the target image shows (probabilities per judgement).

    Attributes:
        color: the colour of an object.
        attribute: its material, shape or size.
        existence: whether a nearby object is there.
        relation: how it stands to the target (on top, under, next to).
        small_factor: multiplier of every rate for a small object (a cup, a vase).
    """

    color: float = 0.0
    attribute: float = 0.0
    existence: float = 0.0
    relation: float = 0.0
    small_factor: float = 1.0

    @property
    def off(self) -> bool:
        """No error at all."""
        return not (self.color or self.attribute or self.existence or self.relation)


class OracleKnowledge:
    """Ground truth about one target instance.

    Args:
        scene: the scene graph.
        target_id: the target's instance id.
        vocab: the word lists (default: the ProcHouse vocabulary).
        category: the word to call the target by (default: its scene-graph category).

    Raises:
        KeyError: ``target_id`` is not in ``scene``.
    """

    def __init__(
        self, scene: SceneGraph, target_id: int, vocab: Vocabulary | None = None, category: str | None = None
    ) -> None:
        self.vocab = vocab or default_vocabulary()
        obj = scene.object(target_id)
        self.target_id = int(target_id)
        self.category = category or obj.category
        self.facts: ObjectFacts = object_facts(scene, target_id, self.vocab, OWN_SLOTS)
        self.target_small = bool(obj.small)
        # category → whether every related object of that category is small (a cup on top)
        small: dict[str, bool] = {}
        for _, other_id in related_objects(scene, target_id):
            other = scene.get(other_id)
            if other is not None:
                c = self.vocab.category(other.category)
                small[c] = small.get(c, True) and bool(other.small)
        self.small_related = small

    def _scaled(self, p: float, small: bool, errors: PerceptionErrors) -> float:
        return min(1.0, p * (errors.small_factor if small else 1.0))

    def error_probability(self, attribute: str, errors: PerceptionErrors) -> float:
        """The probability that a VLM looking at the target answers ``attribute`` wrongly.

        Each claim of the phrase adds its judgements: an own colour (``errors.color``), an own
        material / shape / size (``errors.attribute``), a nearby object's existence
        (``errors.existence``), its colour, its relation; small objects are harder
        (``errors.small_factor``). Independent judgements combine as 1 − Π(1 − pᵢ).
        """
        if errors.off:
            return 0.0
        ps: list[float] = []
        for c in parse_claims(attribute, self.category, self.vocab):
            if c.slot == "color":
                ps.append(self._scaled(errors.color, self.target_small, errors))
            elif c.slot in ("material", "shape", "size"):
                ps.append(self._scaled(errors.attribute, self.target_small, errors))
            elif c.slot == "nearby" and isinstance(c.value, Nearby):
                n = c.value
                small = self.small_related.get(n.category or "", False)
                ps.append(self._scaled(errors.existence, small, errors))
                if n.color:
                    ps.append(self._scaled(errors.color, small, errors))
                if n.relation is not None:
                    ps.append(self._scaled(errors.relation, small, errors))
        keep = 1.0
        for p in ps:
            keep *= 1.0 - p
        return 1.0 - keep

    def perceived(self, rng: np.random.Generator, errors: PerceptionErrors) -> ObjectFacts:
        """The facts as a VLM reads them off the target image, with ``errors`` applied once.

        Colours are confused (:data:`~procompnav.backends.offline.vocabulary.CONFUSABLE_COLORS`),
        nearby objects are missed, relations are misread.
        """

        def color(value: str | None, small: bool) -> str | None:
            p = self._scaled(errors.color, small, errors)
            if value and value in CONFUSABLE_COLORS and rng.random() < p:
                options = CONFUSABLE_COLORS[value]
                return options[int(rng.integers(len(options)))]
            return value

        own = {s: (color(v, self.target_small) or v if s == "color" else v) for s, v in self.facts.own}
        nearby = []
        for n in self.facts.nearby:
            small = self.small_related.get(n.category or "", False)
            if rng.random() < self._scaled(errors.existence, small, errors):
                continue
            rel = n.relation
            if rel is not None and rng.random() < self._scaled(errors.relation, small, errors):
                others = [r for r in ("on_top_of", "under", "next_to") if r != rel]
                rel = others[int(rng.integers(2))]
            nearby.append(Nearby(rel, n.category, color(n.color, small), n.shape))
        return ObjectFacts.make(own, nearby)

    def answer_open_vlm(
        self,
        question: str,
        rng: np.random.Generator,
        target_tokens: int,
        errors: PerceptionErrors,
        count: Callable[[str], int],
    ) -> str:
        """An open answer as a VLM gives it, about ``target_tokens`` tokens long (by ``count``).

        The asked facts first, then the target's salient facts, then the polite sentences a VLM
        adds (:data:`FILLER_SENTENCES`) until the answer reaches ``target_tokens``. The facts are
        those :meth:`perceived` reads (with ``errors``).
        """
        facts = self.perceived(rng, errors)
        topics = asked_topics(question) or ["color", "shape", "nearby"]
        parts = [answer_sentence(facts, topics, self.vocab)]
        parts.append(render_description(facts, self.category, rng, self.vocab))
        fillers = list(rng.permutation(len(FILLER_SENTENCES)))
        while fillers and count(" ".join(parts)) < target_tokens:
            parts.append(FILLER_SENTENCES[int(fillers.pop())])
        return " ".join(parts)

    def understands(self, attribute: str) -> bool:
        """Whether the attribute phrase makes any claim in the vocabulary ("looks nice" makes none).

        The oracle user asks this first: an attribute it cannot read gets an error answer, never a
        silent "No" (docs/architecture.md "Errors").
        """
        return bool(parse_claims(attribute, self.category, self.vocab))

    def holds(self, attribute: str) -> bool:
        """Whether the target has the attribute phrase ("red box nearby", "a tv on top", "wooden").

        Every claim the phrase makes must be true (closed world). A phrase that cannot be parsed
        is ``False`` here; callers that answer a user's question check :meth:`understands` first.
        """
        claims = parse_claims(attribute, self.category, self.vocab)
        return bool(claims) and judge_all(claims, self.facts, closed_world=True) == ENTAILED

    def answer_open(self, question: str) -> str:
        """A truthful one-sentence answer to an open question, e.g. "It is red and made of wood.".

        The topics asked (colour, material, shape, size, room, on top, under, next to, nearby) are
        read from key words; a question naming none gets colour, shape and everything nearby.
        """
        topics = asked_topics(question) or ["color", "shape", "nearby"]
        return answer_sentence(self.facts, topics, self.vocab)

    def description(self) -> str:
        """All ground-truth facts in the captioner's wording (first wording variant)."""
        return render_description(self.facts, self.category, None, self.vocab)

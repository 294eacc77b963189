"""Facts about an object and the judging of claims against them (the offline models' fact language).

See :mod:`procompnav.backends.offline.language` for the wording and the judging rules.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Final, Literal

from procompnav.backends.offline.vocabulary import OWN_SLOTS

__all__ = [
    "CONTRADICTED",
    "ENTAILED",
    "INVERSE_RELATION",
    "RELATION_ORDER",
    "NEUTRAL",
    "Claim",
    "Nearby",
    "ObjectFacts",
    "Verdict",
    "claims_of",
    "judge",
    "judge_all",
]

ENTAILED: Final = "entailed"
NEUTRAL: Final = "neutral"
CONTRADICTED: Final = "contradicted"
Verdict = Literal["entailed", "neutral", "contradicted"]

#: rendering order of relations (None = just "nearby")
RELATION_ORDER = ("on_top_of", "under", "next_to", None)
#: the same relation seen from the other object: a box on top of a cabinet has the cabinet under it
INVERSE_RELATION = {"on_top_of": "under", "under": "on_top_of", "next_to": "next_to"}


@dataclass(frozen=True, order=True)
class Nearby:
    """An object near the described one: ``category`` is ``relation`` the object (None = "nearby")."""

    relation: str | None
    category: str | None
    color: str | None = None
    shape: str | None = None

    def sort_key(self) -> tuple[int, str, str, str]:
        """Rendering order: on top, under, next to, nearby; then by category, colour, shape."""
        return (RELATION_ORDER.index(self.relation), self.category or "", self.color or "", self.shape or "")


@dataclass(frozen=True)
class ObjectFacts:
    """What is known about one object.

    Attributes:
        own: slot → value for the slots of :data:`OWN_SLOTS` that are known.
        nearby: the nearby objects, a set in canonical order.
        absent: what is known NOT to be there (``Nearby(relation, None)`` = nothing at all there).
        not_own: (slot, value) pairs known to be false ("it is not red").
    """

    own: tuple[tuple[str, str], ...] = ()
    nearby: tuple[Nearby, ...] = ()
    absent: tuple[Nearby, ...] = ()
    not_own: tuple[tuple[str, str], ...] = ()

    @classmethod
    def make(
        cls,
        own: dict[str, str] | None = None,
        nearby: Iterable[Nearby] = (),
        absent: Iterable[Nearby] = (),
        not_own: Iterable[tuple[str, str]] = (),
    ) -> ObjectFacts:
        """Canonical form: own slots in :data:`OWN_SLOTS` order, sets sorted and de-duplicated."""
        own = own or {}
        own_t = tuple((s, own[s]) for s in OWN_SLOTS if own.get(s))
        return cls(
            own_t,
            tuple(sorted(set(nearby), key=Nearby.sort_key)),
            tuple(sorted(set(absent), key=Nearby.sort_key)),
            tuple(sorted(set(not_own))),
        )

    def get(self, slot: str) -> str | None:
        """The value of own ``slot`` or ``None``."""
        return dict(self.own).get(slot)

    def merged(self, other: ObjectFacts) -> ObjectFacts:
        """``other`` added to these facts (``other`` wins on own slots; a new fact clears its negation)."""
        own = {**dict(self.own), **dict(other.own)}
        not_own = {p for p in self.not_own if own.get(p[0]) != p[1]} | set(other.not_own)
        nearby = set(self.nearby) | set(other.nearby)
        absent = {a for a in self.absent if not any(_covers(a, n) for n in other.nearby)} | set(other.absent)
        return ObjectFacts.make(own, nearby, absent, not_own)

    @property
    def empty(self) -> bool:
        """Nothing known."""
        return not (self.own or self.nearby or self.absent or self.not_own)


@dataclass(frozen=True)
class Claim:
    """One checkable statement about an object, parsed from an attribute phrase.

    Attributes:
        slot: an own slot ("color", ...) or ``"nearby"``.
        value: the own value, or for ``"nearby"`` the :class:`Nearby` pattern (``None`` fields = any).
        negated: the phrase denies it ("not red", "no tv on top", "nothing on top").
    """

    slot: str
    value: str | Nearby
    negated: bool = False


def claims_of(facts: ObjectFacts) -> list[Claim]:
    """Every fact as a claim: own slots, nearby objects, then the negative facts."""
    out = [Claim(s, v) for s, v in facts.own]
    out += [Claim("nearby", n) for n in facts.nearby]
    out += [Claim("nearby", a, negated=True) for a in facts.absent]
    out += [Claim(s, v, negated=True) for s, v in facts.not_own]
    return out


# ---- judging -------------------------------------------------------------------------------------
def _covers(pattern: Nearby, n: Nearby) -> bool:
    """Whether fact ``n`` satisfies ``pattern`` (None fields of the pattern match anything).

    Also: whether the absence ``pattern`` ("no red box on top") rules out every way ``n`` could hold.
    """
    return (
        (pattern.relation is None or pattern.relation == n.relation)
        and (pattern.category is None or pattern.category == n.category)
        and (pattern.color is None or pattern.color == n.color)
        and (pattern.shape is None or pattern.shape == n.shape)
    )


def judge(claim: Claim, facts: ObjectFacts, closed_world: bool = False) -> Verdict:
    """Whether ``facts`` entail, contradict or leave open ``claim`` (rules in the module docstring)."""
    v = _judge_positive(claim, facts, closed_world)
    if claim.negated and v != NEUTRAL:
        return CONTRADICTED if v == ENTAILED else ENTAILED
    return v


def _judge_positive(claim: Claim, facts: ObjectFacts, closed_world: bool) -> Verdict:
    if claim.slot != "nearby":
        have = facts.get(claim.slot)
        if have == claim.value:
            return ENTAILED
        if have is not None or (claim.slot, claim.value) in facts.not_own:
            return CONTRADICTED
        return CONTRADICTED if closed_world else NEUTRAL
    p = claim.value
    assert isinstance(p, Nearby)
    if any(_covers(p, n) for n in facts.nearby):
        return ENTAILED
    if any(_covers(a, p) for a in facts.absent):
        return CONTRADICTED
    if closed_world:
        return CONTRADICTED
    if p.category is not None:
        same = [
            n
            for n in facts.nearby
            if n.category == p.category and (p.relation is None or n.relation == p.relation)
        ]
        if same and all(
            (p.color and n.color and n.color != p.color) or (p.shape and n.shape and n.shape != p.shape)
            for n in same
        ):
            return CONTRADICTED
        if p.relation == "on_top_of" and any(n.relation == "on_top_of" for n in facts.nearby) and not same:
            return CONTRADICTED
    return NEUTRAL


def judge_all(claims: Sequence[Claim], facts: ObjectFacts, closed_world: bool = False) -> Verdict:
    """A conjunction: entailed iff every claim is, contradicted iff any is, else neutral (also if empty)."""
    if not claims:
        return NEUTRAL
    verdicts = [judge(c, facts, closed_world) for c in claims]
    if CONTRADICTED in verdicts:
        return CONTRADICTED
    return ENTAILED if all(v == ENTAILED for v in verdicts) else NEUTRAL

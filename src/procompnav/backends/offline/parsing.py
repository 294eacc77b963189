"""Reading descriptions and attribute phrases into facts and claims (rules in :mod:`.language`)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from typing import Literal

from procompnav.backends.offline.facts import INVERSE_RELATION, Claim, Nearby, ObjectFacts, claims_of
from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary

__all__ = ["parse_claims", "parse_description"]

# relation markers (phrases) → relation, None = "near" (any relation)
_MARKERS: dict[tuple[str, ...], str | None] = {
    ("on", "top", "of"): "on_top_of",
    ("on", "top"): "on_top_of",
    ("atop",): "on_top_of",
    ("on",): "on_top_of",
    ("above",): "on_top_of",
    ("upon",): "on_top_of",
    ("under",): "under",
    ("underneath",): "under",
    ("beneath",): "under",
    ("below",): "under",
    ("next", "to"): "next_to",
    ("beside",): "next_to",
    ("alongside",): "next_to",
    ("adjacent", "to"): "next_to",
    ("to", "the", "left", "of"): "next_to",
    ("to", "the", "right", "of"): "next_to",
    ("nearby",): None,
    ("near",): None,
    ("close", "to"): None,
    ("close", "by"): None,
    ("around",): None,
    ("surrounding",): None,
    ("in", "the", "vicinity"): None,
}
_MARKER_LEN = max(len(k) for k in _MARKERS)
_INDEFINITE = {"a", "an", "another", "one", "some", "two", "three", "several", "other", "no"}
_DEFINITE = {"the", "this", "that", "its"}
_SELF = {"it", "itself"}
_NEGATION = {"no", "not", "without", "nothing", "none", "isn't", "aren't", "never"}
_NOTHING = {"nothing", "none"}
_COPULAS = {
    "is",
    "are",
    "sits",
    "stands",
    "lies",
    "rests",
    "placed",
    "located",
    "standing",
    "sitting",
    "lying",
}
_CLAUSE_WORDS = {"with", "while", "whereas", "but", "which", "where", "and", "there"}
_TOKEN = re.compile(r"[a-z0-9]+(?:[-'][a-z0-9]+)*|[.,;:!?\n]")


# ---- tokenising and parsing -----------------------------------------------------------------------
def _tokens(text: str) -> list[str]:
    text = text.lower().replace("colour", "color").replace("grey", "gray")
    return _TOKEN.findall(text)


def _marker_at(tokens: list[str], i: int) -> tuple[int, str | None] | None:
    for n in range(min(_MARKER_LEN, len(tokens) - i), 0, -1):
        key = tuple(tokens[i : i + n])
        if key in _MARKERS:
            return n, _MARKERS[key]
    return None


def _split_clauses(tokens: list[str], vocab: Vocabulary) -> list[list[str]]:
    """Sentences → clauses; a comma or "and" splits only before a new noun phrase or relation."""
    out: list[list[str]] = []
    cur: list[str] = []

    def starts_phrase(j: int) -> bool:
        if j >= len(tokens):
            return False
        t = tokens[j]
        return (
            t in _INDEFINITE
            or t in _DEFINITE
            or t in _SELF
            or t in _CLAUSE_WORDS
            or t in _NOTHING
            or _marker_at(tokens, j) is not None
        )

    for i, t in enumerate(tokens):
        if t in (".", "!", "?", "\n", ";", ":"):
            if cur:
                out.append(cur)
            cur = []
            out.append([])  # sentence boundary marker
            continue
        if t == "," and starts_phrase(i + 1):
            if cur:
                out.append(cur)
            cur = []
            continue
        if t in ("and", "with", "while", "whereas", "but", "which", "where") and cur and starts_phrase(i + 1):
            out.append(cur)
            cur = []
            continue
        if t != ",":
            cur.append(t)
    if cur:
        out.append(cur)
    return out


@dataclass
class _Mention:
    category: str | None  # None = the described object itself ("it"); "" = any object ("something")
    det: str  # "indef", "def", "room" or ""
    adjs: dict[str, str] = field(default_factory=dict)
    negated: bool = False  # a negation stood between the previous mention and this one
    pos: int = 0  # token index in the clause


@dataclass
class _Clause:
    mentions: list[_Mention]
    trailing: dict[str, str]  # adjectives after the last noun ("the cabinet is red")
    trailing_negated: bool
    relation: str | None | Literal["unset"]
    nothing: bool
    existential: bool  # "there is ...": what it introduces is another object
    inverted: bool  # "it is on top of a table": the object is the relation's subject


_SOMETHING = {"something", "anything", "object", "objects", "item", "items", "thing", "things"}


def _parse_clause(tokens: list[str], vocab: Vocabulary) -> _Clause:
    mentions: list[_Mention] = []
    pending: dict[str, str] = {}
    relation: str | None | Literal["unset"] = "unset"
    det = ""
    neg = nothing = False

    marker_pos = -1

    def mention(category: str | None, kind: str, adjs: dict[str, str]) -> None:
        nonlocal pending, det, neg
        mentions.append(_Mention(category, kind, adjs, neg, i))
        pending, det, neg = {}, "", False

    i = 0
    while i < len(tokens):
        t = tokens[i]
        mk = _marker_at(tokens, i)
        hit = vocab.lookup(tokens, i)
        if mk is not None and (hit is None or hit[0] < mk[0]):
            if relation == "unset":
                relation, marker_pos = mk[1], i
            i += mk[0]
            continue
        if hit is not None:
            n, kind, canon = hit
            if kind == "category":
                mention(canon, det, dict(pending))
            elif kind == "room":
                mention(None, "room", {"room": canon})
            else:
                pending.setdefault(kind, canon)
            i += n
            continue
        if t in _INDEFINITE:
            det = "indef"
        elif t in _DEFINITE:
            det = "def"
        elif t in _SELF:
            mention(None, "def", dict(pending))
        elif t in _SOMETHING:
            mention("", det, dict(pending))
        if t in _NEGATION:
            neg = True
            nothing = nothing or t in _NOTHING
        i += 1
    existential = any(
        a == "there" and b in ("is", "are", "stands", "lies", "sits")
        for a, b in zip(tokens, tokens[1:], strict=False)
    )
    first = next((m for m in mentions if m.det != "room"), None)
    # "it is / sits / stands on top of a table": the described object is on top, so the table is under it
    inverted = (
        first is not None
        and relation in INVERSE_RELATION
        and first.pos < marker_pos
        and first.pos + 1 < len(tokens)
        and tokens[first.pos + 1] in _COPULAS
    )
    return _Clause(mentions, pending, neg, relation, nothing, existential, inverted)


def _parse(
    text: str, category: str | None, vocab: Vocabulary, default_relation: str | None | Literal["unset"]
) -> ObjectFacts:
    target = vocab.category(category) if category else None
    sentences: list[list[_Clause]] = [[]]
    for clause in _split_clauses(_tokens(text), vocab):
        if not clause:
            sentences.append([])
        else:
            sentences[-1].append(_parse_clause(clause, vocab))
    if target is None:  # the first category named is the object described
        target = next((m.category for s in sentences for c in s for m in c.mentions if m.category), None)
    own: dict[str, str] = {}
    not_own: set[tuple[str, str]] = set()
    nearby: set[Nearby] = set()
    absent: set[Nearby] = set()

    def add_own(slot: str, value: str, negated: bool) -> None:
        if negated:
            not_own.add((slot, value))
        else:
            own.setdefault(slot, value)

    for clauses in sentences:
        rels = [c.relation for c in clauses]
        for k, c in enumerate(clauses):
            rel = rels[k]
            if rel == "unset":  # inherit: the previous clause's relation, else the next one's
                prev = [r for r in rels[:k] if r != "unset"]
                nxt = [r for r in rels[k + 1 :] if r != "unset"]
                rel = prev[-1] if prev else (nxt[0] if nxt else default_relation)
            subject: Nearby | None = None
            subject_seen = self_seen = False
            for m in c.mentions:
                if m.det == "room":
                    add_own("room", m.adjs["room"], m.negated)
                    continue
                # "a cabinet" is another cabinet only where the clause is about other objects
                other = (
                    m.det == "indef"
                    and rel != "unset"
                    and (c.relation != "unset" or c.existential or self_seen or k > 0)
                )
                is_self = m.category is None or (m.category == target and not other)
                self_seen = self_seen or is_self
                if is_self:
                    subject_seen = True
                    for slot, v in m.adjs.items():
                        add_own(slot, v, m.negated)
                    continue
                nrel = None if rel == "unset" else rel
                if nrel is not None and c.inverted and c.mentions[0].category in (None, target):
                    nrel = INVERSE_RELATION[nrel]
                nb = Nearby(nrel, m.category or None, m.adjs.get("color"), m.adjs.get("shape"))
                if m.negated:
                    absent.add(nb)
                else:
                    nearby.add(nb)
                    if not subject_seen and subject is None:
                        subject = nb
                subject_seen = True
            if c.trailing:  # "the vase on top of it is blue": trailing adjectives describe the subject
                if subject is None or c.trailing_negated:
                    for slot, v in c.trailing.items():
                        add_own(slot, v, c.trailing_negated)
                else:
                    nearby.discard(subject)
                    nearby.add(
                        replace(
                            subject,
                            color=subject.color or c.trailing.get("color"),
                            shape=subject.shape or c.trailing.get("shape"),
                        )
                    )
            if c.nothing and rel != "unset" and not any(m.category not in (None, target) for m in c.mentions):
                absent.add(Nearby(rel, None))
    return ObjectFacts.make(own, nearby, absent, not_own)


def parse_description(
    text: str,
    category: str | None = None,
    vocab: Vocabulary | None = None,
    default_relation: str | None | Literal["unset"] = "unset",
) -> ObjectFacts:
    """Read the facts a description states about the ``category`` object.

    Args:
        text: a description in (roughly) the captioner's wording, or a user's answer.
        category: the described object's category (any synonym); ``None`` = the first one named.
        vocab: the word lists (default: :func:`default_vocabulary`).
        default_relation: relation of nearby objects named without one (e.g. from the question
            "What is on top of it?"); ``"unset"`` leaves them as just "nearby".
    """
    return _parse(text, category, vocab or default_vocabulary(), default_relation)


def parse_claims(phrase: str, category: str | None = None, vocab: Vocabulary | None = None) -> list[Claim]:
    """Parse an attribute phrase ("red box nearby", "a TV on top", "wooden", "not red") into claims.

    Returns:
        The conjunction of claims the phrase makes; empty if nothing in it can be read.
    """
    facts = _parse(phrase, category, vocab or default_vocabulary(), "unset")
    return claims_of(facts)

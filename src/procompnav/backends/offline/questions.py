"""Open-ended questions about an object in the fact language: what a question asks, how to answer it."""

from __future__ import annotations

import re

from procompnav.backends.offline.language import ObjectFacts, render_nearby
from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary

__all__ = ["QUESTION_ORDER", "answer_sentence", "asked_topics", "question_text"]

#: Topics an open question can ask about: the own slots, one relation, or everything nearby.
QUESTION_ORDER: tuple[str, ...] = (
    "color",
    "on_top_of",
    "next_to",
    "under",
    "shape",
    "material",
    "size",
    "room",
)

_KEYWORDS: tuple[tuple[str, str], ...] = (
    ("color", r"\bcolou?rs?\b|\bcolou?red\b|\bhue\b"),
    ("material", r"\bmaterials?\b|\bmade (?:of|from)\b|\bwhat is it made\b"),
    ("shape", r"\bshapes?\b|\bshaped\b"),
    ("size", r"\bsizes?\b|\bhow (?:big|large|small|tall)\b|\bbig\b"),
    ("room", r"\brooms?\b|\bwhere\b"),
    ("on_top_of", r"\bon top\b|\bon it\b|\bon the\b|\babove\b|\batop\b|\bplaced on\b"),
    ("under", r"\bunder\b|\bbelow\b|\bbeneath\b|\bunderneath\b"),
    ("next_to", r"\bnext to\b|\bbeside\b|\badjacent\b|\bto the (?:left|right)\b"),
    ("nearby", r"\bnear\b|\bnearby\b|\baround\b|\bsurround|\bclose to\b|\bobjects?\b|\bneighbou?r"),
)

_QUESTIONS = {
    "color": "What color is the {c}?",
    "on_top_of": "What is on top of the {c}?",
    "next_to": "What is next to the {c}?",
    "under": "What is under the {c}?",
    "shape": "What shape is the {c}?",
    "material": "What is the {c} made of?",
    "size": "How big is the {c}?",
    "room": "Which room is the {c} in?",
    "nearby": "What objects are near the {c}?",
}
_REL_PHRASE = {"on_top_of": "on top of it", "under": "under it", "next_to": "next to it", None: "near it"}


def asked_topics(question: str) -> list[str]:
    """The topics (:data:`QUESTION_ORDER` and ``"nearby"``) ``question`` asks about, in that order.

    Example:
        >>> asked_topics("What colour is it, and what is on top of it?")
        ['color', 'on_top_of']
    """
    q = question.lower()
    return [topic for topic, pattern in _KEYWORDS if re.search(pattern, q)]


def question_text(topic: str, category: str) -> str:
    """The open question about ``topic`` ("What is on top of the cabinet?")."""
    return _QUESTIONS[topic].format(c=category.lower())


def _own_phrase(slot: str, value: str, vocab: Vocabulary) -> str:
    size = "medium-sized" if value == "medium" else value
    return {"material": f"made of {value}", "room": f"in the {value}", "size": size}.get(slot, value)


def answer_sentence(facts: ObjectFacts, topics: list[str], vocab: Vocabulary | None = None) -> str:
    """One sentence stating the facts about ``topics`` ("It is red, with a box on top of it.").

    A relation with nothing there is answered "nothing on top of it"; an own slot the facts do not
    hold is left out (and "I don't know." is said when nothing is left).
    """
    vocab = vocab or default_vocabulary()
    own = [_own_phrase(t, facts.get(t) or "", vocab) for t in topics if t in dict(facts.own)]
    rels: list[str | None] = []
    for t in topics:
        if t == "nearby":
            rels += [r for r in ("on_top_of", "under", "next_to", None) if r not in rels]
        elif t in ("on_top_of", "under", "next_to") and t not in rels:
            rels.append(t)
    parts: list[str] = []
    for r in rels:
        group = [render_nearby(n) for n in facts.nearby if n.relation == r]
        if group:
            items = group[0] if len(group) == 1 else ", ".join(group[:-1]) + " and " + group[-1]
            parts.append(f"{items} {_REL_PHRASE[r]}")
        elif r is not None and "nearby" not in topics:
            parts.append(f"nothing {_REL_PHRASE[r]}")
    if "nearby" in topics and not parts:
        parts.append("nothing near it")
    if own:
        text = "It is " + (own[0] if len(own) == 1 else ", ".join(own[:-1]) + " and " + own[-1])
        return text + (", with " + " and ".join(parts) if parts else "") + "."
    if parts:
        return "There is " + ", and there is ".join(parts) + "."
    return "I don't know."

"""Vocabulary drift: the other words a captioning model uses for one colour or material.

A multimodal model does not name a colour with one fixed word: the same brown cabinet is "brown"
in one description, "walnut" or "tan" in the next, and a gray one "grey", "silver" or "charcoal".
:data:`COLOR_DRIFT` and :data:`MATERIAL_DRIFT` list, for each canonical value, the words the
realistic captioner may say instead. Every word is in the vocabulary (:mod:`.vocabulary`), but
some parse to a *neighbouring* value ("cream" is beige, "blue" for a navy object is blue): those
are the drifts that change what a parser reads. :data:`RELATED_COLORS` says which canonical values
a word may stand for, so that a paraphrase-aware model (an NLI model or an LLM) treats "cream"
against "white" as open, not as a contradiction (:func:`may_denote`).

No published measurement gives how often a VLM re-words a colour; the rate is an assumption of
the ``realistic`` preset (docs/models.md "The realistic profile").
"""

from __future__ import annotations

import re
from typing import Final

from procompnav.backends.offline.facts import NEUTRAL, Claim, Nearby, Verdict
from procompnav.backends.offline.vocabulary import Vocabulary

__all__ = [
    "COLOR_DRIFT",
    "MATERIAL_DRIFT",
    "RELATED_COLORS",
    "claim_colors",
    "may_denote",
    "said_literally",
    "soften",
    "surface_words",
]

#: canonical colour → other words a model says for it (first: same value, later: coarser or nearby)
COLOR_DRIFT: Final[dict[str, tuple[str, ...]]] = {
    "brown": ("walnut", "dark brown", "chestnut", "tan"),
    "gray": ("grey", "silver", "slate", "charcoal"),
    "white": ("off-white", "ivory", "cream"),
    "beige": ("cream", "sand", "tan"),
    "black": ("ebony", "charcoal"),
    "navy": ("dark blue", "navy blue", "blue"),
    "dark green": ("forest green", "olive", "green"),
    "green": ("forest green",),
    "teal": ("turquoise", "blue-green"),
    "light blue": ("sky blue", "pale blue", "blue"),
    "blue": ("cobalt",),
    "red": ("crimson", "maroon"),
    "purple": ("violet", "lilac"),
    "pink": ("rose",),
    "orange": ("amber",),
    "yellow": ("mustard",),
}
#: canonical material → other words for it (the default rendering says "wooden", "metal", ...)
MATERIAL_DRIFT: Final[dict[str, tuple[str, ...]]] = {
    "wood": ("oak", "timber"),
    "metal": ("metallic", "steel", "chrome"),
    "fabric": ("cloth", "upholstered"),
    "ceramic": ("porcelain",),
    "stone": ("granite",),
    "wicker": ("rattan",),
}
#: colour word → every canonical colour it may stand for (a hypernym or a boundary colour)
RELATED_COLORS: Final[dict[str, frozenset[str]]] = {
    "tan": frozenset({"beige", "brown"}),
    "cream": frozenset({"beige", "white"}),
    "ivory": frozenset({"white", "beige"}),
    "charcoal": frozenset({"gray", "black"}),
    "silver": frozenset({"gray", "white"}),
    "blue": frozenset({"blue", "navy", "light blue"}),
    "green": frozenset({"green", "dark green"}),
    "olive": frozenset({"dark green", "green"}),
    "forest green": frozenset({"dark green", "green"}),
    "turquoise": frozenset({"teal", "light blue"}),
    "maroon": frozenset({"red", "brown"}),
    "amber": frozenset({"orange", "yellow"}),
}

_WORD = re.compile(r"[a-z0-9]+(?:[-'][a-z0-9]+)*")


def surface_words(text: str, vocab: Vocabulary, kind: str) -> dict[str, set[str]]:
    """Canonical value → the words of ``kind`` (e.g. ``"color"``) that ``text`` used for it.

    Example:
        >>> from procompnav.backends.offline.vocabulary import default_vocabulary
        >>> words = surface_words("A cream cabinet next to a tan box.", default_vocabulary(), "color")
        >>> {c: sorted(w) for c, w in words.items()}
        {'beige': ['cream', 'tan']}
    """
    tokens = _WORD.findall(text.lower().replace("colour", "color"))
    out: dict[str, set[str]] = {}
    i = 0
    while i < len(tokens):
        hit = vocab.lookup(tokens, i)
        if hit is None:
            i += 1
            continue
        n, k, canon = hit
        if k == kind:
            out.setdefault(canon, set()).add(" ".join(tokens[i : i + n]))
        i += n
    return out


def may_denote(word: str, value: str, vocab: Vocabulary) -> bool:
    """Whether colour ``word`` may stand for canonical ``value`` ("cream" → white: yes).

    A word that parses to ``value`` does; so does a word whose :data:`RELATED_COLORS` entry
    holds ``value``.
    """
    w = " ".join(word.lower().split())
    return vocab.canonical("color", w) == value or value in RELATED_COLORS.get(w, frozenset())


def claim_colors(claim: Claim) -> list[str]:
    """The colour values a claim names (own colour, or the colour of a nearby object)."""
    if claim.slot == "color":
        return [str(claim.value)]
    if claim.slot == "nearby" and isinstance(claim.value, Nearby) and claim.value.color:
        return [claim.value.color]
    return []


def soften(verdict: Verdict, claim: Claim, premise: str, vocab: Vocabulary) -> Verdict:
    """A paraphrase-aware verdict: a colour word that may stand for the claimed colour keeps it open.

    A contradiction (or, for a negated claim, an entailment) that rests on such a word ("cream"
    against "white") becomes neutral; anything else is kept.
    """
    if verdict == NEUTRAL:
        return verdict
    colors = claim_colors(claim)
    if not colors:
        return verdict
    said = {w for words in surface_words(premise, vocab, "color").values() for w in words}
    for c in colors:
        if any(vocab.canonical("color", w) != c and may_denote(w, c, vocab) for w in said):
            if not any(vocab.canonical("color", w) == c for w in said):
                return NEUTRAL
    return verdict


def said_literally(claim: Claim, premise: str, vocab: Vocabulary) -> bool:
    """Whether ``premise`` names the claim's colour and material with the canonical words.

    "A wooden gray cabinet" says gray and wood literally ("grey" counts as gray); "a silver
    cabinet" says gray by a paraphrase, so a model's confidence is that of a paraphrased pair.
    """
    colors = surface_words(premise, vocab, "color")
    for c in claim_colors(claim):
        words = {w.replace("grey", "gray") for w in colors.get(c, set())}
        if words and c not in words:
            return False
    if claim.slot == "material":
        m = str(claim.value)
        words = surface_words(premise, vocab, "material").get(m, set())
        if words and not words & {m, vocab.material_adjective(m)}:
            return False
    return True

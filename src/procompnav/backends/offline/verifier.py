"""The embedded world's stand-in for the TextNav text-goal verifier (paper App. D, App. J prompt).

:class:`OfflineTextGoalVerifier` parses the text goal and the candidate description into facts
and accepts when they plausibly refer to the same object. As the paper's prompt notes that
"surrounding context may differ", only the object's own attributes can veto: the candidate is
rejected on any contradicted own attribute (colour, shape, material, size, room); otherwise it is
accepted iff (entailed − contradicted) / (goal facts) > ``min_overlap``.

It can err like a served verifier at configured rates (``models.noise.verifier_false_accept_rate``
and ``verifier_false_reject_rate``, both 0 by default): a "no" said as "yes" and a "yes" said as
"no", drawn once per (goal, description, category), so the same pair always gets the same verdict.
"""

from __future__ import annotations

from procompnav.backends.offline.language import CONTRADICTED, ENTAILED, claims_of, judge, parse_description
from procompnav.backends.offline.seeding import stable_rng
from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary

__all__ = ["OfflineTextGoalVerifier"]


class OfflineTextGoalVerifier:
    """Accept/reject a candidate description against a text goal by fact overlap.

    Args:
        min_overlap: the net share of goal facts the description must state (strictly more).
        vocab: the word lists.
        seed: seed of the errors.
        false_accept_rate: probability of "yes" where the overlap rule says "no".
        false_reject_rate: probability of "no" where the overlap rule says "yes".
    """

    def __init__(
        self,
        min_overlap: float = 0.5,
        vocab: Vocabulary | None = None,
        seed: int = 0,
        false_accept_rate: float = 0.0,
        false_reject_rate: float = 0.0,
    ) -> None:
        self.min_overlap = float(min_overlap)
        self.vocab = vocab or default_vocabulary()
        self.seed = int(seed)
        self.false_accept_rate = float(false_accept_rate)
        self.false_reject_rate = float(false_reject_rate)

    def overlap(self, goal: str, description: str, category: str) -> tuple[float, bool]:
        """(net overlap in [-1, 1], whether an own attribute is contradicted)."""
        claims = claims_of(parse_description(goal, category, self.vocab))
        if not claims:
            return 0.0, False
        desc = parse_description(description, category, self.vocab)
        verdicts = [judge(c, desc) for c in claims]
        veto = any(v == CONTRADICTED and c.slot != "nearby" for c, v in zip(claims, verdicts, strict=True))
        net = (verdicts.count(ENTAILED) - verdicts.count(CONTRADICTED)) / len(claims)
        return net, veto

    def verify(self, goal: str, description: str, category: str) -> bool:
        """Return ``True`` if ``description`` refers to the same instance as the text ``goal``."""
        net, veto = self.overlap(goal, description, category)
        accept = not veto and net > self.min_overlap
        rate = self.false_reject_rate if accept else self.false_accept_rate
        if rate and stable_rng(self.seed, "verify", goal, description, category).random() < rate:
            return not accept
        return accept

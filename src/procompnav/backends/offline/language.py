"""The shared fact language of the offline models: object facts, their wording, parsing and judging.

The scene-graph captioner writes :class:`ObjectFacts` as text (:func:`render_description`); the
attribute proposer, entailment model, matching reasoner and verifier only ever see text and read it
back with :func:`parse_description` / :func:`parse_claims`, then decide with :func:`judge`.

Relations are always stated from the described object's side: ``Nearby("on_top_of", "box")`` means
"a box is on top of the object" (scene graph: ``Relation("on_top_of", box, object)``). Text read
from the other side ("It is on top of a table.") is turned round: the table is under the object.

Judging (the rules the entailment model documents):

* an own slot (colour, shape, material, size, room) with the claimed value → entailed; with
  another value → contradicted; not stated → neutral (open world) or contradicted (closed world,
  the oracle's full ground truth);
* a nearby object matching category and every stated detail (relation, colour, shape) →
  entailed; explicitly absent ("nothing on top") → contradicted; the same category in that relation
  stated with another colour or shape, or other objects stated on top but not the claimed one
  (the top of furniture is in full view) → contradicted; otherwise neutral (open world) or
  contradicted (closed world);
* a negated claim swaps entailed and contradicted; a conjunction is entailed when every part is,
  contradicted when any part is.
"""

from procompnav.backends.offline.facts import (
    CONTRADICTED,
    ENTAILED,
    NEUTRAL,
    Claim,
    Nearby,
    ObjectFacts,
    Verdict,
    claims_of,
    judge,
    judge_all,
)
from procompnav.backends.offline.parsing import parse_claims, parse_description
from procompnav.backends.offline.rendering import render_claim, render_description, render_nearby

__all__ = [
    "CONTRADICTED",
    "ENTAILED",
    "NEUTRAL",
    "Claim",
    "Nearby",
    "ObjectFacts",
    "Verdict",
    "claims_of",
    "judge",
    "judge_all",
    "parse_claims",
    "parse_description",
    "render_claim",
    "render_description",
    "render_nearby",
]

"""The embedded world's offline stand-ins for the paper's models (the default; not the paper's models).

The ground-truth detector and the scene-graph captioner read ProcHouse's ground truth (only what
the views show); the proposer, entailment model, matching reasoner and verifier read only texts,
through the shared fact language of :mod:`procompnav.backends.offline.language`. The oracle
user's knowledge of the target (``OracleKnowledge``) lives with the users, in
:mod:`procompnav.users.knowledge`.
"""

from procompnav.backends.offline.captioner import SceneGraphCaptioner
from procompnav.backends.offline.detector import GroundTruthDetector
from procompnav.backends.offline.embedders import (
    ColorLayoutImageEmbedder,
    HashingTextEmbedder,
    WordLlamaEmbedder,
)
from procompnav.backends.offline.entailment import FactEntailmentModel
from procompnav.backends.offline.language import (
    Claim,
    Nearby,
    ObjectFacts,
    judge,
    judge_all,
    parse_claims,
    parse_description,
    render_claim,
    render_description,
)
from procompnav.backends.offline.proposer import OfflineAttributeProposer
from procompnav.backends.offline.reasoner import OfflineMatchingReasoner
from procompnav.backends.offline.verifier import OfflineTextGoalVerifier
from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary

__all__ = [
    "Claim",
    "ColorLayoutImageEmbedder",
    "FactEntailmentModel",
    "GroundTruthDetector",
    "HashingTextEmbedder",
    "Nearby",
    "ObjectFacts",
    "OfflineAttributeProposer",
    "OfflineMatchingReasoner",
    "OfflineTextGoalVerifier",
    "SceneGraphCaptioner",
    "Vocabulary",
    "WordLlamaEmbedder",
    "default_vocabulary",
    "judge",
    "judge_all",
    "parse_claims",
    "parse_description",
    "render_claim",
    "render_description",
]

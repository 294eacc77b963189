"""The method's pure logic (RCJ and its strategies, matching, metrics): stdlib + numpy, no I/O."""

from __future__ import annotations

from procompnav.core.attributes import clean_attributes, contrast, discriminative_attribute, rank_attributes
from procompnav.core.belief import expected_information_gain, has_probability
from procompnav.core.config import RCJConfig
from procompnav.core.entailment import (
    HYPOTHESIS_TEMPLATE,
    PAPER_HYPOTHESIS_TEMPLATE,
    entailment_score,
    hypothesis,
    logit_matrix,
    score_matrix,
)
from procompnav.core.matching import (
    AIUTA_MAX_QUESTIONS_PER_OBJECT,
    AIUTA_NO_FACTS_SCORE,
    AIUTA_SKIP_BELOW,
    AIUTA_STOP_AT,
    aiuta_decision,
    best_scored,
    consistency_scores,
    fact_consistency,
    most_consistent,
    tied_best,
)
from procompnav.core.metrics import (
    EpisodeResult,
    distractor_success,
    distractor_success_rate,
    mean_nq,
    mean_rl,
    mean_spl,
    spl,
    success,
    success_rate,
)
from procompnav.core.protocols import AttributeProposer, EntailmentModel, TextGoalVerifier, User
from procompnav.core.pruning import PruneOutcome, pre_prune, prune
from procompnav.core.rcj import (
    HUMAN_QUESTION_TEMPLATE,
    QUESTION_TEMPLATE,
    RCJResult,
    RCJStatus,
    RecursiveComparativeJudgment,
    candidate_similarity,
    make_question,
)
from procompnav.core.rcj_belief import BeliefStrategy
from procompnav.core.rcj_driver import RCJStrategy, drive
from procompnav.core.rcj_paper import PaperStrategy
from procompnav.core.refinement import RefinementResult, refine, refine_split
from procompnav.core.similarity import (
    core_set,
    kmeans_core_set,
    kmeans_two,
    l2_normalise,
    mean_pairwise_similarity,
    peeling_sequence,
    similarity_matrix,
)
from procompnav.core.textnav import TextNavRCJ, TextNavStrategy
from procompnav.core.types import (
    Answer,
    BeliefTrace,
    Candidate,
    Fact,
    Question,
    Round,
    answer_problem,
    checked_answer,
)

__all__ = [
    "AIUTA_MAX_QUESTIONS_PER_OBJECT",
    "AIUTA_NO_FACTS_SCORE",
    "AIUTA_SKIP_BELOW",
    "AIUTA_STOP_AT",
    "HUMAN_QUESTION_TEMPLATE",
    "HYPOTHESIS_TEMPLATE",
    "PAPER_HYPOTHESIS_TEMPLATE",
    "QUESTION_TEMPLATE",
    "Answer",
    "AttributeProposer",
    "BeliefStrategy",
    "BeliefTrace",
    "Candidate",
    "EntailmentModel",
    "EpisodeResult",
    "Fact",
    "PaperStrategy",
    "PruneOutcome",
    "Question",
    "RCJConfig",
    "RCJResult",
    "RCJStatus",
    "RCJStrategy",
    "RecursiveComparativeJudgment",
    "RefinementResult",
    "Round",
    "TextGoalVerifier",
    "TextNavRCJ",
    "TextNavStrategy",
    "User",
    "answer_problem",
    "checked_answer",
    "aiuta_decision",
    "best_scored",
    "candidate_similarity",
    "clean_attributes",
    "consistency_scores",
    "contrast",
    "core_set",
    "discriminative_attribute",
    "distractor_success",
    "drive",
    "distractor_success_rate",
    "entailment_score",
    "expected_information_gain",
    "fact_consistency",
    "has_probability",
    "hypothesis",
    "kmeans_core_set",
    "kmeans_two",
    "l2_normalise",
    "logit_matrix",
    "make_question",
    "mean_nq",
    "mean_pairwise_similarity",
    "mean_rl",
    "mean_spl",
    "most_consistent",
    "peeling_sequence",
    "pre_prune",
    "prune",
    "rank_attributes",
    "refine",
    "refine_split",
    "score_matrix",
    "similarity_matrix",
    "spl",
    "success",
    "success_rate",
    "tied_best",
]

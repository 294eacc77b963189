"""A Bayesian belief over the candidate pool and the information a yes/no question yields.

Beyond the paper (its RCJ prunes for good, Sec. 4.3.4): the belief is a joint distribution over
the hypotheses "candidate i is the target" (i = 0 … n−1) plus "the target is not in the pool yet"
(the last row) and, optionally, over a grid of user error rates ε (the columns). Everything here is
pure numpy; the policy that uses it is :mod:`procompnav.core.rcj_belief`.

Answer model: the target has attribute a with probability h(i, a) (from the NLI distribution, see
:func:`has_probability`); the user reports the truth with probability 1 − ε, so
P(yes | i, ε) = ε + (1 − 2ε) h(i, a) (:func:`yes_likelihood`). With compound answers, ε is the
error of one visual judgement and a question that needs k of them is answered wrongly with
probability 1 − (1 − ε)^k (:func:`compound_epsilons`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from procompnav.core.entailment import CONTRADICTION, ENTAILMENT, NEUTRAL, entailment_score

__all__ = [
    "MAX_QUESTION_EPSILON",
    "check_weights",
    "compound_epsilons",
    "entropy_bits",
    "expected_error_reduction",
    "expected_information_gain",
    "has_probability",
    "marginal",
    "neutral_from_omission",
    "nli_probabilities",
    "prior",
    "update",
    "yes_likelihood",
]


def nli_probabilities(logits: np.ndarray) -> np.ndarray:
    """Softmax of NLI logits (..., 3) in (E, N, C) order, computed stably.

    Example:
        >>> nli_probabilities(np.array([0.0, 0.0, 0.0])).round(3).tolist()
        [0.333, 0.333, 0.333]
    """
    x = np.asarray(logits, dtype=np.float64)
    if x.shape[-1:] != (3,):
        raise ValueError(f"NLI logits must have a last axis of 3 (E, N, C), got shape {x.shape}")
    z = np.exp(x - x.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def has_probability(logits: np.ndarray, mode: str = "nli3", neutral_yes: float = 0.5) -> np.ndarray:
    """P(the instance has the attribute | its description), from NLI logits (..., 3).

    ``"nli3"``: p(E) + ``neutral_yes`` · p(N): entailment means yes, contradiction no, neutral
    (the description is silent) the base rate ``neutral_yes``. ``"score"``: the paper's
    s = σ(ℓE − max(ℓN, ℓC)) (App. C), which reads "silent" as "no".

    Example:
        >>> float(has_probability(np.array([0.0, 9.0, 0.0])).round(2))  # silent: unknown
        0.5
        >>> float(has_probability(np.array([0.0, 9.0, 0.0]), "score").round(2))  # silent: no
        0.0
    """
    if mode == "score":
        return entailment_score(logits)
    if mode != "nli3":
        raise ValueError(f"likelihood mode {mode!r}; choose 'nli3' or 'score'")
    p = nli_probabilities(logits)
    out: np.ndarray = p[..., ENTAILMENT] + neutral_yes * p[..., NEUTRAL] + 0.0 * p[..., CONTRADICTION]
    return np.clip(out, 0.0, 1.0)


def neutral_from_omission(p_entail: np.ndarray, omit_rate: float) -> float:
    """P(the instance has a | its description is silent on a), by Bayes from the omission rate.

    A description leaves out a fact the instance has with probability w (``omit_rate``) and never
    states one it lacks, so P(silent | has) = w and P(silent | lacks) = 1. The share p of the
    category's instances with a is estimated from the pool: the stated share, smoothed and corrected
    for omissions, p = (Σ_i P_i(E) + 0.5) / ((n + 1)(1 − w)), clipped to [0.01, 0.99]. Then
    P(has | silent) = w p / (w p + 1 − p).

    Args:
        p_entail: P(entailment) of a on each candidate's description, shape (n,).
        omit_rate: w in [0, 1).

    Example:
        >>> round(neutral_from_omission(np.array([0.9, 0.05, 0.05, 0.05]), 0.33), 3)
        0.221
        >>> neutral_from_omission(np.array([0.9, 0.05]), 0.0)  # a complete caption: silent = no
        0.0
    """
    pe = np.asarray(p_entail, dtype=np.float64).ravel()
    w = float(omit_rate)
    share = (float(pe.sum()) + 0.5) / ((pe.size + 1) * (1.0 - w))
    p = min(0.99, max(0.01, share))
    return w * p / (w * p + 1.0 - p)


#: the error rate of one question is kept below a coin flip: at 0.5 an answer says nothing, and
#: above it "yes" would be read as evidence for "no"
MAX_QUESTION_EPSILON = 0.49


def compound_epsilons(epsilons: np.ndarray, judgements: int) -> np.ndarray:
    """The error rate of a question that needs ``judgements`` independent visual judgements.

    The answer is wrong when any one of them is (errors taken as independent, each at ε; two
    errors that cancel are ignored): 1 − (1 − ε)^k, capped at :data:`MAX_QUESTION_EPSILON`.

    Example:
        >>> compound_epsilons(np.array([0.1]), 3).round(3).tolist()
        [0.271]
    """
    e = np.asarray(epsilons, dtype=np.float64)
    k = max(1, int(judgements))
    return np.minimum(e if k == 1 else 1.0 - (1.0 - e) ** k, MAX_QUESTION_EPSILON)


def yes_likelihood(has: np.ndarray, epsilons: np.ndarray) -> np.ndarray:
    """P(yes | hypothesis, ε) = ε + (1 − 2ε) · P(has), shape (H, K) from has (H,) and ε (K,)."""
    h = np.asarray(has, dtype=np.float64)[:, None]
    e = np.asarray(epsilons, dtype=np.float64)[None, :]
    return e + (1.0 - 2.0 * e) * h


def prior(n: int, prior_out: float, k: int = 1, weights: np.ndarray | None = None) -> np.ndarray:
    """The joint prior (n + 1, k): uniform over candidates and ε, ``prior_out`` on "not in the pool".

    With ``weights`` (n,), candidate i's share is multiplied by weights[i] (the likelihood ratio of
    evidence about it, e.g. :func:`check_weights`) and the whole is normalised, so "not in the
    pool" gains what the weights take from the candidates. With n = 0 the whole mass is on "not in
    the pool".
    """
    b = np.zeros((n + 1, k))
    if n == 0:
        b[0, :] = 1.0 / k
        return b
    b[:n, :] = (1.0 - prior_out) / (n * k)
    b[n, :] = prior_out / k
    if weights is not None:
        w = np.asarray(weights, dtype=np.float64).ravel()
        if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
            raise ValueError(f"prior weights must be {n} finite non-negative numbers, got {w}")
        b[:n, :] *= w[:, None]
        total = float(b.sum())
        if not total > 0.0:
            raise ValueError("prior weights of 0 everywhere and prior_out = 0 leave no hypothesis")
        b /= total
    return b


def check_weights(answers: Sequence[bool | None], false_reject: float, false_accept: float) -> np.ndarray:
    """Likelihood ratios of category-check answers for "this candidate is the target", shape (n,).

    A candidate is a real instance of the category or a false detection (a look-alike). The check
    says "no" to a real instance with probability r (``false_reject``) and "yes" to a false one
    with probability f (``false_accept``). Under "candidate i is the target", i is real; under every
    other hypothesis it is real with the pool's share π of real candidates. So answer a_i weighs
    the hypothesis by P(a_i | real) / (π P(a_i | real) + (1 − π) P(a_i | false)). π comes from the
    share y of "yes" among the checked candidates (Laplace-smoothed, (yes + 1) / (checked + 2)):
    y = π (1 − r) + (1 − π) f, so π = (y − f) / (1 − r − f), clipped to [0.05, 0.95]. A "no" weighs
    more in a pool the check likes (20 yes and 1 no: 0.77) than among many "no"s (1 yes and 4 no:
    0.15); the smoothing pulls π toward a half, so in a small pool even one "no" weighs little
    (4 yes and 1 no: 0.35). ``None`` (not checked, or the check failed) is
    no evidence: weight 1.

    Example:
        >>> check_weights([True, True, True, False], 0.1, 0.3).round(2).tolist()
        [1.35, 1.35, 1.35, 0.3]
        >>> check_weights([True, False, False, None], 0.1, 0.3).round(2).tolist()
        [2.25, 0.17, 0.17, 1.0]
    """
    r, f = float(false_reject), float(false_accept)
    if not (0.0 <= r < 1.0 and 0.0 <= f < 1.0 and r + f < 1.0):
        raise ValueError(f"check error rates must lie in [0, 1) with r + f < 1, got r={r}, f={f}")
    checked = [a for a in answers if a is not None]
    y = (sum(1 for a in checked if a) + 1.0) / (len(checked) + 2.0)
    pi = min(0.95, max(0.05, (y - f) / (1.0 - r - f)))
    p_yes_real, p_yes_false = 1.0 - r, f
    yes = p_yes_real / (pi * p_yes_real + (1.0 - pi) * p_yes_false)
    no = r / (pi * r + (1.0 - pi) * (1.0 - p_yes_false))
    return np.array([1.0 if a is None else (yes if a else no) for a in answers], dtype=np.float64)


def marginal(belief: np.ndarray) -> np.ndarray:
    """P(hypothesis): the joint (H, K) summed over ε."""
    m: np.ndarray = np.asarray(belief, dtype=np.float64).sum(axis=1)
    return m


def update(belief: np.ndarray, p_yes: np.ndarray, answer: bool) -> np.ndarray:
    """Bayes: the joint posterior after ``answer``, given P(yes | hypothesis, ε) ``p_yes`` (H, K).

    Raises:
        ValueError: the answer has probability zero under the belief (no hypothesis explains it).
    """
    lik = p_yes if answer else 1.0 - p_yes
    post = belief * lik
    total = float(post.sum())
    if not total > 0.0:
        raise ValueError("the answer has probability 0 under the belief; give some mass to 'not in the pool'")
    out: np.ndarray = post / total
    return out


def entropy_bits(p: np.ndarray) -> float:
    """Shannon entropy of a distribution, in bits (0 log 0 = 0)."""
    q = np.asarray(p, dtype=np.float64).ravel()
    q = q[q > 0]
    return float(-(q * np.log2(q)).sum())


def expected_error_reduction(
    belief: np.ndarray, p_yes: np.ndarray, groups: np.ndarray | None = None
) -> float:
    """How much one answer is expected to lower the probability of a wrong choice.

    The choice is the most probable decision class (a candidate, or a group of candidates that no
    question tells apart, or "not in the pool"); choosing now is wrong with probability
    1 − max_g P(g), after the answer y with 1 − max_g P(g | y). The reduction is
    E_y[max_g P(g | y)] − max_g P(g) = Σ_y max_g P(g, y) − max_g P(g) ≥ 0 (a maximum of sums is at
    most the sum of maxima).

    Args:
        belief: the joint (H, K).
        p_yes: P(yes | hypothesis, ε), shape (H, K).
        groups: decision class of each hypothesis, ints of shape (H,); ``None``: one class each.

    Returns:
        The reduction in [0, 1].

    Example:
        >>> b = prior(2, 0.0)
        >>> expected_error_reduction(b, np.array([[1.0], [0.0], [0.5]]))  # settles a coin flip
        0.5
    """
    b = np.asarray(belief, dtype=np.float64)
    joint_yes = (b * p_yes).sum(axis=1)
    joint_no = b.sum(axis=1) - joint_yes
    g = np.arange(b.shape[0]) if groups is None else np.asarray(groups)
    k = int(g.max()) + 1
    now = np.bincount(g, weights=b.sum(axis=1), minlength=k).max()
    after = (
        np.bincount(g, weights=joint_yes, minlength=k).max()
        + np.bincount(g, weights=joint_no, minlength=k).max()
    )
    return float(min(1.0, max(0.0, after - now)))


def _plogq(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The terms p · log2(p / q), elementwise, with 0 · log 0 = 0."""
    safe = (p > 0) & (q > 0)
    out = np.zeros_like(p)
    out[safe] = p[safe] * np.log2(p[safe] / q[safe])
    return out


def expected_information_gain(belief: np.ndarray, p_yes: np.ndarray) -> float:
    """Expected entropy reduction of P(hypothesis) by the answer: the mutual information I(H; Y).

    Computed as Σ_h P(h) KL(P(Y | h) ‖ P(Y)), a sum of non-negative terms, so it is never
    negative; it equals H(P(h)) − E_y H(P(h | y)).

    Args:
        belief: the joint (H, K).
        p_yes: P(yes | hypothesis, ε), shape (H, K).

    Returns:
        The gain in bits, in [0, 1] (a yes/no answer carries at most one bit).

    Example:
        >>> b = prior(2, 0.0)  # two candidates, 0.5 each
        >>> expected_information_gain(b, np.array([[1.0], [0.0], [0.5]]))  # splits them exactly
        1.0
    """
    b = np.asarray(belief, dtype=np.float64)
    m = b.sum(axis=1)
    live = m > 0
    y1 = np.zeros_like(m)
    y1[live] = (b[live] * p_yes[live]).sum(axis=1) / m[live]
    y1 = np.clip(y1, 0.0, 1.0)
    y0 = 1.0 - y1
    py1 = float(np.clip((m * y1).sum(), 0.0, 1.0))
    py0 = 1.0 - py1
    terms = _plogq(y1, np.full_like(y1, py1)) + _plogq(y0, np.full_like(y0, py0))
    # each term is a KL divergence (>= 0); the clip removes only rounding below zero
    return float(min(1.0, max(0.0, float((m * terms).sum()))))

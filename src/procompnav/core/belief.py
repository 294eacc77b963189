"""A Bayesian belief over the candidate pool and the information a yes/no question yields.

Beyond the paper (its RCJ prunes for good, Sec. 4.3.4): the belief is a joint distribution over
the hypotheses "candidate i is the target" (i = 0 … n−1) plus "the target is not in the pool yet"
(the last row) and, optionally, over a grid of user error rates ε (the columns). Everything here is
pure numpy; the policy that uses it is :mod:`procompnav.core.rcj_belief`.

Answer model: the target has attribute a with probability h(i, a) (from the NLI distribution, see
:func:`has_probability`); the user reports the truth with probability 1 − ε, so
P(yes | i, ε) = ε + (1 − 2ε) h(i, a) (:func:`yes_likelihood`).
"""

from __future__ import annotations

import numpy as np

from procompnav.core.entailment import CONTRADICTION, ENTAILMENT, NEUTRAL, entailment_score

__all__ = [
    "entropy_bits",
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


def yes_likelihood(has: np.ndarray, epsilons: np.ndarray) -> np.ndarray:
    """P(yes | hypothesis, ε) = ε + (1 − 2ε) · P(has), shape (H, K) from has (H,) and ε (K,)."""
    h = np.asarray(has, dtype=np.float64)[:, None]
    e = np.asarray(epsilons, dtype=np.float64)[None, :]
    return e + (1.0 - 2.0 * e) * h


def prior(n: int, prior_out: float, k: int = 1) -> np.ndarray:
    """The joint prior (n + 1, k): uniform over candidates and ε, ``prior_out`` on "not in the pool".

    With n = 0 the whole mass is on "not in the pool".
    """
    b = np.zeros((n + 1, k))
    if n == 0:
        b[0, :] = 1.0 / k
        return b
    b[:n, :] = (1.0 - prior_out) / (n * k)
    b[n, :] = prior_out / k
    return b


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

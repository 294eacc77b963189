import numpy as np
import pytest

from procompnav.core.pruning import pre_prune, prune
from procompnav.core.types import Fact


def test_prune_yes_keeps_core_no_keeps_remainder():
    assert prune([3, 1], [2], True).pool == (1, 3)
    out = prune([3, 1], [2], False)
    assert out.pool == (2,) and out.progress and not out.target_not_in_pool


def test_prune_no_with_empty_remainder_signals_resume_pool_construction():
    out = prune([1, 2, 3], [], False)
    assert out.pool == () and out.target_not_in_pool


def test_prune_yes_with_empty_remainder_makes_no_progress():
    out = prune([1, 2, 3], [], True)
    assert out.pool == (1, 2, 3) and not out.progress and not out.target_not_in_pool


def test_pre_prune_yes_and_no_facts():
    s = np.array(
        [
            [0.95, 0.90, 0.10, 0.99],  # (a, Yes): keep s >= 0.9 -> 0, 1, 3
            [0.20, 0.95, 0.30, 0.89],  # (b, No): keep s < 0.9 -> 0, 2, 3
        ]
    )
    facts = [Fact("a", True), Fact("b", False)]
    assert pre_prune(s, facts, 0.9) == [0, 3]
    assert pre_prune(s[:1], facts[:1], 0.9) == [0, 1, 3]
    assert pre_prune(np.zeros((0, 4)), [], 0.9) == [0, 1, 2, 3]
    assert pre_prune(s, facts, 0.999) == []


def test_pre_prune_shape_check():
    with pytest.raises(ValueError):
        pre_prune(np.zeros((2, 3)), [Fact("a", True)], 0.9)

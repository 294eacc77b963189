import numpy as np
import pytest

from procompnav.core.refinement import (
    OUTCOME_APPLIED,
    OUTCOME_DEGENERATE_KEPT,
    OUTCOME_DISABLED,
    OUTCOME_LAST_DEGENERATE,
    OUTCOME_NEXT_ATTRIBUTE,
    refine,
    refine_split,
)


def test_refine_one_way_moves_only_remainder_members_at_or_above_tau():
    s = np.array([0.1, 0.95, 0.9, 0.89, 0.2])
    assert refine([0, 1], [2, 3, 4], s, 0.9) == ([0, 1, 2], [3, 4])


def test_refine_two_way_also_demotes_core_members():
    s = np.array([0.1, 0.95, 0.9, 0.89, 0.2])
    assert refine([0, 1], [2, 3, 4], s, 0.9, two_way=True) == ([1, 2], [0, 3, 4])


# pool of 4: core {0, 1}, remainder {2, 3}
S = np.array(
    [
        [0.99, 0.99, 0.95, 0.95],  # contrast 0.04, absorbs the remainder
        [0.99, 0.99, 0.95, 0.10],  # contrast 0.465, splits
        [0.99, 0.99, 0.10, 0.10],  # contrast 0.89 (argmax), splits cleanly
    ]
)


def test_refine_split_applied_uses_argmax():
    res = refine_split(S, [0, 1], [2, 3], 0.9)
    assert (res.attribute, res.core, res.remainder, res.outcome) == (2, (0, 1), (2, 3), OUTCOME_APPLIED)
    assert not res.degenerate


def test_refine_split_disabled_keeps_similarity_split():
    res = refine_split(S[[1]], [0, 1], [2, 3], 0.9, enabled=False)
    assert (res.core, res.remainder, res.outcome) == ((0, 1), (2, 3), OUTCOME_DISABLED)


ALL_DEGENERATE = np.array(
    [
        [0.99, 0.99, 0.95, 0.95],  # contrast 0.04 (argmax)
        [0.99, 0.90, 0.99, 0.99],  # contrast -0.045
    ]
)


def test_paper_mode_keeps_degenerate_argmax():
    res = refine_split(ALL_DEGENERATE, [0, 1], [2, 3], 0.9, mode="paper")
    assert (res.attribute, res.core, res.remainder) == (0, (0, 1, 2, 3), ())
    assert res.outcome == OUTCOME_DEGENERATE_KEPT and res.degenerate


def test_reference_mode_takes_highest_ranked_of_several_splitting_attributes():
    s = np.array(
        [
            [0.99, 0.99, 0.92, 0.93],  # contrast 0.065 (argmax), absorbs the whole remainder
            [0.60, 0.60, 0.95, 0.50],  # contrast -0.125 (third), splits by absorbing 2
            [0.60, 0.60, 0.30, 0.95],  # contrast -0.025 (second), splits by absorbing 3
        ]
    )
    assert rank_order(s) == [0, 2, 1]
    res = refine_split(s, [0, 1], [2, 3], 0.9, mode="reference")
    assert (res.attribute, res.core, res.remainder, res.outcome) == (
        2,
        (0, 1, 3),
        (2,),
        OUTCOME_NEXT_ATTRIBUTE,
    )


def rank_order(s):
    from procompnav.core.attributes import rank_attributes

    return rank_attributes(s, [0, 1], [2, 3])


def test_reference_mode_picks_first_non_degenerate_lower_ranked():
    s = np.array(
        [
            [0.99, 0.99, 0.92, 0.93],  # contrast 0.065 (argmax), absorbs all
            [0.60, 0.60, 0.95, 0.50],  # contrast -0.125: absorbs only 2 -> splits
        ]
    )
    res = refine_split(s, [0, 1], [2, 3], 0.9, mode="reference")
    assert res.argmax_attribute == 0
    assert (res.attribute, res.core, res.remainder, res.outcome) == (
        1,
        (0, 1, 2),
        (3,),
        OUTCOME_NEXT_ATTRIBUTE,
    )
    paper = refine_split(s, [0, 1], [2, 3], 0.9, mode="paper")
    assert (paper.attribute, paper.remainder, paper.outcome) == (0, (), OUTCOME_DEGENERATE_KEPT)


def test_reference_mode_all_degenerate_keeps_last():
    res = refine_split(ALL_DEGENERATE, [0, 1], [2, 3], 0.9, mode="reference")
    assert (res.attribute, res.remainder, res.outcome) == (1, (), OUTCOME_LAST_DEGENERATE)
    single = refine_split(ALL_DEGENERATE[:1], [0, 1], [2, 3], 0.9, mode="reference")
    assert single.outcome == OUTCOME_DEGENERATE_KEPT


def test_refine_split_errors():
    with pytest.raises(ValueError):
        refine_split(S, [0, 1], [2, 3], 0.9, mode="other")
    with pytest.raises(ValueError):
        refine_split(np.zeros((0, 4)), [0, 1], [2, 3], 0.9)

import numpy as np
import pytest

from procompnav.core.attributes import clean_attributes, contrast, discriminative_attribute, rank_attributes

# binary fractions so that the tie between rows 0 and 2 is exact
S = np.array(
    [
        [0.75, 0.75, 0.25, 0.25],  # contrast 0.5
        [0.5, 0.5, 0.5, 0.5],  # 0
        [1.0, 0.5, 0.25, 0.25],  # 0.5 (tie with row 0)
    ]
)


def test_contrast_values():
    assert np.allclose(contrast(S, [0, 1], [2, 3]), [0.5, 0.0, 0.5])


def test_contrast_empty_remainder_counts_as_zero_and_empty_core_raises():
    assert np.allclose(contrast(S, [0, 1, 2, 3], []), S.mean(axis=1))
    with pytest.raises(ValueError, match="empty"):
        contrast(S, [], [0])
    with pytest.raises(ValueError):
        contrast(np.zeros(3), [0], [1])


def test_discriminative_attribute_tie_goes_to_first_proposed():
    assert discriminative_attribute(S, [0, 1], [2, 3]) == 0
    assert discriminative_attribute(S[[2, 0, 1]], [0, 1], [2, 3]) == 0  # now row 0 is the old row 2
    with pytest.raises(ValueError):
        discriminative_attribute(np.zeros((0, 4)), [0], [1])


def test_rank_attributes_is_stable():
    assert rank_attributes(S, [0, 1], [2, 3]) == [0, 2, 1]


def test_clean_attributes():
    raw = ["  red box nearby ", "Red box nearby", "", "   ", "tv on top", "wooden", "lamp"]
    assert clean_attributes(raw) == ["red box nearby", "tv on top", "wooden", "lamp"]
    assert clean_attributes(raw, exclude=["TV ON TOP"]) == ["red box nearby", "wooden", "lamp"]
    assert clean_attributes(raw, max_attributes=2) == ["red box nearby", "tv on top"]
    assert clean_attributes([]) == []

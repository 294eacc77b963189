"""The bootstrap entry points' argument errors: one checker, each function's own message."""

from __future__ import annotations

import re

import pytest

from procompnav.core.stats import (
    bootstrap_mean,
    cluster_bootstrap_mean,
    cluster_bootstrap_ratio,
    cluster_paired_diff,
    cluster_paired_ratio,
    paired_bootstrap_diff,
)

LENGTHS = "paired samples differ in length: 2 and 1"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: paired_bootstrap_diff([1.0, 0.0], [1.0]), LENGTHS),
        (lambda: cluster_paired_diff([1.0, 0.0], [1.0], ["a", "b"]), LENGTHS),
        (lambda: cluster_paired_ratio([1.0, 0.0], [1.0], ["a", "b"]), LENGTHS),
        (
            lambda: cluster_bootstrap_ratio([1.0, 0.0], [1.0], ["a", "b"]),
            "numerators and denominators differ in length: 2 and 1",
        ),
        (lambda: cluster_bootstrap_mean([1.0, 0.0], ["a"]), "2 values but 1 cluster labels"),
        # a bad count and bad lengths: the ratio checks the count first, the paired ones the lengths
        (lambda: cluster_bootstrap_ratio([1.0], [1.0, 2.0], ["a"], resamples=0), "resamples=0 must be >= 1"),
        (
            lambda: cluster_paired_diff([1.0], [1.0, 2.0], ["a"], resamples=0),
            "paired samples differ in length: 1 and 2",
        ),
        (
            lambda: cluster_paired_ratio([1.0, 2.0], [1.0, 2.0], ["a", "b"], level=1.0),
            "level=1.0 must be in (0, 1)",
        ),
        (lambda: paired_bootstrap_diff([1.0], [float("nan")]), "values must be finite"),
        (lambda: cluster_paired_diff([1.0], [float("inf")], ["a"]), "values must be finite"),
        (lambda: bootstrap_mean([1.0], resamples=0), "resamples=0 must be >= 1"),
    ],
)
def test_each_entry_point_refuses_bad_arguments_with_its_message(call, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        call()

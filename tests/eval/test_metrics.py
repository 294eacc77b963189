"""The running (incremental) metrics equal the batch aggregation of the same records."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from procompnav.eval.metrics import RunningMetrics, aggregate, user_failed


def _same(a: dict, b: dict) -> bool:
    """Equal dicts, NaN equal to NaN (a mean over nothing), values compared bit for bit."""
    return a.keys() == b.keys() and all(
        (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a
    )


_record = st.fixed_dictionaries(
    {},
    optional={
        "success": st.booleans(),
        "spl": st.one_of(st.none(), st.floats(0.0, 1.0)),
        "nq": st.one_of(st.none(), st.integers(0, 9)),
        "rl": st.one_of(st.none(), st.integers(0, 400)),
        "steps": st.one_of(st.none(), st.integers(0, 500), st.floats(0.0, 500.0)),
        "distractor_success": st.booleans(),
        "error": st.one_of(st.none(), st.just("RuntimeError: boom")),
    },
)


@settings(max_examples=200, deadline=None)
@given(st.lists(_record, max_size=30))
def test_running_metrics_equal_aggregate_after_every_record(records):
    running = RunningMetrics()
    assert _same(running.metrics(), aggregate([]))
    for i, rec in enumerate(records):
        running.add(rec)
        assert _same(running.metrics(), aggregate(records[: i + 1]))


def test_running_metrics_are_exact_where_a_plain_float_sum_is_not():
    # 0.1 + 0.2 + ... in float drifts; the batch SPL uses an exactly rounded sum, and so must the running one
    spls = np.random.default_rng(0).random(1000).tolist()
    records = [
        {"success": True, "spl": s, "nq": i % 3, "rl": i, "steps": 0.1 * i} for i, s in enumerate(spls)
    ]
    running = RunningMetrics(records[:500])
    for rec in records[500:]:
        running.add(rec)
    assert _same(running.metrics(), aggregate(records))
    assert _same(RunningMetrics(reversed(records)).metrics(), aggregate(records))  # order-free


def test_a_nan_spl_is_nan_as_in_the_batch_aggregate():
    records = [{"success": True, "spl": 0.5}, {"success": False, "spl": math.nan}]
    assert math.isnan(RunningMetrics(records).metrics()["spl"]) and math.isnan(aggregate(records)["spl"])


def test_user_failures_count_episodes_whose_user_failed_not_unanswerable_attributes():
    failed = {"dialogue": [{"error": None}, {"error": "BackendTimeout: no reply", "unanswerable": False}]}
    cannot_judge = {"dialogue": [{"error": "cannot judge 'looks nice'", "unanswerable": True}]}
    fine = {"dialogue": [{"error": None, "unanswerable": False}]}
    records = [failed, cannot_judge, fine, {"success": True}]
    assert [user_failed(r) for r in records] == [True, False, False, False]
    assert aggregate(records)["user_failures"] == 1
    assert RunningMetrics(records).metrics() == aggregate(records)

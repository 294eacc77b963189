"""Candidate verification (pool.verification): evidence thresholds and the category check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pool_fakes import gt_detections
from pool_scene import observe

from procompnav.backends.offline.category import OfflineCategoryVerifier
from procompnav.backends.offline.confusion import confusable_categories
from procompnav.backends.protocols import CategoryVerifier
from procompnav.errors import ConfigError, MalformedResponse
from procompnav.perception.config import PoolConfig, VerificationConfig
from procompnav.perception.pool import CandidatePool
from procompnav.perception.verification import CandidateVerification
from procompnav.sim.scenegraph import SceneGraph, SceneObject
from procompnav.sim.types import AgentPose, CameraIntrinsics

INTR = CameraIntrinsics.from_hfov(128, 128, 60.0)
CABINET = ((2.6, -1.05, 0.0), (3.4, -0.25, 0.9))  # instance 1: a real cabinet
TABLE = ((2.6, 0.25, 0.0), (3.4, 1.05, 0.7))  # instance 2: a table the detector calls a cabinet


def _scene(other: str = "table") -> SceneGraph:
    objects = (
        SceneObject(1, "cabinet", {"color": "brown"}, 1, CABINET[0], CABINET[1]),
        SceneObject(2, other, {"color": "brown"}, 1, TABLE[0], TABLE[1]),
    )
    return SceneGraph("verify_scene", objects)


def _pool(poses) -> CandidatePool:
    """Both objects detected as cabinets (the table is the planted false positive)."""
    pool = CandidatePool(PoolConfig(), "cabinet")
    for step, pose in enumerate(poses):
        obs = observe([CABINET, TABLE], pose, INTR, step=step)
        pool.update(obs, gt_detections(obs, [1, 2]))
    return pool


def _arc(n: int, radius: float = 2.5):
    for k in range(n):
        a = math.radians(150 + 60 * k / max(n - 1, 1))
        x, y = 3.0 + radius * math.cos(a), radius * math.sin(a)
        yield AgentPose(x, y, math.atan2(-y, 3.0 - x))


def _verifier(other: str = "table", **kw) -> OfflineCategoryVerifier:
    v = OfflineCategoryVerifier(**kw)
    v.set_scene(_scene(other))
    return v


def test_category_check_rejects_a_planted_false_positive_and_keeps_the_real_instance():
    pool = _pool(list(_arc(6)))
    assert sorted(pool.get(i).instance_id for i in pool.ids) == [1, 2]
    real = next(i for i in pool.ids if pool.get(i).instance_id == 1)
    fake = next(i for i in pool.ids if pool.get(i).instance_id == 2)
    vetting = CandidateVerification(VerificationConfig(), pool.config, "cabinet")
    verifier = _verifier()
    assert isinstance(verifier, CategoryVerifier)
    decided = vetting.update(pool, verifier, step=6)
    assert decided == sorted(pool.ids) and vetting.checks == 2
    assert vetting.accepted(pool.ids) == [real]
    assert vetting.not_rejected(pool.ids) == [real]
    assert vetting.verdict(fake).status == "rejected"
    assert "not a cabinet" in vetting.verdict(fake).reason
    assert vetting.verdict(real).status == "accepted"
    # decided once: later updates ask no more questions
    vetting.update(pool, verifier, step=7)
    assert vetting.checks == 2


def test_too_little_evidence_keeps_a_candidate_pending_until_settled():
    pool = _pool(list(_arc(1)))  # one frame: one view each
    vetting = CandidateVerification(VerificationConfig(min_views=2), pool.config, "cabinet")
    verifier = _verifier()
    assert vetting.update(pool, verifier, step=1) == []
    assert vetting.accepted(pool.ids) == []
    assert all(vetting.verdict(i).status == "pending" for i in pool.ids)
    assert "1 view(s) < 2" in vetting.verdict(pool.ids[0]).reason
    assert vetting.not_rejected(pool.ids) == pool.ids
    # the stage ends without N_min: every pending candidate gets its category check now
    vetting.settle(pool, verifier, step=2)
    real = [i for i in pool.ids if pool.get(i).instance_id == 1]
    assert vetting.accepted(pool.ids) == real
    assert "at the trigger; 1 view(s) < 2" in vetting.verdict(real[0]).reason


def test_view_distance_and_points_thresholds():
    far = _pool(list(_arc(3, radius=4.5)))
    cfg = VerificationConfig(max_view_distance_m=3.0, category_check=False)
    vetting = CandidateVerification(cfg, far.config, "cabinet")
    vetting.update(far, None, step=3)
    assert vetting.accepted(far.ids) == []
    assert "m > 3.0 m" in vetting.verdict(far.ids[0]).reason
    many = CandidateVerification(
        VerificationConfig(min_points=10**6, max_view_distance_m=None, category_check=False),
        far.config,
        "cabinet",
    )
    many.update(far, None, step=3)
    assert "point(s) < 1000000" in many.verdict(far.ids[0]).reason
    # evidence only (no category check): enough evidence accepts, the table too
    near = _pool(list(_arc(4)))
    plain = CandidateVerification(VerificationConfig(category_check=False), near.config, "cabinet")
    plain.update(near, None, step=4)
    assert plain.accepted(near.ids) == near.ids


def test_check_without_a_verifier_is_a_config_error_and_a_failing_check_accepts():
    pool = _pool(list(_arc(4)))
    vetting = CandidateVerification(VerificationConfig(), pool.config, "cabinet")
    with pytest.raises(ConfigError, match="models.category_verifier"):
        vetting.update(pool, None, step=4)

    class Broken:
        def is_category(self, collage, views, category):
            raise MalformedResponse("no yes/no", raw="maybe")

    vetting.update(pool, Broken(), step=4)
    assert vetting.accepted(pool.ids) == pool.ids
    assert "category check failed (MalformedResponse" in vetting.verdict(pool.ids[0]).reason


def test_offline_verifier_errs_at_its_rates_consistently_per_object():
    pool = _pool(list(_arc(4)))
    views = {pool.get(i).instance_id: pool.get(i).views for i in pool.ids}
    collage = np.zeros((8, 8, 3), np.uint8)
    always_wrong = _verifier(false_accept_rate=1.0, false_reject_rate=1.0)
    assert always_wrong.is_category(collage, views[1], "cabinet") is False
    assert always_wrong.is_category(collage, views[2], "cabinet") is True
    answers = {
        _verifier(seed=3, false_accept_rate=0.5).is_category(collage, views[2], "cabinet") for _ in range(5)
    }
    assert len(answers) == 1  # the same object always gets the same answer
    # over many seeds the false-accept share is near the rate
    yes = [
        _verifier(seed=s, false_accept_rate=0.3).is_category(collage, views[2], "cabinet") for s in range(400)
    ]
    assert 0.22 < float(np.mean(yes)) < 0.38


def test_offline_verifier_accepts_the_detectors_look_alikes_at_their_own_rate():
    # a dresser is in the detector's confusion table for "cabinet"; a table is not
    assert "dresser" in confusable_categories("cabinet") and "table" not in confusable_categories("cabinet")
    pool = _pool(list(_arc(4)))
    views = next(pool.get(i).views for i in pool.ids if pool.get(i).instance_id == 2)
    collage = np.zeros((8, 8, 3), np.uint8)
    rates = {"false_accept_rate": 0.0, "lookalike_accept_rate": 1.0}
    assert _verifier("dresser", **rates).is_category(collage, views, "cabinet") is True
    assert _verifier("table", **rates).is_category(collage, views, "cabinet") is False
    assert _verifier("dresser", **rates).is_category(collage, views, "cupboard") is True  # a synonym
    # not perfectly: over many seeds a look-alike gets "yes" at its rate, another object at its own
    looks = [
        _verifier("dresser", seed=s, false_accept_rate=0.1, lookalike_accept_rate=0.3).is_category(
            collage, views, "cabinet"
        )
        for s in range(400)
    ]
    others = [
        _verifier("table", seed=s, false_accept_rate=0.1, lookalike_accept_rate=0.3).is_category(
            collage, views, "cabinet"
        )
        for s in range(400)
    ]
    assert 0.22 < float(np.mean(looks)) < 0.38 and 0.05 < float(np.mean(others)) < 0.16
    # without its own rate a look-alike is one more wrong object
    assert _verifier("dresser", false_accept_rate=0.2).lookalike_accept_rate == 0.2


def test_the_factory_passes_the_look_alike_rate():
    from procompnav.backends.config import ModelsConfig
    from procompnav.backends.factory import make_category_verifier

    verifier = make_category_verifier(ModelsConfig())
    assert verifier.lookalike_accept_rate == 0.3 and verifier.false_accept_rate == 0.1


def test_verification_config_is_validated():
    with pytest.raises(ConfigError, match="min_views"):
        VerificationConfig(min_views=0)
    with pytest.raises(ConfigError, match="max_view_distance_m"):
        VerificationConfig(max_view_distance_m=0.0)
    with pytest.raises(ConfigError, match="category_check"):
        VerificationConfig(category_check="yes")  # type: ignore[arg-type]
    assert PoolConfig().verification.name == "paper"  # the paper's pool: no verification settings

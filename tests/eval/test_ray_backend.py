import pytest

from procompnav.cfg import override
from procompnav.errors import EvaluationError, WorkerSetupFailed
from procompnav.eval.fakes import failing_build_models
from procompnav.eval.records import read_records

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.mark.ray
@pytest.mark.slow  # ~20 s: Ray start-up dominates
def test_ray_matches_local_and_resumes(tmp_path, run_fake, stable, local_ray):
    run_fake(tmp_path / "local", n=4, fail_ids=("ep002",), seed=3)
    s = run_fake(tmp_path / "ray", n=3, fail_ids=("ep002",), seed=3, backend="ray", workers=2)
    assert s.episodes == 3 and s.errors == 1
    s = run_fake(tmp_path / "ray", n=4, fail_ids=("ep002",), seed=3, backend="ray", workers=2)  # resume
    recs = read_records(tmp_path / "ray")
    assert len(recs) == 4
    assert stable(recs) == stable(read_records(tmp_path / "local"))


@pytest.mark.ray
@pytest.mark.slow
def test_ray_stops_on_a_worker_that_cannot_be_set_up_and_on_missing_gpus(tmp_path, run_fake, cfg, local_ray):
    with pytest.raises(WorkerSetupFailed, match="DependencyNotInstalled"):
        run_fake(tmp_path / "a", n=2, backend="ray", workers=2, models_fn=failing_build_models)
    assert read_records(tmp_path / "a") == []
    gpu_cfg = override(cfg, {"eval.gpus_per_worker": 0.25})
    with pytest.raises(EvaluationError, match="gpus-per-worker"):
        run_fake(tmp_path / "b", n=2, backend="ray", workers=1, cfg=gpu_cfg)

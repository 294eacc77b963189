import pytest

from procompnav.config import load_config
from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode
from procompnav.eval.runner import evaluate


@pytest.fixture
def cfg():
    return load_config()


@pytest.fixture
def run_fake(cfg):
    """evaluate() on the fake dataset with the fake episode function."""

    def _run(out, n=6, fail_ids=(), agent="procompnav", **kw):
        kw.setdefault("progress", False)
        kw.setdefault("models_fn", fake_build_models)
        return evaluate(
            kw.pop("cfg", cfg),
            FakeDataset(n=n, fail_ids=tuple(fail_ids)),
            agent,
            out,
            episode_fn=fake_run_episode,
            **kw,
        )

    return _run


VOLATILE = ("timings", "runtime")


def _stable(records):
    return sorted(
        ({k: v for k, v in r.items() if k not in VOLATILE} for r in records), key=lambda r: r["episode_id"]
    )


@pytest.fixture
def stable():
    """Records without their timing fields, sorted by episode id."""
    return _stable

"""The prefix cache loads only what it wrote for this user and identity; a bad directory costs no episode."""

from __future__ import annotations

import logging
import os
import pickle
import shutil
import stat

import pytest
from agent_fakes import small_prochouse

from procompnav.agents import make_agent
from procompnav.agents.episode import run_episode
from procompnav.agents.prefix_cache import KEY_FILE, MAGIC, PrefixCache, usable_prefix_dir
from procompnav.cli import main
from procompnav.config import load_config
from procompnav.errors import UntrustedCache
from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode
from procompnav.eval.runner import evaluate

FAST = ["sim.width=96", "sim.height=96", "agent.trigger_step=100"]
LOGGER = "procompnav.agents.prefix_cache"
ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _cfg(agent: str, *extra: str):
    return load_config(None, [*FAST, f"agent.name={agent}", *extra])


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    return small_prochouse(tmp_path_factory.mktemp("datasets"), _cfg("procompnav"), 1, 160)


@pytest.fixture(scope="module")
def alone(world):
    """pooled's record of the episode played from its start, without a cache (seed 3)."""
    episodes, sim, models = world
    return run_episode(_cfg("pooled"), episodes[0], sim, models, seed=3)


@pytest.fixture
def cfg():
    return load_config()


def _stable(rec) -> dict:
    d = rec.to_dict()
    d.pop("timings")
    return d


class _Payload:
    """What an attacker plants: unpickling it makes the directory ``marker``."""

    def __init__(self, marker) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def _own_dir(path):
    path.mkdir(mode=0o700)
    return path


@pytest.mark.parametrize("signed", [False, True], ids=["bare", "with_a_forged_header"])
def test_a_planted_pickle_is_refused_kept_and_never_run(world, alone, tmp_path, caplog, signed):
    episodes, sim, models = world
    cache = PrefixCache(_own_dir(tmp_path / "c"))
    run_episode(_cfg("procompnav"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    (saved,) = (tmp_path / "c").glob("*.pkl")
    marker = tmp_path / "ran"
    planted = pickle.dumps(_Payload(marker))
    if signed:  # the file's first bytes and a made-up signature: it does not match the key
        planted = saved.read_bytes()[: len(MAGIC)] + bytes(32) + planted
    saved.write_bytes(planted)
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        rec = run_episode(_cfg("pooled"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    assert not marker.exists(), "the planted pickle ran"
    assert rec.error is None and "prefix_shared" not in rec.timings
    assert _stable(rec) == _stable(alone)
    assert "refused, not loaded" in caplog.text and "this cache did not write it for you" in caplog.text
    aside = saved.with_name(saved.name + ".refused")
    assert aside.read_bytes() == planted  # kept for the user to look at, not deleted
    assert saved.is_file()  # pooled saved its own state in its place


def test_a_prefix_saved_for_another_identity_is_refused(world, alone, tmp_path, caplog):
    """A file of seed 4 under the name of seed 3 would resume the wrong episode state silently."""
    episodes, sim, models = world
    ep = episodes[0]
    cache = PrefixCache(_own_dir(tmp_path / "c"))
    pcn = make_agent("procompnav", _cfg("procompnav"))
    run_episode(_cfg("procompnav"), ep, sim, models, seed=4, prefix_cache=cache)
    other, mine = (
        PrefixCache.key(pcn, _cfg("procompnav"), ep, 4),
        PrefixCache.key(pcn, _cfg("procompnav"), ep, 3),
    )
    shutil.copyfile(cache.path(other), cache.path(mine))
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        rec = run_episode(_cfg("pooled"), ep, sim, models, seed=3, prefix_cache=cache)
    assert "prefix_shared" not in rec.timings and _stable(rec) == _stable(alone)
    assert "saved for another identity" in caplog.text


@pytest.mark.parametrize("mode", [0o777, 0o1777, 0o770, 0o722])
def test_a_directory_others_can_write_is_refused(tmp_path, mode):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(mode)
    with pytest.raises(UntrustedCache, match="can be written by others") as err:
        PrefixCache(shared)
    assert str(shared) in str(err.value) and f"chmod go-w {shared}" in str(err.value)
    assert not (shared / KEY_FILE).exists()  # nothing written, nothing read


def test_a_directory_of_another_user_is_refused(tmp_path):
    if ROOT:
        theirs = tmp_path / "theirs"
        theirs.mkdir(mode=0o755)
        os.chown(theirs, 65534, 65534)
    else:
        theirs = tmp_path.anchor  # "/": root's
    with pytest.raises(UntrustedCache, match="not to you"):
        PrefixCache(theirs)


def test_a_link_to_a_directory_others_can_write_is_refused(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o1777)
    (tmp_path / "mine").symlink_to(shared)
    with pytest.raises(UntrustedCache):
        PrefixCache(tmp_path / "mine")


def test_the_key_is_made_once_private_and_a_key_others_can_read_is_refused(tmp_path):
    d = tmp_path / "new" / "prefixes"
    PrefixCache(d)
    assert stat.S_IMODE(d.stat().st_mode) == 0o700
    key = d / KEY_FILE
    assert stat.S_IMODE(key.stat().st_mode) == 0o600 and len(key.read_bytes()) == 32
    before = key.read_bytes()
    PrefixCache(d)  # a second worker reads it
    assert key.read_bytes() == before
    key.chmod(0o644)
    with pytest.raises(UntrustedCache, match=f"chmod 600 {key}"):
        PrefixCache(d)


def test_evaluate_refuses_a_shared_cache_before_anything_runs(tmp_path, cfg):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o1777)
    with pytest.raises(UntrustedCache):
        evaluate(
            cfg,
            FakeDataset(n=2),
            "pooled",
            tmp_path / "run",
            episode_fn=fake_run_episode,
            models_fn=fake_build_models,
            progress=False,
            prefix_cache=shared,
        )
    assert not (tmp_path / "run" / "episodes.jsonl").exists()


def test_cli_eval_refuses_a_shared_cache_with_exit_2(tmp_path, capsys):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o1777)
    out = tmp_path / "run"
    argv = ["eval", "--agent", "pooled", "--dataset", "prochouse:val_seen?n=2", "--episodes", "1"]
    argv += ["--scenes-dir", str(tmp_path / "scenes"), "--prefix-cache", str(shared), "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: prefix cache {shared} can be written by others")
    assert not (out / "episodes.jsonl").exists()


@pytest.mark.parametrize("command", ["eval", "benchmark"])
def test_help_says_what_the_cache_directory_must_be(command, capsys):
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "must be owned by you and not writable by others" in text


# -- a cache that cannot be used costs the sharing, never the episode ---------------------------------


def _warnings(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == LOGGER and r.levelno >= logging.WARNING]


@pytest.mark.parametrize("where", ["file", "under_a_file"])
def test_a_cache_path_that_is_a_file_costs_one_warning_not_the_episode(world, alone, tmp_path, caplog, where):
    episodes, sim, models = world
    (tmp_path / "file").write_text("not a directory")
    path = tmp_path / "file" if where == "file" else tmp_path / "file" / "prefixes"
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        cache = PrefixCache(path)
        first = run_episode(_cfg("procompnav"), episodes[0], sim, models, seed=3, prefix_cache=cache)
        rec = run_episode(_cfg("pooled"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    assert first.error is None and first.termination != "error"
    assert rec.error is None and _stable(rec) == _stable(alone)
    assert len(_warnings(caplog)) == 1 and "cannot be used" in _warnings(caplog)[0]
    assert usable_prefix_dir(path) is None


def _writes_read_only_dirs(tmp_path) -> bool:
    """Whether this process writes into a 0500 directory anyway (root, CAP_DAC_OVERRIDE)."""
    probe = _own_dir(tmp_path / "probe")
    probe.chmod(0o500)
    try:
        (probe / "x").write_text("x")
        return True
    except PermissionError:
        return False
    finally:
        probe.chmod(0o700)


@pytest.mark.parametrize("keyed", [False, True], ids=["new", "with_its_key"])
def test_a_read_only_cache_costs_one_warning_not_the_episode(world, alone, tmp_path, caplog, keyed):
    if _writes_read_only_dirs(tmp_path):
        pytest.skip("this process writes into read-only directories (root)")
    episodes, sim, models = world
    d = _own_dir(tmp_path / "ro")
    if keyed:
        PrefixCache(d)
    d.chmod(0o500)
    try:
        with caplog.at_level(logging.WARNING, logger=LOGGER):
            cache = PrefixCache(d)
            first = run_episode(_cfg("procompnav"), episodes[0], sim, models, seed=3, prefix_cache=cache)
            rec = run_episode(_cfg("pooled"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    finally:
        d.chmod(0o700)
    assert first.error is None and rec.error is None and _stable(rec) == _stable(alone)
    assert len(_warnings(caplog)) == 1


def test_evaluate_with_an_unusable_cache_runs_with_one_warning(tmp_path, cfg, caplog):
    (tmp_path / "file").write_text("x")
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        summary = evaluate(
            cfg,
            FakeDataset(n=2),
            "pooled",
            tmp_path / "run",
            episode_fn=fake_run_episode,
            models_fn=fake_build_models,
            progress=False,
            prefix_cache=tmp_path / "file",
        )
    assert summary.errors == 0 and summary.episodes == 2
    assert len(_warnings(caplog)) == 1

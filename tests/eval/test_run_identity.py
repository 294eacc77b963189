"""Every record carries the identity of the run that wrote it; resume and report refuse others (issue 28 item 4)."""

import json
import logging

import pytest

from procompnav.cfg import override
from procompnav.cli import main
from procompnav.errors import EvaluationError
from procompnav.eval.records import RECORDS_FILE, read_records
from procompnav.eval.report import load_runs
from procompnav.eval.rundir import RUN_FILE, run_id


def _lines(run_dir):
    return (run_dir / RECORDS_FILE).read_text().splitlines()


def test_every_record_carries_the_run_id_of_run_json(tmp_path, run_fake, cfg):
    run_fake(tmp_path, n=3)
    meta = json.loads((tmp_path / RUN_FILE).read_text())
    assert meta["run_id"] == run_id(meta["identity"])
    assert {r["run_id"] for r in read_records(tmp_path)} == {meta["run_id"]}
    run_fake(tmp_path / "tau", n=1, cfg=override(cfg, ["rcj.tau=0.7"]))
    run_fake(tmp_path / "w2", n=1, workers=2)  # execution settings are not part of the identity
    ids = {json.loads((tmp_path / d / RUN_FILE).read_text())["run_id"] for d in ("tau", "w2")}
    assert meta["run_id"] in ids and len(ids) == 2


def test_without_run_json_records_of_another_config_are_refused(tmp_path, run_fake, cfg):
    # the case: run.json deleted, then `--set rcj.tau=0.7` reported "2 already done"
    run_fake(tmp_path, n=2)
    (tmp_path / RUN_FILE).unlink()
    before = _lines(tmp_path)
    seen = []
    with pytest.raises(EvaluationError, match="(?s)2 record.s. written by another run.*--force to move"):
        run_fake(tmp_path, n=2, cfg=override(cfg, ["rcj.tau=0.7"]), on_start=seen.append)
    assert not seen and _lines(tmp_path) == before and not (tmp_path / RUN_FILE).exists()
    # --force moves them aside and runs the new configuration from scratch
    run_fake(tmp_path, n=2, cfg=override(cfg, ["rcj.tau=0.7"]), force=True, on_start=seen.append)
    assert seen[0]["done"] == 0
    [backup] = tmp_path.glob("replaced-*")
    assert (backup / RECORDS_FILE).read_text().splitlines() == before
    assert json.loads((tmp_path / RUN_FILE).read_text())["identity"]["config"]["rcj"]["tau"] == 0.7


def test_without_run_json_records_of_another_agent_are_refused(tmp_path, run_fake):
    run_fake(tmp_path, n=2, agent="procompnav")
    (tmp_path / RUN_FILE).unlink()
    with pytest.raises(EvaluationError, match="another run"):
        run_fake(tmp_path, n=4, agent="aiuta")
    assert {r["agent"] for r in read_records(tmp_path)} == {"procompnav"}


def test_without_run_json_its_own_records_resume(tmp_path, run_fake):
    run_fake(tmp_path, n=2)
    (tmp_path / RUN_FILE).unlink()
    seen = []
    s = run_fake(tmp_path, n=3, on_start=seen.append)
    assert seen[0]["done"] == 2 and s.episodes == 3 and (tmp_path / RUN_FILE).exists()


def test_records_of_another_run_appended_to_a_run_dir_are_refused(tmp_path, run_fake):
    run_fake(tmp_path / "a", n=2)
    run_fake(tmp_path / "b", n=2, seed=5)
    with open(tmp_path / "a" / RECORDS_FILE, "a") as fh:  # a hand-merged file
        fh.write((tmp_path / "b" / RECORDS_FILE).read_text())
    with pytest.raises(EvaluationError, match="record.s. written by another run"):
        run_fake(tmp_path / "a", n=2)


def _strip_run_ids(run_dir):
    """The records as procompnav wrote them before records carried their run id."""
    lines = [json.loads(line) for line in _lines(run_dir)]
    (run_dir / RECORDS_FILE).write_text(
        "".join(json.dumps({k: v for k, v in r.items() if k != "run_id"}) + "\n" for r in lines)
    )


def test_old_records_are_adopted_only_when_run_json_vouches_for_them(tmp_path, run_fake, caplog):
    run_fake(tmp_path, n=2)
    _strip_run_ids(tmp_path)
    seen = []
    with caplog.at_level(logging.WARNING, logger="procompnav.eval.rundir"):
        run_fake(tmp_path, n=3, on_start=seen.append)
    assert seen[0]["done"] == 2
    assert any("adopting 2 record(s) without a run id" in r.getMessage() for r in caplog.records)
    records = read_records(tmp_path)
    assert [("run_id" in r) for r in records] == [False, False, True]
    [run] = load_runs([tmp_path])  # old and new records of one run: one report row
    assert len(run.records) == 3
    # without run.json nothing says which run wrote them: refused
    _strip_run_ids(tmp_path)
    (tmp_path / RUN_FILE).unlink()
    with pytest.raises(EvaluationError, match="(?s)3 record.s. without a run id.*no run.json"):
        run_fake(tmp_path, n=3)


def test_report_refuses_a_run_dir_mixing_runs_and_names_it(tmp_path, run_fake, capsys):
    run_fake(tmp_path / "a", n=2)
    run_fake(tmp_path / "b", n=2, seed=5)
    with open(tmp_path / "a" / RECORDS_FILE, "a") as fh:
        fh.write((tmp_path / "b" / RECORDS_FILE).read_text())
    with pytest.raises(EvaluationError, match="records of 2 runs"):
        load_runs([tmp_path / "a"])
    assert main(["report", str(tmp_path / "a"), "--out", str(tmp_path / "rep"), "--maps", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {tmp_path / 'a'} mixes the records of different runs")
    assert not (tmp_path / "rep").exists()


def test_report_refuses_old_records_of_two_agents_in_one_dir(tmp_path, run_fake):
    # what the issue's `--agent aiuta` eval left behind: one "aiuta" row of 4 episodes
    run_fake(tmp_path / "p", n=2, agent="procompnav")
    run_fake(tmp_path / "a", n=2, agent="aiuta")
    with open(tmp_path / "a" / RECORDS_FILE, "a") as fh:
        fh.write((tmp_path / "p" / RECORDS_FILE).read_text())
    _strip_run_ids(tmp_path / "a")
    with pytest.raises(EvaluationError, match=r"records of the agents \['aiuta', 'procompnav'\]"):
        load_runs([tmp_path / "a"])


def test_report_refuses_records_whose_run_json_describes_another_run(tmp_path, run_fake):
    run_fake(tmp_path / "a", n=2)
    run_fake(tmp_path / "b", n=2, seed=5)
    (tmp_path / "a" / RUN_FILE).write_text((tmp_path / "b" / RUN_FILE).read_text())
    with pytest.raises(EvaluationError, match="describes run"):
        load_runs([tmp_path / "a"])


def test_shards_served_at_other_ports_are_one_run_but_another_model_is_not(tmp_path, run_fake, cfg):
    # one server per shard (llama-server on 8080 and 8081): the address and the patience with the
    # server are how the run executes, not what it computes; the served model is part of the run
    at = lambda port: override(cfg, [f"models.remote.llm.base_url=http://localhost:{port}/v1"])  # noqa: E731
    run_fake(tmp_path / "a", n=4, shard="0/2", cfg=at(8080))
    run_fake(tmp_path / "b", n=4, shard="1/2", cfg=override(at(8081), ["models.remote.llm.timeout_s=5"]))
    ids = {json.loads((tmp_path / d / RUN_FILE).read_text())["run_id"] for d in ("a", "b")}
    assert len(ids) == 1
    [merged] = load_runs([tmp_path / "a", tmp_path / "b"])
    assert len(merged.records) == 4
    # the address stays on record in run.json, for whoever wants to know which server answered
    meta = json.loads((tmp_path / "b" / RUN_FILE).read_text())
    assert meta["identity"]["config"]["models"]["remote"]["llm"]["base_url"] == "http://localhost:8081/v1"
    # a run resumes against a server that moved
    seen = []
    run_fake(tmp_path / "a", n=4, shard="0/2", cfg=at(9000), on_start=seen.append)
    assert seen[0]["done"] == 2
    # another served model is another run
    run_fake(tmp_path / "c", n=4, shard="1/2", cfg=override(at(8081), ["models.remote.llm.model=other"]))
    with pytest.raises(EvaluationError, match=r"models\.remote\.llm\.model"):
        load_runs([tmp_path / "a", tmp_path / "c"])

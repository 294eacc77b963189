"""``procompnav study`` and ``procompnav study compare`` from the command line."""

import json
import os
import re
import signal
import subprocess
import sys
import urllib.request

from procompnav.cli import main
from procompnav.eval.records import RecordStore
from procompnav.eval.rundir import RUN_FILE
from procompnav.study.compare import compare


def test_another_host_warns_and_a_bad_protocol_is_one_line_exit_2(tmp_path, capsys):
    (tmp_path / "p.yaml").write_text("order: sometimes\n")
    code = main(
        ["study", "--dataset", "prochouse:val_seen?n=3", "--out", str(tmp_path / "s"), "--host", "0.0.0.0",
         "--protocol", str(tmp_path / "p.yaml")]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2
    assert "warning: --host 0.0.0.0 makes the study reachable from the network" in err
    assert f"error: protocol {tmp_path / 'p.yaml'}: order='sometimes' is not allowed" in err
    assert not (tmp_path / "s").exists()
    assert main(["study", "--out", str(tmp_path / "s")]) == 2
    assert "needs --dataset SPEC and --out DIR" in capsys.readouterr().err


def test_the_command_prints_a_loopback_url_serves_and_stops_on_sigterm(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "procompnav", "study", "--dataset", "prochouse:val_seen?n=3",
         "--scenes-dir", str(tmp_path / "datasets"), "--out", str(tmp_path / "s")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    try:
        url = None
        for line in proc.stdout:
            found = re.search(r"open (http://\S+) in a browser", line)
            if found:
                url = found.group(1)
                break
        assert url is not None and url.startswith("http://127.0.0.1:"), proc.stderr.read()
        with urllib.request.urlopen(url + "api/state", timeout=30) as r:
            assert json.load(r)["phase"] == "start"
        with urllib.request.urlopen(url, timeout=30) as r:
            assert b'id="participant"' in r.read()  # the page, with its participant entry
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert "every answer is saved" in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _record(episode, answers, success, seed=3):
    dialogue = [
        {"kind": "yes_no", "attribute": a, "value": v, "error": None if v is not None else "dont know",
         "unanswerable": v is None, "dont_know": v is None}
        for a, v in answers
    ]  # fmt: skip
    nq = sum(1 for _, v in answers if v is not None)
    return {"episode_id": episode, "agent": "procompnav", "seed": seed, "success": success, "spl": 0.0,
            "nq": nq, "rl": nq, "dialogue": dialogue}  # fmt: skip


def test_compare_counts_agreement_on_questions_both_asked():
    human = [
        _record("e1", [("Red", True), ("round", False), ("tall", None)], True),
        _record("e2", [("blue", False)], False),
        _record("e3", [("blue", True)], True),  # not in the simulated run
    ]
    oracle = [
        _record("e1", [("red ", True), ("round", True)], True),
        _record("e2", [("blue", False), ("wide", True)], True),
        _record("e3", [("blue", True)], True, seed=4),  # another episode seed: another play
    ]
    row = compare(human, oracle, ("human P01", "oracle"))
    assert (row.episodes, row.questions, row.agree, row.dont_know) == (2, 3, 2, 1)
    assert row.agreement == 2 / 3
    assert (row.sr_study, row.sr_simulated, row.nq_study, row.nq_simulated) == (0.5, 1.0, 1.5, 2.0)


def test_study_compare_prints_one_row_per_participant_and_all_pooled(tmp_path, capsys):
    def run_dir(name, records):
        with RecordStore(tmp_path / name) as store:
            for r in records:
                store.append(r)
        (tmp_path / name / RUN_FILE).write_text(json.dumps({"label": name, "identity": {}}))
        return str(tmp_path / name)

    p1 = run_dir("P01", [_record("e1", [("red", True)], True)])
    p2 = run_dir("P02", [_record("e1", [("red", False)], False)])
    sim = run_dir("oracle", [_record("e1", [("red", True)], True)])
    assert main(["study", "compare", p1, p2, "--with", sim]) == 0
    rows = [
        line for line in capsys.readouterr().out.splitlines() if line.startswith("| P0") or "all 2" in line
    ]
    assert rows == [
        "| P01 | oracle | 1 | 1 | 100.0 | 0 | 100.0 | 100.0 | 1.00 | 1.00 |",
        "| P02 | oracle | 1 | 1 | 0.0 | 0 | 0.0 | 100.0 | 1.00 | 1.00 |",
        "| all 2 participants | oracle | 2 | 2 | 50.0 | 0 | 50.0 | 100.0 | 1.00 | 1.00 |",
    ]
    other = run_dir("other", [_record("e9", [("red", True)], True)])
    assert main(["study", "compare", p1, "--with", other]) == 2
    assert "share no episode" in capsys.readouterr().err


def test_a_simulator_that_cannot_render_in_the_agent_thread_fails_before_serving(tmp_path):
    # ProcHouse's GL context belongs to the first thread that renders: here the main thread
    code = f"""
import sys
from procompnav.config import load_config
from procompnav.errors import WorkerSetupFailed
from procompnav.eval.worker import dataset_episodes, load_dataset_from_spec, make_simulator
from procompnav.study.command import start_study
spec, cache = "prochouse:val_seen?n=3", {str(tmp_path / "datasets")!r}
ds = load_dataset_from_spec(spec, None, cache, load_config())
make_simulator(ds, load_config()).reset(dataset_episodes(ds)[0], seed=0)
try:
    start_study(spec, {str(tmp_path / "s")!r}, scenes_dir=cache)
except WorkerSetupFailed as exc:
    print(exc)
    sys.exit(0)
sys.exit("started")
"""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "cannot render in the study's agent thread" in done.stdout
    assert "start the study in a process that has not rendered yet" in done.stdout

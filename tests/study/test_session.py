"""The study's state machine through its HTTP API, on instant fake episodes (the browser tests use the real agent)."""

import http.client
import json
import socket
import threading
import time

import pytest

from procompnav.eval.records import read_records
from procompnav.eval.report import load_runs
from procompnav.study.journal import AnswerJournal
from procompnav.study.protocol import StudyProtocol


def _play(client, answers):
    """Enter P01 (if on the start page), begin, and answer questions from ``answers`` until a result."""
    s = client.state()
    if s["phase"] == "start":
        assert client.post("enter", {"participant": "P01"})[0] == 200
        s = client.state()
    if s["phase"] == "intro":
        assert client.post("begin")[0] == 200
    asked = []
    for reply in answers:
        s = client.wait_for("question", "result")
        if s["phase"] == "result":
            break
        asked.append(s["question"]["text"])
        assert client.post("answer", {"qid": s["question"]["qid"], "answer": reply})[0] == 200
    return asked, client.wait_for("result")


def test_answers_become_eval_records_with_question_time_and_participant(make_study, tmp_path):
    server, client = make_study(n=2)
    assert client.state()["phase"] == "start"
    _, s = _play(client, ["yes", "yes"])
    assert s["result"]["success"] is True and s["progress"] == {"done": 1, "of": 2, "episode": 1}
    assert client.post("next")[0] == 200
    s = client.wait_for("question")
    time.sleep(0.2)  # the participant thinks
    client.post("answer", {"qid": s["question"]["qid"], "answer": "no"})
    s = client.wait_for("question")
    client.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
    s = client.wait_for("result")
    assert s["result"]["success"] is False
    client.post("next")
    assert client.wait_for("done")["progress"] == {"done": 2, "of": 2, "episode": 2}

    run_dir = tmp_path / "study" / "P01"
    records = read_records(run_dir)
    assert [r["episode_id"] for r in records] == ["ep000", "ep001"]
    second = records[1]["dialogue"]
    assert [e["value"] for e in second] == [False, True]
    assert [e["attribute"] for e in second] == ["a red door", "a square knob"]  # the branch the answer chose
    assert all(e["participant"] == "P01" and e["served"] == 1 for e in second)
    assert second[0]["response_s"] >= 0.2 and second[0]["open_s"] >= second[0]["response_s"]
    assert second[0]["question_shown"] == "Does the cabinet you mean have this property: a red door?"
    assert records[1]["extra"]["study"] == {
        "participant": "P01",
        "position": 1,
        "replayed_answers": 0,
        "replay_stopped_at": None,
    }
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["sr"] == 0.5 and summary["participant"] == "P01" and summary["episodes"] == 2
    (run,) = load_runs([run_dir])  # report reads it as any eval run
    assert run.label == "human P01" and len(run.records) == 2


def test_dont_know_is_recorded_and_never_taken_for_a_yes(make_study, tmp_path):
    server, client = make_study(n=1)
    asked, s = _play(client, ["dont_know", "yes"])
    (record,) = read_records(tmp_path / "study" / "P01")
    first, second = record["dialogue"]
    assert first["value"] is None and first["unanswerable"] and first["dont_know"]
    assert first["error"] == "the participant answered don't know"
    assert second["attribute"] == "a square knob"  # the agent did not hear a yes
    assert record["nq"] == 1 and s["result"]["dont_know"] == 1 and s["result"]["success"] is False


def test_refuses_stale_unknown_and_switched_off_answers(make_study):
    server, client = make_study(n=1, protocol=StudyProtocol(dont_know=False))
    client.post("enter", {"participant": "P01"})
    client.post("begin")
    s = client.wait_for("question")
    qid = s["question"]["qid"]
    assert client.post("answer", {"qid": qid + "x", "answer": "yes"})[0] == 409
    assert client.post("answer", {"qid": qid, "answer": "maybe"})[0] == 409
    assert client.post("answer", {"qid": qid, "answer": "dont_know"})[0] == 409
    assert client.post("answer", {"qid": qid, "answer": "yes"})[0] == 200
    assert client.post("answer", {"qid": qid, "answer": "no"})[0] == 409  # answered already
    assert [e["answer"] for e in AnswerJournal(server.study.out / "P01").entries()] == ["yes"]


def test_pause_hides_the_question_and_serves_it_anew(make_study, tmp_path):
    server, client = make_study(n=1)
    client.post("enter", {"participant": "P01"})
    client.post("begin")
    qid = client.wait_for("question")["question"]["qid"]
    assert client.post("pause")[0] == 200
    s = client.state()
    assert s["paused"] and "question" not in s
    assert client.post("answer", {"qid": qid, "answer": "yes"})[0] == 409
    client.post("resume")
    assert client.wait_for("question")["question"]["qid"] == qid
    client.post("answer", {"qid": qid, "answer": "yes"})
    s = client.wait_for("question")
    client.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
    client.wait_for("result")
    (record,) = read_records(tmp_path / "study" / "P01")
    assert [e["served"] for e in record["dialogue"]] == [2, 1]


def test_the_request_a_reloaded_page_left_waiting_does_not_serve_the_next_question(make_study, tmp_path):
    server, old_page = make_study(n=1)
    old_page.post("enter", {"participant": "P01"})
    old_page.post("begin")
    s = old_page.wait_for("question")
    left = {}
    waiting = threading.Thread(target=lambda: left.update(old_page.state(s["v"])))
    waiting.start()  # the long-poll of a page that is then reloaded
    time.sleep(0.2)
    new_page = type(old_page)(server.url, page="reloaded")
    s = new_page.state()
    new_page.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
    s = new_page.wait_for("question")
    waiting.join(30)
    new_page.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
    new_page.wait_for("result")
    (record,) = read_records(tmp_path / "study" / "P01")
    assert [e["served"] for e in record["dialogue"]] == [2, 1]


def test_a_stopped_server_loses_no_answer_and_the_episode_resumes(make_study, tmp_path):
    out = tmp_path / "study"
    server, client = make_study(n=1, out=out)
    client.post("enter", {"participant": "P01"})
    client.post("begin")
    s = client.wait_for("question")
    client.post("answer", {"qid": s["question"]["qid"], "answer": "no"})
    assert client.wait_for("question")["question"]["text"].endswith("a square knob?")
    server.shutdown()
    server.study.close()  # Ctrl-C with the second question open
    assert (out / "P01" / "episodes.jsonl").read_text() == ""  # the episode in play is not recorded
    assert [e["answer"] for e in AnswerJournal(out / "P01").entries()] == ["no"]

    server, client = make_study(n=1, out=out)
    client.post("enter", {"participant": "P01"})
    intro = client.state()
    assert intro["phase"] == "intro" and intro["progress"]["episode"] == 1
    client.post("begin")
    s = client.wait_for("question")
    assert s["question"]["text"].endswith("a square knob?")  # the first one is replayed, not asked again
    client.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
    client.wait_for("result")
    (record,) = read_records(out / "P01")
    assert [(e["attribute"], e["value"]) for e in record["dialogue"]] == [
        ("a red door", False),
        ("a square knob", True),
    ]
    assert record["extra"]["study"]["replayed_answers"] == 1
    assert record["dialogue"][0]["response_s"] is not None


def test_participants_one_after_another_and_leaving_mid_episode(make_study, tmp_path):
    out = tmp_path / "study"
    server, client = make_study(n=1, out=out)
    client.post("enter", {"participant": "P01"})
    client.post("begin")
    s = client.wait_for("question")
    assert client.post("enter", {"participant": "P02"})[0] == 409  # one participant at a time
    client.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
    client.wait_for("question")
    assert client.post("leave")[0] == 200  # the experimenter ends P01's session mid-episode
    assert client.state()["phase"] == "start"
    _, s = _play(_Named(client, "P02"), ["yes", "yes"])
    client.post("next")
    client.wait_for("done")
    client.post("leave")
    assert len(read_records(out / "P02")) == 1
    assert not (out / "P01" / "episodes.jsonl").read_text()  # nothing recorded for the dropped episode

    assert client.post("enter", {"participant": "P01"})[0] == 200
    assert client.state()["phase"] == "intro"
    client.post("begin")
    assert client.wait_for("question")["question"]["text"].endswith("a round knob?")


class _Named:
    """A client whose _play enters another participant."""

    def __init__(self, client, pid):
        self.client, self.pid = client, pid

    def __getattr__(self, name):
        return getattr(self.client, name)

    def post(self, path, body=None):
        if path == "enter":
            body = {"participant": self.pid}
        return self.client.post(path, body)


def test_bad_participant_ids_and_changed_protocols_are_refused(make_study, tmp_path):
    out = tmp_path / "study"
    server, client = make_study(n=1, out=out)
    status, body = client.post("enter", {"participant": "../etc"})
    assert status == 400 and "participant id" in body["error"]
    client.post("enter", {"participant": "P01"})
    client.post("leave")
    server.shutdown()
    server.study.close()
    server, client = make_study(n=1, out=out, protocol=StudyProtocol(order="shuffled"))
    status, body = client.post("enter", {"participant": "P01"})
    assert status == 409 and "another protocol (order" in body["error"]
    assert client.state()["phase"] == "start"


def test_a_changed_configuration_is_refused_for_a_returning_participant(make_study, tmp_path):
    out = tmp_path / "study"
    server, client = make_study(n=1, out=out)
    client.post("enter", {"participant": "P01"})
    client.post("leave")
    server.shutdown()
    server.study.close()
    server, client = make_study(n=1, out=out, overrides=["rcj.tau=0.7"])
    status, body = client.post("enter", {"participant": "P01"})
    assert status == 409 and "another configuration (config.rcj.tau: recorded 0.9, now 0.7)" in body["error"]


def test_consent_is_required_and_recorded(make_study, tmp_path):
    (tmp_path / "consent.txt").write_text("I agree to take part.")
    protocol = StudyProtocol(consent_file="consent.txt", base_dir=str(tmp_path))
    server, client = make_study(n=1, protocol=protocol)
    client.post("enter", {"participant": "P01"})
    assert client.state()["intro"]["consent"] == "I agree to take part."
    status, body = client.post("begin", {"consent": False})
    assert status == 409 and "I agree" in body["error"]
    assert client.post("begin", {"consent": True})[0] == 200
    meta = json.loads((server.study.out / "P01" / "study.json").read_text())
    assert meta["consent"]["given"]


def test_serves_loopback_only(make_study):
    server, client = make_study(n=1)
    host, port = server.address
    assert host == "127.0.0.1"
    conn = http.client.HTTPConnection(host, port, timeout=10)
    conn.request("GET", "/api/state", headers={"Host": f"attacker.example:{port}"})  # DNS rebinding
    assert conn.getresponse().status == 403
    conn = http.client.HTTPConnection(host, port, timeout=10)
    conn.request(
        "POST",
        "/api/enter",
        body=b'{"participant": "P01"}',
        headers={"Origin": "http://attacker.example", "Content-Type": "application/json"},
    )
    assert conn.getresponse().status == 403
    assert client.state()["phase"] == "start"


def test_is_not_reachable_on_another_interface(make_study):
    other = _non_loopback_address()
    if other is None:
        pytest.skip("this machine has no non-loopback address to try")
    server, _ = make_study(n=1)
    with pytest.raises(OSError):
        socket.create_connection((other, server.address[1]), timeout=2).close()


def _non_loopback_address():
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("10.255.255.255", 1))  # no packet is sent: this only picks the outgoing interface
            address = s.getsockname()[0]
    except OSError:
        return None
    return None if address.startswith("127.") else address

"""The real agent on ProcHouse asks the same questions when an interrupted episode is replayed."""

import pytest

from procompnav.eval.records import read_records
from procompnav.study.journal import AnswerJournal

from .conftest import Client

EPISODE = "val_seen-prochouse-s0-1"  # the book: its comparison asks several questions


def _serve(cli_study, tmp_path, out):
    (tmp_path / "protocol.yaml").write_text(f"episodes: [{EPISODE}]\nshow_collages: false\n")
    study = cli_study(
        "--dataset", "prochouse:val_seen?n=3", "--protocol", tmp_path / "protocol.yaml",
        "--scenes-dir", tmp_path / "datasets", "--out", out,
    )  # fmt: skip
    return study, Client(study.url)


@pytest.mark.slow
def test_a_restarted_server_replays_the_answers_and_asks_where_it_stopped(cli_study, tmp_path):
    out = tmp_path / "study"
    study, client = _serve(cli_study, tmp_path, out)
    client.post("enter", {"participant": "P01"})
    client.post("begin")
    s = client.wait_for("question")
    client.post("answer", {"qid": s["question"]["qid"], "answer": "no"})
    s = client.wait_for("question")
    client.post("answer", {"qid": s["question"]["qid"], "answer": "dont_know"})
    open_question = client.wait_for("question", "result")
    code, _, err = study.stop()  # Ctrl-C with the third question open
    assert code == 0, err
    assert open_question["phase"] == "question", "the episode needs a third question for this test"
    assert (out / "P01" / "episodes.jsonl").read_text() == ""
    before = [e["question"] for e in AnswerJournal(out / "P01").entries()]

    study, client = _serve(cli_study, tmp_path, out)
    client.post("enter", {"participant": "P01"})
    client.post("begin")
    s = client.wait_for("question")
    assert s["question"]["text"] == open_question["question"]["text"]  # the same play, the same question
    while s["phase"] == "question":
        client.post("answer", {"qid": s["question"]["qid"], "answer": "yes"})
        s = client.wait_for("question", "result")
    study.stop()
    (record,) = read_records(out / "P01")
    assert record["extra"]["study"]["replayed_answers"] == 2
    assert record["extra"]["study"]["replay_stopped_at"] is None
    assert [e["question_shown"] for e in record["dialogue"][:2]] == before
    assert [e["value"] for e in record["dialogue"][:2]] == [False, None]

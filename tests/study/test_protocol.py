"""The protocol file, the episode order, the answer journal and the BrowserUser's replay."""

import pytest

from procompnav.core.types import Question
from procompnav.errors import ConfigError
from procompnav.study.journal import AnswerJournal
from procompnav.study.protocol import StudyProtocol, check_participant_id, episode_order, load_protocol
from procompnav.study.user import BrowserUser, answer_from_entry


def _write(tmp_path, text):
    path = tmp_path / "protocol.yaml"
    path.write_text(text)
    return path


def test_a_protocol_file_sets_every_field(tmp_path):
    (tmp_path / "texts").mkdir()
    (tmp_path / "texts" / "consent.md").write_text("consent")
    (tmp_path / "texts" / "how.md").write_text("how to answer")
    path = _write(
        tmp_path,
        "title: T\nepisodes: [a, b]\norder: shuffled\norder_seed: 4\ntarget: both\nshow_collages: false\n"
        "show_result: false\ndont_know: false\ntarget_image_size: 256\n"
        "instructions_file: texts/how.md\nconsent_file: texts/consent.md\n",
    )
    p = load_protocol(path)
    assert (p.title, p.episodes, p.order, p.order_seed, p.target) == ("T", ["a", "b"], "shuffled", 4, "both")
    assert not (p.show_collages or p.show_result or p.dont_know) and p.target_image_size == 256
    assert p.instructions() == "how to answer" and p.consent() == "consent"
    assert load_protocol(None) == StudyProtocol()


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("order: random\n", "order='random' is not allowed"),
        ("target: picture\n", "target='picture'"),
        ("episodes: -1\n", "episodes=-1"),
        ("episodes: []\n", "episodes must be"),
        ("target_image_size: 10\n", "target_image_size=10 is out of range"),
        ("show_result: maybe\n", "show_result"),
        ("consent_file: nowhere.md\n", "consent_file: no file at"),
        ("colour: red\n", "unknown field(s) ['colour']"),
        ("order: [\n", "is not valid YAML"),
    ],
)
def test_a_bad_protocol_names_the_file_and_the_field(tmp_path, text, field):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_protocol(path)
    assert str(path) in str(err.value) and field in str(err.value)


def test_episode_order_is_fixed_or_seeded_per_participant():
    ids = [f"e{i}" for i in range(12)]
    assert episode_order(ids, StudyProtocol(), "P01") == ids
    shuffled = StudyProtocol(order="shuffled")
    p1 = episode_order(ids, shuffled, "P01")
    assert sorted(p1) == sorted(ids) and p1 != ids
    assert p1 == episode_order(ids, shuffled, "P01")  # the same participant: the same order
    assert p1 != episode_order(ids, shuffled, "P02")
    assert p1 != episode_order(ids, StudyProtocol(order="shuffled", order_seed=1), "P01")


def test_participant_ids_are_safe_directory_names():
    assert check_participant_id(" P-01_a ") == "P-01_a"
    for bad in ("", "../x", "a b", "x" * 41, "-lead"):
        with pytest.raises(ConfigError):
            check_participant_id(bad)


def _entry(index, attribute, answer, episode="e1", seed=5):
    return {
        "episode_id": episode,
        "seed": seed,
        "index": index,
        "kind": "yes_no",
        "attribute": attribute,
        "question": f"Does the door you mean have this property: {attribute}?",
        "answer": answer,
    }


def test_the_journal_replays_the_last_consistent_answers(tmp_path):
    journal = AnswerJournal(tmp_path)
    journal.append(_entry(0, "red", "yes"))
    journal.append(_entry(1, "round", "no"))
    journal.append(_entry(0, "red", "yes", seed=6))  # another seed: another play
    journal.append(_entry(1, "square", "yes"))  # index 1 again: the replay went another way there
    assert [e["attribute"] for e in journal.replay("e1", 5)] == ["red", "square"]
    journal.append(_entry(0, "blue", "no"))
    assert [e["attribute"] for e in journal.replay("e1", 5)] == ["blue"]
    with open(journal.path, "a") as fh:
        fh.write('{"episode_id": "e1", "ind')  # a crash mid-write
    assert [e["attribute"] for e in journal.replay("e1", 5)] == ["blue"]


class _Page:
    """An answer source that answers "no" and counts what it was asked."""

    def __init__(self):
        self.asked = []

    def ask(self, question, text, index):
        self.asked.append(text)
        return {**_entry(index, question.attribute, "no"), "question": text}

    def show_candidates(self, candidates):
        pass


def test_the_user_replays_matching_answers_then_asks_the_page():
    page = _Page()
    user = BrowserUser(page, [_entry(0, "red", "yes"), _entry(1, "round", "yes")])
    assert user.answer(Question("t", "yes_no", "door", "red")).value is True
    assert page.asked == []
    assert user.answer(Question("t", "yes_no", "door", "tall")).value is False  # not what was replayed
    assert page.asked == ["Does the door you mean have this property: tall?"]
    assert user.replayed == 1 and user.replay_stopped_at == 1
    assert user.answer(Question("t", "yes_no", "door", "round")).value is False  # the replay is gone
    assert len(user.entries) == 3


@pytest.mark.parametrize("reply", ["dont_know", "", "Yes", "y", "maybe"])
def test_nothing_but_yes_becomes_a_yes(reply):
    answer = answer_from_entry("yes_no", {"answer": reply})
    assert answer.value is None and answer.error

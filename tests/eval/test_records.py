import json

import pytest

from procompnav.errors import EvaluationError
from procompnav.eval.records import RECORDS_FILE, RecordStore, read_records, record_key


def rec(i, **kw):
    return {"episode_id": f"e{i}", "agent": "procompnav", "seed": i, "success": bool(i % 2), **kw}


def test_append_read_and_keys(tmp_path):
    with RecordStore(tmp_path) as store:
        assert store.append(rec(1, spl=float("nan")))
        assert store.append(rec(2))
        assert not store.append(rec(1))  # same key: never duplicated
    lines = (tmp_path / RECORDS_FILE).read_text().splitlines()
    assert len(lines) == 2
    assert json.loads(lines[0])["spl"] is None  # NaN stored as strict-JSON null
    assert [record_key(r) for r in read_records(tmp_path)] == [
        ("e1", "procompnav", 1),
        ("e2", "procompnav", 2),
    ]


def test_truncated_tail_is_dropped_and_file_repaired(tmp_path, caplog):
    with RecordStore(tmp_path) as store:
        store.append(rec(1))
        store.append(rec(2))
    path = tmp_path / RECORDS_FILE
    good = path.read_bytes()
    path.write_bytes(good + b'{"episode_id": "e3", "agent": "proc')  # kill -9 mid-write
    assert len(read_records(tmp_path)) == 2  # reading alone never modifies
    assert path.read_bytes() != good
    with caplog.at_level("WARNING"), RecordStore(tmp_path) as store:
        assert store.keys() == {("e1", "procompnav", 1), ("e2", "procompnav", 2)}
        assert path.read_bytes() == good  # truncated back to the last complete record
        store.append(rec(3))
    assert "truncated" in caplog.text
    assert [r["episode_id"] for r in read_records(tmp_path)] == ["e1", "e2", "e3"]


def test_complete_last_line_without_newline_is_kept(tmp_path):
    path = tmp_path / RECORDS_FILE
    path.write_text(json.dumps(rec(1)) + "\n" + json.dumps(rec(2)))
    with RecordStore(tmp_path) as store:
        assert len(store) == 2
        store.append(rec(3))
    assert [r["episode_id"] for r in read_records(tmp_path)] == ["e1", "e2", "e3"]


def test_corrupt_middle_line_refuses(tmp_path):
    path = tmp_path / RECORDS_FILE
    path.write_text(json.dumps(rec(1)) + "\nnot json\n" + json.dumps(rec(2)) + "\n")
    with pytest.raises(EvaluationError, match="line 2"):
        RecordStore(tmp_path).open()


def test_second_writer_is_locked_out(tmp_path):
    with RecordStore(tmp_path):
        with pytest.raises(EvaluationError, match="another evaluation"):
            RecordStore(tmp_path).open()
    with RecordStore(tmp_path):  # released on close
        pass


def test_remove_rewrites(tmp_path):
    with RecordStore(tmp_path) as store:
        for i in range(3):
            store.append(rec(i))
        assert store.remove([("e1", "procompnav", 1)]) == 1
        store.append(rec(1))
    assert [r["episode_id"] for r in read_records(tmp_path)] == ["e0", "e2", "e1"]


def test_read_records_missing(tmp_path):
    with pytest.raises(EvaluationError, match="no records"):
        read_records(tmp_path)

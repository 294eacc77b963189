"""``--out`` that cannot hold the output, and a disk that fills up (issue 28 item 8).

Each command gives one ``error:`` line and exit 2 and leaves nothing half-written; a full disk
keeps the records of finished episodes, which resume exactly.
"""

import errno
import json
import os

import pytest

from procompnav.cli import main
from procompnav.errors import OutputError
from procompnav.eval import rundir
from procompnav.eval.records import RECORDS_FILE, read_records

EVAL = ["eval", "--agent", "procompnav", "--dataset", "prochouse:val_seen?n=1", "--no-progress"]
DEMO = ["demo", "--no-gif", "--dataset", "prochouse:val_seen?n=1"]
BENCH = ["benchmark", "--agents", "procompnav", "--splits", "val_seen", "--episodes", "1", "--no-progress"]


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    # a split generated for eval and demo goes to a temporary cache
    monkeypatch.setenv("PROCOMPNAV_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.fixture
def a_run(tmp_path, run_fake):
    run_fake(tmp_path / "run", n=2)
    return tmp_path / "run"


def _commands(a_run):
    return {
        "eval": EVAL,
        "demo": DEMO,
        "benchmark": BENCH,
        "report": ["report", str(a_run), "--maps", "0"],
    }


def _one_error_line(capsys):
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("command", ["eval", "demo", "benchmark", "report"])
def test_out_that_is_a_file_is_one_error_and_exit_2(tmp_path, a_run, capsys, command):
    out = tmp_path / "a_file"
    out.write_text("keep me")
    assert main([*_commands(a_run)[command], "--out", str(out)]) == 2
    assert "is a file, not a directory" in _one_error_line(capsys)
    assert out.read_text() == "keep me"
    # below a file: the same, and nothing is created
    assert main([*_commands(a_run)[command], "--out", str(out / "sub")]) == 2
    assert "lies under a file" in _one_error_line(capsys)


@pytest.mark.parametrize("command", ["eval", "demo", "benchmark", "report"])
def test_empty_out_never_writes_into_the_current_directory(tmp_path, a_run, capsys, monkeypatch, command):
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main([*_commands(a_run)[command], "--out", ""]) == 2
    assert "names no directory" in _one_error_line(capsys)
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("command", ["eval", "demo", "benchmark", "report"])
def test_out_on_a_read_only_place_is_one_error_and_leaves_nothing(
    tmp_path, a_run, capsys, monkeypatch, command
):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    if os.geteuid() == 0:  # root writes through the mode bits: fail the write probe as a read-only mount does
        real = rundir.tempfile.mkstemp

        def read_only(*args, dir=None, **kwargs):
            if str(dir).startswith(str(locked)):
                raise OSError(errno.EROFS, "Read-only file system")
            return real(*args, dir=dir, **kwargs)

        monkeypatch.setattr(rundir.tempfile, "mkstemp", read_only)
    try:
        assert main([*_commands(a_run)[command], "--out", str(locked / "deep" / "out")]) == 2
        line = _one_error_line(capsys)
        assert "cannot be written" in line and "give a writable directory" in line
        assert list(locked.iterdir()) == []  # the directories it made are gone again
    finally:
        locked.chmod(0o755)


class _DiskFull:
    """``os.write`` (or ``os.fsync``) that works ``ok`` times, then fails with ENOSPC.

    The failing write first writes half its bytes, as a disk that fills up mid-line does.
    """

    def __init__(self, real, ok, partial):
        self.real, self.ok, self.partial, self.calls = real, ok, partial, 0

    def __call__(self, fd, *data):
        self.calls += 1
        if self.calls <= self.ok:
            return self.real(fd, *data)
        if self.partial:
            self.real(fd, bytes(data[0][: len(data[0]) // 2]))
        raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("where", ["write", "fsync"])
def test_a_full_disk_keeps_finished_records_leaves_no_half_line_and_resumes_exactly(
    tmp_path, run_fake, stable, monkeypatch, where
):
    from procompnav.eval import records

    run_fake(tmp_path / "clean", n=5)
    monkeypatch.setattr(records.os, where, _DiskFull(getattr(os, where), ok=2, partial=where == "write"))
    with pytest.raises(OutputError, match="No space left on device.*re-run the same command"):
        run_fake(tmp_path / "full", n=5)
    monkeypatch.undo()
    lines = (tmp_path / "full" / RECORDS_FILE).read_text().splitlines()
    assert len(lines) == 2 and all(json.loads(line) for line in lines)  # whole records, no half line
    assert not list((tmp_path / "full").glob("*.tmp")) and not (tmp_path / "full" / "summary.json").exists()
    seen = []
    s = run_fake(tmp_path / "full", n=5, on_start=seen.append)
    assert seen[0]["done"] == 2 and s.episodes == 5
    assert stable(read_records(tmp_path / "full")) == stable(read_records(tmp_path / "clean"))


def test_a_full_disk_writing_the_summary_leaves_no_tmp_and_keeps_the_old_one(tmp_path, run_fake, monkeypatch):
    run_fake(tmp_path, n=2)
    before = (tmp_path / "summary.json").read_text()
    real_open = open

    def full(path, mode="r", *args, **kwargs):
        fh = real_open(path, mode, *args, **kwargs)
        if str(path).endswith("summary.json.tmp"):
            fh.write = lambda text: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left on device"))
        return fh

    monkeypatch.setattr("builtins.open", full)
    with pytest.raises(OutputError, match="summary.json: No space left on device"):
        run_fake(tmp_path, n=3)
    monkeypatch.undo()
    assert not list(tmp_path.glob("*.tmp")) and (tmp_path / "summary.json").read_text() == before
    assert len(read_records(tmp_path)) == 3  # the episode that finished is recorded
    assert run_fake(tmp_path, n=3).episodes == 3


def test_a_full_disk_in_the_cli_is_one_error_line_and_exit_2(tmp_path, a_run, capsys, monkeypatch):
    # a report's files: the write fails, the message names the file and what to do
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "rep" / "tables.md"))

    monkeypatch.setattr("procompnav.eval.report.paired_report", full)
    monkeypatch.setattr("pathlib.Path.write_text", full)
    assert main(["report", str(a_run), "--out", str(tmp_path / "rep"), "--maps", "0"]) == 2
    assert "No space left on device" in _one_error_line(capsys)

"""`procompnav view --web` takes its viewer down with it on SIGTERM and Ctrl-C (issue 28 item 9).

The viewer is a fake: a launcher that starts a long-running child and waits for it, as
``python -m rerun_cli`` starts the ``rerun`` binary.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

LAUNCHER = """
import os, subprocess, sys
viewer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
with open(sys.argv[1] + ".tmp", "w") as fh:
    fh.write(f"{os.getpid()} {viewer.pid}")
os.replace(sys.argv[1] + ".tmp", sys.argv[1])
sys.exit(viewer.wait())
"""

VIEW = """
import sys
import procompnav.eval.recording as recording
recording.viewer_command = lambda files, web=False: [sys.executable, sys.argv[1], sys.argv[2]]
from procompnav.cli import main
sys.exit(main(["view", "--web", "episode.rrd"]))
"""


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"  # a zombie has exited; only its parent has not collected it yet


def _wait_until(predicate, limit_s: float = 20.0) -> bool:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def _start(tmp_path: Path, script: str) -> tuple[subprocess.Popen[str], Path]:
    """Run ``script`` (the command under test) with the fake launcher; the launcher writes ``pids``."""
    launcher, pids = tmp_path / "launcher.py", tmp_path / "pids"
    launcher.write_text(LAUNCHER)
    view = subprocess.Popen(
        [sys.executable, "-c", script, str(launcher), str(pids)],
        env={**os.environ, "PYTHONPATH": str(REPO / "src")},
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    return view, pids


@pytest.mark.skipif(not Path("/proc").is_dir() or sys.platform == "win32", reason="needs POSIX and /proc")
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 128 + 15), (signal.SIGINT, 130)])
def test_view_forwards_the_signal_to_its_viewer_and_waits_for_it(tmp_path, sig, code):
    view, pids = _start(tmp_path, VIEW)
    children: list[int] = []
    try:
        assert _wait_until(pids.exists), view.communicate(timeout=5)
        children = [int(p) for p in pids.read_text().split()]
        assert all(_alive(p) for p in children)
        view.send_signal(sig)
        out, err = view.communicate(timeout=30)
        assert view.returncode == code, err
        # the launcher and the viewer it started are gone with the command
        assert _wait_until(lambda: not any(_alive(p) for p in children)), [p for p in children if _alive(p)]
        assert "running: " in out
    finally:
        for pid in children:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        if view.poll() is None:
            view.kill()


EARLY = """
import os, signal, subprocess, sys
real = subprocess.Popen
def popen_then_signal(*args, **kwargs):  # Ctrl-C lands the moment the viewer has started
    child = real(*args, **kwargs)
    os.kill(os.getpid(), signal.SIGINT)
    return child
subprocess.Popen = popen_then_signal
from procompnav.cli import run_child
sys.exit(run_child([sys.executable, sys.argv[1], sys.argv[2]]))
"""


@pytest.mark.skipif(not Path("/proc").is_dir() or sys.platform == "win32", reason="needs POSIX and /proc")
def test_a_signal_while_the_viewer_starts_is_forwarded_not_lost(tmp_path):
    # the race behind a flaky failure at load 10: before, the handlers were set after the child
    # started, so a Ctrl-C in between raised KeyboardInterrupt and left the viewer running
    view, pids = _start(tmp_path, EARLY)
    try:
        _, err = view.communicate(timeout=60)
        assert view.returncode == 130, err
    finally:
        if view.poll() is None:
            view.kill()
        if pids.exists():  # the launcher got as far as starting the viewer: both must be gone
            children = [int(p) for p in pids.read_text().split()]
            gone = _wait_until(lambda: not any(_alive(p) for p in children))
            for pid in children:
                if _alive(pid):
                    os.kill(pid, signal.SIGKILL)
            assert gone

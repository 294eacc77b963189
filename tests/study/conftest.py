"""A study on a fake dataset (instant episodes that ask questions through the real Dialogue) and an HTTP client."""

import json
import urllib.error
import urllib.request

import pytest

from procompnav.agents.dialogue import Dialogue
from procompnav.agents.timing import Timer
from procompnav.config import load_config
from procompnav.core.types import Question
from procompnav.eval.fakes import FakeDataset, fake_build_models
from procompnav.study.engine import AgentThread
from procompnav.study.protocol import StudyProtocol
from procompnav.study.server import StudyServer
from procompnav.study.session import Study


def branching_episode(cfg, episode, simulator, models, *, user=None, seed=0, progress=None, observer=None):
    """Two questions, the second depending on the first answer (as RCJ's next split does); success
    when both answers are yes. The record is shaped like an EpisodeRecord's dict."""
    dialogue = Dialogue(user, Timer(), step=lambda: 7, progress=progress)
    first = dialogue.answer(Question("q0", "yes_no", episode.object_category, "a red door"))
    attribute = "a round knob" if first.value else "a square knob"
    second = dialogue.answer(Question("q1", "yes_no", episode.object_category, attribute))
    success = first.value is True and second.value is True
    return {
        "episode_id": episode.episode_id,
        "scene_id": episode.scene_id,
        "agent": cfg.agent.name,
        "split": episode.split,
        "object_category": episode.object_category,
        "success": success,
        "spl": 0.5 if success else 0.0,
        "distance_to_goal": 0.3 if success else 4.0,
        "distractor_success": not success,
        "steps": 40,
        "nq": dialogue.nq,
        "rl": dialogue.rl,
        "dialogue": dialogue.entries,
        "termination": "target_found",
        "error": None,
        "selected_candidate": 1,
        "seed": seed,
        "extra": {},
    }


class Client:
    """The page's requests, from Python."""

    def __init__(self, url, page="test-page"):
        self.url, self.page = url, page

    def state(self, since=None):
        query = f"api/state?page={self.page}" + ("" if since is None else f"&v={since}")
        with urllib.request.urlopen(self.url + query, timeout=60) as r:
            return json.load(r)

    def post(self, path, body=None):
        req = urllib.request.Request(
            self.url + "api/" + path,
            data=json.dumps(body or {}).encode(),
            headers={"Content-Type": "application/json"},
        )
        try:
            with urllib.request.urlopen(req, timeout=60) as r:
                return r.status, json.load(r)
        except urllib.error.HTTPError as exc:
            return exc.code, json.load(exc)

    def wait_for(self, *phases, since=None):
        s = self.state() if since is None else self.state(since)
        for _ in range(200):
            if s["phase"] in phases and (s["phase"] != "question" or "question" in s):
                return s
            if s["phase"] == "error":
                raise AssertionError(f"the study stopped: {s['error']}")
            s = self.state(s["v"])
        raise AssertionError(f"never reached {phases}: {s}")


@pytest.fixture
def make_study(tmp_path):
    """make_study(n=3, protocol=...) -> (server, client): a served fake study; closed after the test."""
    made = []

    def make(n=3, protocol=None, out=None, episode_fn=branching_episode, overrides=()):
        cfg = load_config(None, ["user.kind=human", "agent.write_collages=false", *overrides])
        ds = FakeDataset(n=n)
        thread = AgentThread(cfg, ds, models_fn=fake_build_models)
        thread.start()
        study = Study(
            cfg,
            ds,
            ds.episodes,
            "fake:coin",
            protocol or StudyProtocol(),
            out or tmp_path / "study",
            0,
            thread,
            episode_fn=episode_fn,
        )
        server = StudyServer(study)
        server.start()
        made.append(server)
        return server, Client(server.url)

    yield make
    for server in made:
        server.shutdown()
        server.study.close()


class CliStudy:
    """``procompnav study ...`` in its own process (the real agent and its GL context live there)."""

    def __init__(self, args, cwd):
        import os
        import re
        import subprocess
        import sys

        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "procompnav", "study", *map(str, args)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=cwd,
        )  # fmt: skip
        self.url = None
        for line in self.proc.stdout:
            found = re.search(r"open (http://\S+) in a browser", line)
            if found:
                self.url = found.group(1)
                break
        if self.url is None:
            self.proc.wait(30)
            raise AssertionError(f"the study did not start: {self.proc.stderr.read()}")

    def stop(self):
        """SIGTERM (as Ctrl-C); returns (exit code, stdout, stderr)."""
        import signal

        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        out, err = self.proc.communicate(timeout=90)
        return self.proc.returncode, out, err

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def cli_study(tmp_path):
    """cli_study(*args) -> a started CliStudy; killed after the test if still running."""
    started = []

    def start(*args):
        study = CliStudy(args, tmp_path)
        started.append(study)
        return study

    yield start
    for study in started:
        study.kill()

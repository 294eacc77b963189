"""The study's shared state: one participant at a time, the episode being played, the open question.

:class:`Study` is what the HTTP handlers (:mod:`procompnav.study.server`) call to show and collect,
and what the agent's :class:`~procompnav.study.user.BrowserUser` calls to ask. One condition
variable guards everything; every change bumps :attr:`Study.version`, which the page long-polls.

Each participant's run directory is :mod:`procompnav.study.participant`'s. The phases of the page:

``start`` (participant id) -> ``intro`` (instructions, consent) -> ``robot`` (the agent explores)
<-> ``question`` -> ``result`` -> ``robot`` ... -> ``done``; ``error`` when the study cannot go on.
"""

from __future__ import annotations

import logging
import os
import platform
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from procompnav.core.types import Candidate, Question
from procompnav.errors import ConfigError, DatasetError, EvaluationError
from procompnav.eval.worker import episode_info, episode_seed
from procompnav.study.engine import AgentThread
from procompnav.study.participant import (
    TERMINATIONS,
    Participant,
    annotate,
    open_participant,
    result_view,
    utc_now,
    write_summary,
)
from procompnav.study.protocol import StudyProtocol, check_participant_id
from procompnav.study.user import ANSWERS, DONT_KNOW, BrowserUser, StudyInterrupted

__all__ = ["Study"]

logger = logging.getLogger(__name__)

#: How often the live step count may wake the page (seconds).
_STEP_REFRESH_S = 0.5


def _now() -> float:
    return time.monotonic()


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in str(name))


@dataclass
class _Question:
    """The open question: what was asked and when it was shown."""

    qid: str
    question: Question
    text: str
    index: int
    robot_s: float
    first_served: float | None = None
    served_at: float | None = None
    served: int = 0
    page: str | None = None
    entry: dict[str, Any] | None = None


@dataclass
class _Play:
    """One play of an episode by the current participant."""

    position: int
    episode: Any
    seed: int
    token: str
    started: float = field(default_factory=_now)
    last_answer: float = field(default_factory=_now)
    target_image: Path | None = None
    description: str = ""
    collages: dict[int, Path] = field(default_factory=dict)
    step: int = 0
    step_shown: float = 0.0
    note: str = ""
    decision: dict[str, Any] | None = None
    question: _Question | None = None
    result: dict[str, Any] | None = None
    abandoned: bool = False


class Study:
    """The state of a running study (thread-safe); see the module docstring.

    Args:
        cfg: the run config (``agent.name``, ``rcj.question_style``, ``agent.write_collages`` set).
        dataset: the loaded dataset; ``episodes`` its selected episodes, in the fixed order.
        dataset_name: the ``--dataset`` spec, written into each ``run.json``.
        protocol: the study protocol.
        out: the study directory (one run directory per participant inside).
        seed: the run seed (episode seeds derive from it as in ``eval``).
        agent: the agent thread (started by the caller).
        episode_fn: replaces ``agents.episode.run_episode`` (tests).
    """

    def __init__(
        self,
        cfg: Any,
        dataset: Any,
        episodes: Sequence[Any],
        dataset_name: str,
        protocol: StudyProtocol,
        out: str | Path,
        seed: int,
        agent: AgentThread,
        episode_fn: Callable[..., Any] | None = None,
    ) -> None:
        self.cfg = cfg
        self.dataset = dataset
        self.episodes = {str(e.episode_id): e for e in episodes}
        self.episode_ids = [str(e.episode_id) for e in episodes]
        self.dataset_name = dataset_name
        self.protocol = protocol
        self.out = Path(out)
        self.seed = int(seed)
        self.agent = agent
        self.episode_fn = episode_fn
        self.version = 0
        self.phase = "start"
        self.error: str | None = None
        self.paused = False
        self.participant: Participant | None = None
        self.play: _Play | None = None
        self.closed = False
        self._latest_page = ""
        self._cv = threading.Condition()

    # -- the page's side ------------------------------------------------------------------------
    def _bump(self) -> None:
        self.version += 1
        self._cv.notify_all()

    def view(self, since: int | None = None, page: str = "", wait_s: float = 0.0) -> dict[str, Any]:
        """What the page shows; with ``since``, wait up to ``wait_s`` for a version after it.

        Handing out the open question counts as serving it to ``page``: the first time a page (a
        load of the page, told apart by its random ``page`` id) gets it, and again after a pause,
        its response clock starts anew. Only the page that asked last is served to: the request a
        reloaded page left waiting gets the view but does not serve the question.
        """
        with self._cv:
            self._latest_page = page
            if since is not None and wait_s > 0:
                self._cv.wait_for(lambda: self.version != since or self.closed, timeout=wait_s)
            q = self.play.question if self.play is not None else None
            # a page that reloaded leaves its last request waiting: only the newest page is served to
            newest = page == self._latest_page
            if self.phase == "question" and q is not None and not self.paused and q.page != page and newest:
                now = _now()
                q.page, q.served_at, q.served = page, now, q.served + 1
                if q.first_served is None:
                    q.first_served = now
            return self._view()

    def _view(self) -> dict[str, Any]:
        p, play = self.participant, self.play
        view: dict[str, Any] = {
            "v": self.version,
            "title": self.protocol.title,
            "phase": self.phase,
            "error": self.error,
            "paused": self.paused,
            "participant": None if p is None else p.pid,
            "dont_know": self.protocol.dont_know,
            "show_result": self.protocol.show_result,
        }
        if p is None:
            return view
        done = len(p.done() & set(p.order))
        view["progress"] = {"done": done, "of": len(p.order), "episode": min(done + 1, len(p.order))}
        if play is not None:
            view["progress"]["episode"] = play.position + 1
        if self.phase == "intro":
            view["intro"] = {
                "instructions": self.protocol.instructions(),
                "consent": self.protocol.consent() if not p.meta.get("consent") else "",
                "resumed": p.resumed and done > 0,
            }
        if play is None:
            return view
        ep = play.episode
        show_image = self.protocol.target in ("image", "both")
        show_text = self.protocol.target in ("description", "both")
        view["target"] = {
            "category": str(ep.object_category),
            "image": f"/file/target/{play.token}.png" if show_image and play.target_image else None,
            "description": play.description if show_text else None,
        }
        view["robot"] = {"step": play.step, "note": play.note, "decision": play.decision}
        if self.protocol.show_collages and play.collages:
            view["candidates"] = [
                {"id": cid, "url": f"/file/collage/{play.token}/{cid}.png"} for cid in sorted(play.collages)
            ]
        q = play.question
        if self.phase == "question" and q is not None and not self.paused:
            view["question"] = {"qid": q.qid, "kind": q.question.kind, "text": q.text}
        if self.phase == "result":
            view["result"] = play.result
        return view

    def enter(self, participant: str) -> None:
        """Start or resume ``participant`` (from the start page).

        Raises:
            ConfigError: a bad participant id. EvaluationError: another participant is active,
                or this participant's directory holds another study (the message says which field).
        """
        pid = check_participant_id(participant)
        with self._cv:
            if self.phase != "start" or self.participant is not None:
                raise EvaluationError(
                    f"participant {self.participant.pid if self.participant else '?'} is active"
                )
            self.error = None
            self.participant = open_participant(
                pid,
                self.out / pid,
                self.cfg,
                self.dataset_name,
                self.seed,
                self.protocol,
                self.episode_ids,
            )
            self.phase = "intro"
            self._bump()

    def begin(self, consent: bool) -> None:
        """Leave the instructions: record the consent (when asked for) and play the next episode.

        Raises:
            EvaluationError: not on the instructions page, or consent asked for and not given.
        """
        with self._cv:
            p = self._require("intro")
            if self.protocol.consent_file and not p.meta.get("consent"):
                if not consent:
                    raise EvaluationError("please read the consent text and tick 'I agree' to take part")
                p.meta["consent"] = {"given": utc_now(), "text_sha1": self.protocol.as_dict()["consent_sha1"]}
                p.save_meta()
            self._next()

    def next(self) -> None:
        """After an episode's result: play the next episode (or finish).

        Raises:
            EvaluationError: no result is shown.
        """
        with self._cv:
            self._require("result")
            self._next()

    def _next(self) -> None:
        p = self.participant
        assert p is not None
        done = p.done()
        todo = [(i, e) for i, e in enumerate(p.order) if e not in done]
        self.play = None
        if not todo:
            self.phase = "done"
            self._bump()
            return
        position, eid = todo[0]
        if eid not in self.episodes:
            self._fail(f"episode {eid} of participant {p.pid}'s order is not in the dataset")
            return
        episode = self.episodes[eid]
        play = _Play(position, episode, episode_seed(self.seed, eid), uuid.uuid4().hex[:12])
        play.description = str(getattr(episode, "instruction", "") or "")
        self.play = play
        self.phase = "robot"
        self._bump()
        self.agent.submit(lambda models, sim: self._run(p, play, models, sim))

    def answer(self, qid: str, reply: str) -> None:
        """The participant's answer to the open question ``qid``: journaled, then given to the agent.

        Raises:
            EvaluationError: no such open question (answered already, or the page is stale), or
                a reply that is not allowed (the page does not send those).
        """
        with self._cv:
            play = self.play
            q = play.question if play is not None else None
            if self.phase != "question" or q is None or q.qid != qid or self.paused:
                raise EvaluationError("that question is no longer open; the page reloads")
            if q.served_at is None or q.first_served is None:
                raise EvaluationError("that question was not shown yet")
            allowed = ANSWERS if self.protocol.dont_know else ANSWERS[:2]
            reply = str(reply).strip()
            if q.question.kind == "yes_no" and reply not in allowed:
                raise EvaluationError(f"answer {reply!r} is not one of {list(allowed)}")
            if q.question.kind != "yes_no" and not reply:
                raise EvaluationError("an empty answer")
            if reply == DONT_KNOW and not self.protocol.dont_know:
                raise EvaluationError("'don't know' is off in this study's protocol")
            assert play is not None and self.participant is not None
            now = _now()
            entry = {
                "participant": self.participant.pid,
                "episode_id": str(play.episode.episode_id),
                "seed": play.seed,
                "index": q.index,
                "kind": q.question.kind,
                "question": q.text,
                "attribute": q.question.attribute,
                "answer": reply,
                "response_s": round(now - q.served_at, 3),
                "open_s": round(now - q.first_served, 3),
                "served": q.served,
                "robot_s": round(q.robot_s, 3),
                "answered_at": utc_now(),
            }
            self.participant.journal.append(entry)  # on disk before the agent hears it
            q.entry = entry
            play.last_answer = now
            self.phase = "robot"
            self._bump()

    def pause(self) -> None:
        """Hide the question (its clock stops: it is served anew on resume)."""
        with self._cv:
            self._require(None)
            self.paused = True
            self._bump()

    def resume(self) -> None:
        """Show the page again after a pause."""
        with self._cv:
            self.paused = False
            if self.play is not None and self.play.question is not None:
                self.play.question.page = None  # served anew: the clock restarts
            self._bump()

    def leave(self) -> None:
        """End the participant's session (the experimenter's button, or after the last episode).

        An episode in play is dropped: its answers stay in the journal and are replayed when the
        participant comes back.
        """
        with self._cv:
            self._abandon()
            self.phase, self.error, self.paused = "start", None, False
            self._bump()

    def _abandon(self) -> None:
        if self.play is not None:
            self.play.abandoned = True
        self.play = None
        if self.participant is not None:
            self.participant.store.close()
            self.participant = None
        self._cv.notify_all()

    def close(self) -> None:
        """Stop: drop the episode in play, close the records, stop the agent's thread."""
        with self._cv:
            self._abandon()
            self.closed = True
            self._bump()
        self.agent.stop()

    def file(self, kind: str, token: str, name: str) -> Path | None:
        """The target image or a collage of the episode in play (``None``: not one of them)."""
        with self._cv:
            play = self.play
            if play is None or play.token != token:
                return None
            if kind == "target" and name == "" and play.target_image is not None:
                return play.target_image
            if kind == "collage" and name.isdigit():
                return play.collages.get(int(name))
            return None

    def _require(self, phase: str | None) -> Participant:
        if self.participant is None or (phase is not None and self.phase != phase):
            raise EvaluationError("the page is out of date; it reloads")
        return self.participant

    def _fail(self, message: str) -> None:
        logger.error("study stopped: %s", message)
        self.phase, self.error = "error", message
        self._bump()

    # -- the agent's side -----------------------------------------------------------------------
    def _answer_source(self, play: _Play) -> _Source:
        return _Source(self, play)

    def ask(self, play: _Play, question: Question, text: str, index: int) -> dict[str, Any]:
        """Open ``question`` on the page and wait (no timeout) for the participant's answer.

        Raises:
            StudyInterrupted: the participant left or the server stopped first.
        """
        with self._cv:
            if play.abandoned or self.closed:
                raise StudyInterrupted("the study stopped before the question was asked")
            q = _Question(f"{play.token}-{index}", question, text, index, _now() - play.last_answer)
            play.question = q
            self.phase = "question"
            self._bump()
            self._cv.wait_for(lambda: q.entry is not None or play.abandoned or self.closed)
            if q.entry is None:
                raise StudyInterrupted("the study stopped while the question was open")
            play.question = None
            return q.entry

    def show_candidates(self, play: _Play, candidates: Sequence[Candidate]) -> None:
        with self._cv:
            play.collages = {int(c.id): Path(c.collage_path) for c in candidates if c.collage_path}
            self._bump()

    def on_event(self, play: _Play, event: str, payload: dict[str, Any]) -> None:
        with self._cv:
            if event == "rcj_start":
                play.note = f"comparing {len(payload.get('pool') or [])} candidates"
            elif event == "re_explore":
                play.note = "exploring for more candidates"
            elif event == "decision":
                play.decision = {
                    "candidate": payload.get("candidate"),
                    "termination": payload.get("termination"),
                    "why": TERMINATIONS.get(str(payload.get("termination")), ""),
                }
                play.note = "driving to its choice"
            else:
                return
            self._bump()

    def on_step(self, play: _Play, step: int) -> None:
        now = _now()
        with self._cv:
            play.step = int(step)
            if now - play.step_shown >= _STEP_REFRESH_S:
                play.step_shown = now
                self._bump()

    def _run(self, p: Participant, play: _Play, models: Any, sim: Any) -> None:
        """Play ``play`` in the agent's thread and record it (unless it was abandoned)."""
        if play.abandoned:
            return
        try:
            record = self._play(p, play, models, sim)
        except StudyInterrupted:
            return
        except Exception as exc:  # an unreadable scene, a full disk: say so on the page and stop
            with self._cv:
                if not play.abandoned:
                    self._fail(f"{type(exc).__name__}: {exc}")
            return
        with self._cv:
            if play.abandoned or self.closed:  # the participant left: replayed next time
                return
            p.store.append(record)
            write_summary(p, self.dataset_name, self.seed)
            play.result = result_view(record)
            self.phase = "result"
            self._bump()

    def _play(self, p: Participant, play: _Play, models: Any, sim: Any) -> dict[str, Any]:
        from procompnav.eval.worker import max_rss_mb

        episode = play.episode
        eid = str(episode.episode_id)
        target = self._target_image(p, play, sim)
        if not play.description and self.protocol.target in ("description", "both"):
            play.description = _ground_truth_description(sim, episode, play.seed)
        with self._cv:
            play.target_image = target
            play.started = play.last_answer = _now()
            self._bump()
        user = BrowserUser(self._answer_source(play), p.journal.replay(eid, play.seed))
        if self.episode_fn is not None:
            run = self.episode_fn
        else:
            from procompnav.agents.episode import run_episode as run
        t0 = time.perf_counter()
        rec = run(
            p.cfg,
            episode,
            sim,
            models,
            user=user,
            seed=play.seed,
            progress=lambda event, payload: self.on_event(play, event, payload),
            observer=_StepWatch(self, play),
        )
        if play.abandoned or self.closed:  # the agent was stopped by StudyInterrupted: no record
            raise StudyInterrupted("the study stopped during the episode")
        record = dict(rec if isinstance(rec, dict) else rec.to_dict())
        record["episode_id"], record["seed"] = eid, play.seed
        record["episode_info"] = episode_info(episode)
        record["runtime"] = {
            "pid": os.getpid(),
            "host": platform.node(),
            "wall_s": time.perf_counter() - t0,
            "max_rss_mb": max_rss_mb(),
        }
        annotate(record, user.entries, p.pid, play.position, user.replayed, user.replay_stopped_at)
        return record

    def _target_image(self, p: Participant, play: _Play, sim: Any) -> Path | None:
        """Render and save the episode's target image (when the protocol shows it)."""
        if self.protocol.target == "description":
            return None
        render = getattr(sim, "render_target_image", None)
        if not callable(render) or getattr(play.episode, "camera_spec", None) is None:
            return None
        from PIL import Image

        size = self.protocol.target_image_size
        folder = p.run_dir / "targets"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{_safe(play.episode.episode_id)}.png"
        Image.fromarray(render(play.episode, size, size)).save(path)
        return path


@dataclass
class _Source:
    """One play's :class:`~procompnav.study.user.AnswerSource`."""

    study: Study
    play: _Play

    def ask(self, question: Question, text: str, index: int) -> dict[str, Any]:
        return self.study.ask(self.play, question, text, index)

    def show_candidates(self, candidates: Sequence[Candidate]) -> None:
        self.study.show_candidates(self.play, candidates)


@dataclass
class _StepWatch:
    """A :class:`~procompnav.agents.base.StepObserver` that shows the live step count."""

    study: Study
    play: _Play

    def on_step(self, state: Any, action: Any, detections: Any) -> None:
        if self.play.abandoned or self.study.closed:  # the participant left: stop the agent at once
            raise StudyInterrupted("the participant left during the episode")
        self.study.on_step(self.play, int(state.step))


def _ground_truth_description(sim: Any, episode: Any, seed: int) -> str:
    """The target's description from the scene graph, for episodes without a text description."""
    try:
        sim.reset(episode, seed=seed)  # run_episode resets again with the same seed
        from procompnav.users.knowledge import OracleKnowledge

        return OracleKnowledge(sim.scene_graph, episode.goal.object_id).description()
    except (AttributeError, KeyError, DatasetError, ConfigError) as exc:
        logger.warning("no description of the target of %s: %s", episode.episode_id, exc)
        return ""

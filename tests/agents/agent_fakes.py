"""Small local stand-ins for the pool, explorer, simulator and models, to test agent strategies.

Candidates are described as "cabinet; attr1; attr2; ...": the proposer returns the attributes all
given descriptions share, the entailment model entails exactly the listed attributes ("attr~" is
entailed weakly, s = 0.92), the user knows the target's attribute list.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from procompnav.agents.base import EpisodeState
from procompnav.agents.dialogue import Dialogue
from procompnav.agents.models import Models, timed
from procompnav.agents.timing import Timer
from procompnav.config import Config
from procompnav.core.embodiment import Embodiment
from procompnav.core.types import Answer, Candidate, Question
from procompnav.sim.types import (
    Action,
    AgentPose,
    CameraIntrinsics,
    Episode,
    Goal,
    NavigationMeasures,
    Observation,
    TextGoal,
)

VOCAB = ["red", "blue", "wooden", "metal", "lamp on top", "plant nearby", "tall", "small"]


def attrs_of(description: str) -> list[str]:
    return [a.strip() for a in description.split(";")[1:] if a.strip()]


def describe(attrs: list[str]) -> str:
    return "; ".join(["cabinet", *attrs])


def _obs(step: int) -> Observation:
    return Observation(
        rgb=np.zeros((4, 4, 3), np.uint8),
        depth=np.zeros((4, 4), np.float32),
        pose=AgentPose(float(step), 0.0, 0.0),
        camera_to_world=np.eye(4),
        intrinsics=CameraIntrinsics.from_hfov(4, 4, 30.0),
        step=step,
    )


class FakeSim:
    embodiment = Embodiment()

    def __init__(self) -> None:
        self.step_count = 0
        self.stopped = False

    def reset(self, episode, seed=None):
        self.step_count = 0
        return _obs(0)

    def step(self, action):
        self.step_count += 1
        self.stopped = action == Action.STOP
        return _obs(self.step_count)

    def measure(self):
        return NavigationMeasures(
            1.0, False, 0.0, False, float(self.step_count), 1.0, self.step_count, self.stopped
        )


class FakePool:
    """Candidate ``k`` (1-based) appears at step ``appear[k-1]`` with ``attrs[k-1]``."""

    def __init__(self, attrs: list[list[str]], appear: list[int]) -> None:
        self.attrs, self.appear = attrs, appear
        self._ids: list[int] = []
        self.builds = 0

    def update(self, obs, detections):
        new = [k + 1 for k, t in enumerate(self.appear) if t == obs.step]
        self._ids.extend(new)
        return new

    def __len__(self):
        return len(self._ids)

    @property
    def ids(self):
        return sorted(self._ids)

    def mature_count(self, step=None):
        return len(self._ids)

    def get(self, cid):
        return SimpleNamespace(
            id=cid,
            points=np.full((1, 3), float(cid)),
            views=[],
            first_seen_step=self.appear[cid - 1],
            collage=None,
            description=describe(self.attrs[cid - 1]),
            detections=1,
            centroid=np.full(3, float(cid)),
        )

    def build_candidates(self, captioner, text_embedder, image_embedder, ids=None):
        self.builds += 1
        out = []
        for cid in self.ids if ids is None else ids:
            a = self.attrs[cid - 1]
            emb = np.array([1.0 if v in a else 0.0 for v in VOCAB]) + 1e-3
            out.append(Candidate(cid, describe(a), text_embedding=emb, image_embedding=emb))
        return out

    def stats(self):
        return {}


class FakeExplorer:
    """Moves forward for ``frontier_steps`` explore calls, then reports exhaustion (None)."""

    def __init__(self, frontier_steps: int = 10_000, approach_steps: int = 2) -> None:
        self.frontier_steps, self.approach_steps = frontier_steps, approach_steps
        self.explored = 0
        self.approached = 0
        self.targets: list[float] = []

    def observe(self, obs, last_action=None):
        self.last_action = last_action

    def explore(self):
        self.explored += 1
        return Action.MOVE_FORWARD if self.explored <= self.frontier_steps else None

    def approach(self, points):
        self.targets.append(float(points[0, 0]))
        self.approached += 1
        return Action.STOP if self.approached > self.approach_steps else Action.MOVE_FORWARD


class FakeDetector:
    def detect(self, obs, category):
        return []


class FakeProposer:
    def propose(self, descriptions, category, exclude):
        sets = [{a.rstrip("~") for a in attrs_of(d)} for d in descriptions]
        shared = set.intersection(*sets) if sets else set()
        return [a for a in VOCAB if a in shared and a not in exclude]


class FakeEntailment:
    def logits(self, premises, hypotheses):
        out = []
        for p, h in zip(premises, hypotheses, strict=True):
            attr = h.split("the attribute ", 1)[-1].strip()
            have = attrs_of(p)
            if attr in have:
                out.append([5.0, 0.0, -5.0])
            elif attr + "~" in have:  # "attr~": weakly supported, s = sigmoid(2.44) = 0.92 >= tau
                out.append([2.44, 0.0, -5.0])
            else:
                out.append([-5.0, 0.0, 5.0])
        return np.array(out)


class FakeReasoner:
    """Scores by the share of fact attributes a description has (facts: '; '-joined attributes)."""

    def score(self, description, facts, category):
        known = [f.strip() for f in facts.split(";") if f.strip()]
        if not known:
            return -1.0
        have = attrs_of(description)
        return 10.0 * sum(f in have for f in known) / len(known)

    def question(self, description, facts, category):
        return f"What else can you tell me about the {category}?"

    def update_facts(self, facts, question, answer, category):
        return "; ".join(x for x in (facts, answer) if x)


class FakeVerifier:
    def __init__(self, target_attrs):
        self.target = set(target_attrs)

    def verify(self, goal, description, category):
        return set(attrs_of(description)) == self.target


class FakeUser:
    """Knows the target's attributes; open answers reveal them one by one."""

    def __init__(self, target_attrs: list[str], fail: bool = False) -> None:
        self.target, self.fail, self.told = target_attrs, fail, 0

    def answer(self, q: Question) -> Answer:
        if self.fail:
            return Answer(text="", error="server down")
        if q.kind == "yes_no":
            v = q.attribute in self.target
            return Answer("Yes" if v else "No", v, 1)
        a = self.target[self.told % len(self.target)]
        self.told += 1
        return Answer(a, None, len(a.split()))


def models(target_attrs) -> Models:
    return Models(
        detector=FakeDetector(),
        proposer=FakeProposer(),
        entailment=FakeEntailment(),
        reasoner=FakeReasoner(),
        verifier=FakeVerifier(target_attrs),
    )


def make_state(
    cfg: Config,
    pool: FakePool,
    target_attrs,
    *,
    explorer=None,
    user=None,
    max_steps=60,
    text_goal: str | None = None,
) -> EpisodeState:
    goal = Goal(1, (0.0, 0.0, 0.0), ((0.0, 0.0),))
    ep = Episode(
        "ep",
        "scene",
        "cabinet",
        goal,
        (0.0, 0.0),
        0.0,
        max_steps=max_steps,
        text_goal=TextGoal(text_goal, "") if text_goal else None,
    )
    timer = Timer()
    sim = FakeSim()
    box: list[EpisodeState] = []
    dialogue = Dialogue(user or FakeUser(target_attrs), timer, step=lambda: box[0].step if box else 0)
    state = EpisodeState(
        cfg=cfg,
        episode=ep,
        simulator=sim,
        models=timed(models(target_attrs), timer),
        dialogue=dialogue,
        explorer=explorer or FakeExplorer(),
        pool=pool,
        timer=timer,
        obs=sim.reset(ep),
    )
    box.append(state)
    return state


def small_prochouse(cache_dir, cfg: Config, n: int, max_steps: int, split: str = "val_seen"):
    """``n`` generated ProcHouse episodes cut to ``max_steps``, their simulator and the offline models."""
    import dataclasses

    from procompnav.agents.models import build_models
    from procompnav.sim.datasets import load_dataset
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator

    ds = load_dataset(f"prochouse:{split}?n={n}", cache_dir=cache_dir)
    sim = ProcHouseSimulator(cfg.sim, scenes_dir=ds.scenes_dir)
    episodes = [dataclasses.replace(ep, max_steps=max_steps) for ep in ds.episodes]
    return episodes, sim, build_models(cfg)

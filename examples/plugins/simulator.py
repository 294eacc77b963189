"""A new simulator: ProcHouse with a noisy depth sensor, and the dataset kind that plays in it.

A dataset names its simulator (``Dataset.simulator``): a name of ``plugins.SIMULATORS`` or a
``"module:factory"`` called in the worker as ``factory(sim_cfg, dataset)``. This one wraps the
ProcHouse simulator; a simulator of your own implements :class:`procompnav.sim.types.Simulator`
(``reset``, ``step``, ``measure``). The loader :func:`noisy_prochouse` reads ProcHouse splits and
names this simulator, so ``--dataset examples.plugins.simulator:noisy_prochouse:val_seen?n=2``
plays them with the noisy depth.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from procompnav.sim.datasets import Dataset, load_prochouse
from procompnav.sim.prochouse.simulator import ProcHouseSimulator
from procompnav.sim.types import Action, Episode, NavigationMeasures, Observation

#: relative standard deviation of the depth noise (a structured-light sensor's ~1 % at 2 m)
DEPTH_NOISE = 0.01


class NoisyDepthSimulator:
    """ProcHouse whose depth frames carry seeded multiplicative Gaussian noise."""

    def __init__(self, inner: ProcHouseSimulator, noise: float = DEPTH_NOISE) -> None:
        self.inner = inner
        self.noise = noise
        self.rng = np.random.default_rng(0)

    def _noisy(self, obs: Observation) -> Observation:
        depth = obs.depth * (1.0 + self.noise * self.rng.standard_normal(obs.depth.shape))
        return dataclasses.replace(obs, depth=np.where(obs.depth > 0, depth, 0.0).astype(np.float32))

    def reset(self, episode: Episode, seed: int | None = None) -> Observation:
        self.rng = np.random.default_rng(seed)
        return self._noisy(self.inner.reset(episode, seed))

    def step(self, action: Action) -> Observation:
        return self._noisy(self.inner.step(action))

    def measure(self) -> NavigationMeasures:
        return self.inner.measure()

    def __getattr__(self, name: str) -> Any:
        # scene_graph (the oracle user), render_target_image, close, ...: ProcHouse's own
        return getattr(self.inner, name)


def build(config: Any, dataset: Dataset) -> NoisyDepthSimulator:
    """The simulator factory: ``config`` is the ``sim`` section."""
    return NoisyDepthSimulator(ProcHouseSimulator(config, scenes_dir=dataset.scenes_dir))


def noisy_prochouse(rest: str, **kwargs: Any) -> Dataset:
    """A dataset kind: the ProcHouse split ``rest``, played by :class:`NoisyDepthSimulator`."""
    dataset = load_prochouse(rest, **kwargs)
    dataset.simulator = f"{__name__}:build"
    return dataset

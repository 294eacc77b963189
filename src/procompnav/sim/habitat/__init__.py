"""The habitat-sim adapter and the ``coin:`` / ``textnav:`` datasets of the paper configuration.

The ``coin`` and ``textnav`` dataset kinds and the ``habitat`` simulator are entries of the
plug-in tables in :mod:`procompnav.plugins` (nothing is registered on import); habitat-sim
itself is imported only when a :class:`HabitatSimulator` is built.
"""

from procompnav.sim.habitat.adapter import HABITAT_INSTALL_HINT, HabitatSimulator, target_camera
from procompnav.sim.habitat.config import HabitatConfig
from procompnav.sim.habitat.datasets import SCENES_DIR_ENV, SPLITS, load_habitat_dataset

__all__ = [
    "HABITAT_INSTALL_HINT",
    "SCENES_DIR_ENV",
    "SPLITS",
    "HabitatConfig",
    "HabitatSimulator",
    "load_habitat_dataset",
    "target_camera",
]

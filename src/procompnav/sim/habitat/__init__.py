"""The habitat-sim adapter and the ``coin:`` / ``textnav:`` datasets of the paper configuration.

Importing this package registers the ``coin`` and ``textnav`` dataset kinds with
:mod:`procompnav.sim.datasets`; habitat-sim itself is imported only when a
:class:`HabitatSimulator` is built.
"""

from procompnav.sim.habitat.adapter import HABITAT_INSTALL_HINT, HabitatSimulator, target_camera
from procompnav.sim.habitat.config import HabitatConfig
from procompnav.sim.habitat.datasets import SCENES_DIR_ENV, SPLITS, load_habitat_dataset, register

__all__ = [
    "HABITAT_INSTALL_HINT",
    "SCENES_DIR_ENV",
    "SPLITS",
    "HabitatConfig",
    "HabitatSimulator",
    "load_habitat_dataset",
    "register",
    "target_camera",
]

register()

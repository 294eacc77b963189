"""Moved to :mod:`procompnav.users.vlm` (every user lives in ``procompnav.users``); this alias warns."""

import warnings

from procompnav.users.vlm import TARGET_IMAGE_SIZE, TextUser, VLMUser

__all__ = ["TARGET_IMAGE_SIZE", "TextUser", "VLMUser"]

warnings.warn(
    "procompnav.backends.remote.user moved to procompnav.users.vlm; import from there",
    DeprecationWarning,
    stacklevel=2,
)

"""Moved to :mod:`procompnav.users.knowledge` (every user lives in ``procompnav.users``); this alias warns."""

import warnings

from procompnav.users.knowledge import FILLER_SENTENCES, OracleKnowledge, PerceptionErrors

__all__ = ["FILLER_SENTENCES", "OracleKnowledge", "PerceptionErrors"]

warnings.warn(
    "procompnav.backends.offline.oracle moved to procompnav.users.knowledge; import from there",
    DeprecationWarning,
    stacklevel=2,
)

"""ProCompNav: proactive instance navigation with comparative judgment for ambiguous user queries."""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]

"""Configuration of Recursive Comparative Judgment (paper Sec. 4.3, App. F-G, Table 3)."""

from __future__ import annotations

from dataclasses import dataclass

from procompnav.cfg import check_range

__all__ = ["RCJConfig"]


@dataclass(frozen=True)
class RCJConfig:
    """Recursive Comparative Judgment settings. Owner: core. Extend with validated, cited fields."""

    tau: float = 0.9  # refinement and pre-pruning threshold (paper Sec. 4.3.3, App. F: 0.9)
    question_budget: int = 4  # questions per episode (paper Sec. 5.1, following CoIN-Bench)

    def __post_init__(self) -> None:
        check_range("rcj.tau", self.tau, 0.0, 1.0)
        check_range("rcj.question_budget", self.question_budget, 0, 100)

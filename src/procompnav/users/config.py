"""Configuration of the user (simulator) that answers the agent's questions (paper Sec. 3, 5.1)."""

from __future__ import annotations

from dataclasses import dataclass

from procompnav import plugins
from procompnav.cfg import check_range, ranged, validate
from procompnav.errors import ConfigError

__all__ = ["USER_KINDS", "UserConfig"]

# "oracle": answers from the scene graph's ground truth (embedded world default); "vlm": an MLLM that
# looks at the rendered target image (paper Sec. 5.1, authors' code §4.1); "human": a person at a terminal;
# "llm": a text LLM that reads the target's ground-truth description instead of seeing its image
# (the names of the plug-in table procompnav.plugins.USERS; user.kind also takes "package.module:name")
USER_KINDS = tuple(plugins.USERS)


@dataclass(frozen=True)
class UserConfig:
    """The user who knows the target (owner: ``procompnav.users``)."""

    # one of USER_KINDS or your own "package.module:factory" (docs/extending.md)
    kind: str = "oracle"
    # probability that the oracle flips a yes/no answer (robustness studies; 0 = truthful user)
    error_rate: float = ranged(0.0, 0.0, 1.0)
    # mixed with the episode seed, so one run's users are reproducible and independent of the agent
    seed: int = ranged(0, 0)
    # authors' code §4.2: the user simulator's target image is rendered at 1024 x 1024
    target_image_width: int = ranged(1024, 16, 8192)
    target_image_height: int = ranged(1024, 16, 8192)
    # human user: show the paths of the candidates' collages (needs agent.write_collages)
    show_collages: bool = True
    # human user: how many unparsable replies to a yes/no question before giving up (error answer)
    max_reasks: int = ranged(5, 0, 1000)
    # oracle as a VLM looking at the target: probability of misjudging a colour (realistic profile:
    # MME colour, docs/models.md)
    color_error_rate: float = 0.0
    # ... a material, shape or size
    attribute_error_rate: float = 0.0
    # ... whether a nearby object is there (MME existence)
    existence_error_rate: float = 0.0
    # ... a nearby object's relation (MME position)
    relation_error_rate: float = 0.0
    # the four error rates above are multiplied by this for small objects
    small_object_factor: float = ranged(1.0, 0.0, 100.0)
    # oracle user: open answers of about this many tokens, the asked facts then the target's
    # salient facts as a VLM describes it (paper Table 1: RL/NQ ≈ 91-140); 0 = one exact sentence
    open_answer_tokens: int = ranged(0, 0, 4096)
    # oracle user: say "Yes." / "No." (2 tokens, authors' code §4.3: ≈2 tokens per VLM answer) instead of "Yes"
    yes_no_punctuated: bool = False

    def __post_init__(self) -> None:
        plugins.check("user", self.kind, "user.kind")
        validate(self, "user")
        for name in (
            "color_error_rate",
            "attribute_error_rate",
            "existence_error_rate",
            "relation_error_rate",
        ):
            check_range(f"user.{name}", getattr(self, name), 0.0, 1.0)
        if not isinstance(self.yes_no_punctuated, bool):
            raise ConfigError(f"user.yes_no_punctuated must be true or false, got {self.yes_no_punctuated!r}")
        for name in ("seed", "target_image_width", "target_image_height", "max_reasks", "open_answer_tokens"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"user.{name} must be an integer, got {value!r}")
        if not isinstance(self.show_collages, bool):
            raise ConfigError(f"user.show_collages must be true or false, got {self.show_collages!r}")

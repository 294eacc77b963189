"""Users who know the target: the ground-truth oracle, a VLM, a human, a text LLM.

The VLM looks at the target image; the text LLM reads the target's ground-truth description.

:func:`make_user` builds the one named by ``user.kind`` for an episode, through the plug-in table
:data:`procompnav.plugins.USERS` (a name, or ``"package.module:factory"`` of your own).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from procompnav import plugins
from procompnav.errors import ConfigError
from procompnav.sim.types import Episode
from procompnav.users.config import USER_KINDS, UserConfig
from procompnav.users.human import HumanUser
from procompnav.users.oracle import OracleUser
from procompnav.users.tokens import count_tokens

__all__ = [
    "USER_KINDS",
    "HumanUser",
    "OracleUser",
    "UserConfig",
    "build_human_user",
    "build_llm_user",
    "build_oracle_user",
    "build_vlm_user",
    "count_tokens",
    "make_user",
]


def make_user(
    cfg: UserConfig,
    episode: Episode,
    simulator: Any,
    *,
    models: Any = None,
    rng: np.random.Generator | None = None,
    client: Any = None,
) -> Any:
    """Build the user of ``episode`` named by ``cfg.kind``, through the plug-in table ``plugins.USERS``.

    ``cfg.kind`` is a name of the table or a ``"package.module:factory"`` of your own; the factory
    is imported here (in the process that runs the episode) and called with these arguments.

    Args:
        cfg: the ``user`` config section.
        episode: the episode (its goal's ``object_id`` is the target).
        simulator: the reset simulator; the oracle reads its ``scene_graph``, the VLM user renders
            the target image with its ``render_target_image`` (lazily, at the first question), the
            text user reads the target's description from the ``scene_graph`` (else the episode's
            ``instruction``).
        models: the run's ``Models`` (``procompnav.backends.factory``); its ``user_client`` serves the VLM and text users.
        rng: generator of the oracle's answer flips (default: seeded from ``cfg.seed``).
        client: a chat client for the VLM or text user (overrides ``models.user_client``).

    Raises:
        ConfigError: the simulator or models cannot support the requested kind.
        UnknownPlugin: an unknown kind; PluginImportError: a factory that does not import.
    """
    factory = plugins.load("user", cfg.kind)
    return factory(cfg, episode, simulator, models=models, rng=rng, client=client)


def build_oracle_user(
    ucfg: UserConfig, episode: Episode, simulator: Any, *, rng: np.random.Generator | None = None, **_: Any
) -> OracleUser:
    """``user.kind=oracle``: answers from the scene graph's ground truth (see :func:`make_user`)."""
    scene = getattr(simulator, "scene_graph", None)
    if scene is None:
        raise ConfigError(
            "user.kind=oracle needs a simulator with a scene graph (ProcHouse); "
            "use user.kind=vlm or user.kind=human with other simulators"
        )
    from procompnav.users.knowledge import OracleKnowledge, PerceptionErrors

    knowledge = OracleKnowledge(scene, episode.goal.object_id)
    gen = rng if rng is not None else np.random.default_rng(ucfg.seed)
    perception = PerceptionErrors(
        color=ucfg.color_error_rate,
        attribute=ucfg.attribute_error_rate,
        existence=ucfg.existence_error_rate,
        relation=ucfg.relation_error_rate,
        small_factor=ucfg.small_object_factor,
    )
    vlm_like = not perception.off or ucfg.open_answer_tokens > 0
    return OracleUser(
        knowledge,
        gen,
        error_rate=ucfg.error_rate,
        perception=perception if vlm_like else None,
        open_answer_tokens=ucfg.open_answer_tokens,
        yes_no_punctuated=ucfg.yes_no_punctuated,
    )


def build_human_user(ucfg: UserConfig, episode: Episode, simulator: Any, **_: Any) -> HumanUser:
    """``user.kind=human``: a person at a terminal (see :func:`make_user`)."""
    return HumanUser(show_collages=ucfg.show_collages, max_reasks=ucfg.max_reasks)


def _chat(ucfg: UserConfig, models: Any, client: Any) -> Any:
    chat = client if client is not None else getattr(models, "user_client", None)
    if chat is None:
        raise ConfigError(
            f"user.kind={ucfg.kind} needs a chat client for the user simulator: configure the "
            f"{'VLM' if ucfg.kind == 'vlm' else 'LLM'} endpoint in the models section "
            "(models.remote) or pass client=..."
        )
    return chat


def build_llm_user(
    ucfg: UserConfig, episode: Episode, simulator: Any, *, models: Any = None, client: Any = None, **_: Any
) -> Any:
    """``user.kind=llm``: a text LLM reading the target's ground-truth description (see :func:`make_user`)."""
    chat = _chat(ucfg, models, client)
    from procompnav.users.vlm import TextUser

    return TextUser(chat, _target_description(episode, simulator))


def build_vlm_user(
    ucfg: UserConfig, episode: Episode, simulator: Any, *, models: Any = None, client: Any = None, **_: Any
) -> Any:
    """``user.kind=vlm``: an MLLM that sees only the target image (paper Sec. 5.1, authors' code §4.1)."""
    chat = _chat(ucfg, models, client)
    render = getattr(simulator, "render_target_image", None)
    if not callable(render):
        raise ConfigError(
            f"user.kind=vlm needs a simulator that renders target images; {type(simulator).__name__} does not"
        )
    from procompnav.users.vlm import VLMUser

    width, height = ucfg.target_image_width, ucfg.target_image_height
    return VLMUser(chat, lambda: render(episode, width, height))


def _target_description(episode: Episode, simulator: Any) -> str:
    """The target's ground truth as text: the scene graph's facts, else the episode's instruction."""
    scene = getattr(simulator, "scene_graph", None)
    if scene is not None:
        from procompnav.users.knowledge import OracleKnowledge

        return OracleKnowledge(scene, episode.goal.object_id).description()
    if episode.instruction:
        return episode.instruction
    raise ConfigError(
        "user.kind=llm needs the target's description: a simulator with a scene graph (ProcHouse) "
        "or episodes with an 'instruction'; use user.kind=vlm with other simulators"
    )

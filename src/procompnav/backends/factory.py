"""Build the model behind each seam from :class:`~procompnav.backends.config.ModelsConfig`, lazily.

A seam's name resolves through the plain table :data:`~procompnav.backends.config.IMPLEMENTATIONS`
to a ``"module:Class"`` string, or is such a string itself (your own model). The class is imported
only then, so the base install never imports torch or httpx. Built-in classes get their settings
from the config (the offline ones their seed, noise and settings; the remote ones a chat client
on ``remote.llm``; the in-process ones the settings their seam holds, ``models.<seam>.*``). A
class of your own is built with ``Class.from_models_config(cfg, seed)`` if it defines that
classmethod, else with ``Class()``.

Example:
    >>> from procompnav.backends import ModelsConfig, make_entailment
    >>> model = make_entailment(ModelsConfig())
    >>> type(model).__name__
    'FactEntailmentModel'
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from procompnav import plugins
from procompnav.backends.config import IMPLEMENTATIONS, SEAMS, ModelsConfig
from procompnav.backends.protocols import (
    AttributeProposer,
    Captioner,
    CategoryVerifier,
    Detector,
    EntailmentModel,
    ImageEmbedder,
    MatchingReasoner,
    SceneAware,
    TextEmbedder,
    TextGoalVerifier,
    ValueScorer,
)
from procompnav.errors import ConfigError, UnknownPlugin
from procompnav.sim.scenegraph import SceneGraph

__all__ = [
    "Models",
    "load_class",
    "make_captioner",
    "make_category_verifier",
    "make_detector",
    "make_entailment",
    "make_image_embedder",
    "make_models",
    "make_proposer",
    "make_reasoner",
    "make_text_embedder",
    "make_value_scorer",
    "make_verifier",
    "resolve",
    "set_scene_all",
]

logger = logging.getLogger(__name__)

Seed = int | np.random.Generator | None


def to_seed(seed: Seed, default: int = 0) -> int:
    """An integer seed from an int, a generator (one draw) or ``None`` (``default``)."""
    if seed is None:
        return int(default)
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(0, 2**31 - 1))
    return int(seed)


def resolve(seam: str, name: str) -> str:
    """The ``"module:Class"`` path of ``name`` for ``seam`` (a path is returned as it is).

    Raises:
        UnknownPlugin: an unknown seam, or a name that is neither listed nor a class path.
    """
    if seam not in IMPLEMENTATIONS:
        raise UnknownPlugin(table="model seam", name=seam, known=list(SEAMS))
    return plugins.resolve(f"models.{seam}", name)


def load_class(path: str, seam: str | None = None) -> type:
    """Import ``"package.module:Class"`` and return the class (``seam`` names it in errors).

    Raises:
        DependencyNotInstalled: the module (or a package it needs) is not installed; the message
            says which extra to install.
        UnknownPlugin: the path is malformed.
        PluginImportError: the module does not import or has no such attribute.
        ConfigError: the object is not a class.
    """
    obj = plugins.load_path(path, f"models.{seam}" if seam else "model")
    if not isinstance(obj, type):
        raise ConfigError(f"{path!r} is not a class")
    return obj


def _chat_client(endpoint: Any) -> Any:
    from procompnav.backends.remote.chat import ChatClient

    return ChatClient(endpoint)


def _offline_kwargs(seam: str, cfg: ModelsConfig, seed: int) -> dict[str, Any]:
    n, o = cfg.noise, cfg.offline
    table: dict[str, dict[str, Any]] = {
        "detector": dict(
            seed=seed,
            min_area_frac=o.detector_min_area_frac,
            max_range_m=o.detector_max_range_m,
            min_component_px=o.detector_min_component_px,
            miss_rate=n.detector_miss_rate,
            false_positive_rate=n.detector_false_positive_rate,
            partial_rate=n.detector_partial_rate,
            lookalike_rate=n.detector_lookalike_rate,
            small_miss_rate=n.detector_small_miss_rate,
        ),
        "captioner": dict(
            seed=seed,
            attributes=o.caption_attributes,
            min_visible_px=o.caption_min_visible_px,
            omit_rate=n.caption_omit_rate,
            hallucination_rate=n.caption_hallucination_rate,
            color_confusion_rate=n.caption_color_confusion_rate,
            color_omit_rate=n.caption_color_omit_rate,
            paraphrase_rate=n.caption_paraphrase_rate,
            attribute_error_rate=n.caption_attribute_error_rate,
            relation_error_rate=n.caption_relation_error_rate,
        ),
        "proposer": dict(max_attributes=o.proposer_max_attributes),
        "entailment": dict(
            seed=seed,
            margin=o.entailment_margin,
            flip_rate=n.entailment_flip_rate,
            logit_noise=n.entailment_logit_noise,
            graded=n.entailment_graded,
            error_rate=n.entailment_error_rate,
            paraphrase_error_rate=n.entailment_paraphrase_error_rate,
            paraphrase_aware=o.paraphrase_aware,
        ),
        "reasoner": dict(seed=seed, score_noise=n.reasoner_score_noise, paraphrase_aware=o.paraphrase_aware),
        "verifier": dict(
            seed=seed,
            min_overlap=o.verifier_min_overlap,
            false_accept_rate=n.verifier_false_accept_rate,
            false_reject_rate=n.verifier_false_reject_rate,
        ),
        "category_verifier": dict(
            seed=seed,
            false_accept_rate=o.category_false_accept_rate,
            false_reject_rate=o.category_false_reject_rate,
            lookalike_accept_rate=o.category_lookalike_accept_rate,
        ),
    }
    return table.get(seam, {})


def _build(seam: str, cfg: ModelsConfig, seed: Seed) -> Any:
    name = cfg.implementation(seam)
    path = resolve(seam, name)
    if not path:
        return None
    cls = load_class(path, seam)
    s = to_seed(seed, cfg.seed)
    if ":" in name:  # the user's own class
        factory = getattr(cls, "from_models_config", None)
        return factory(cfg, s) if callable(factory) else cls()
    r = cfg.remote
    settings = getattr(cfg, seam)  # the chosen implementation's own settings
    builders: dict[str, Callable[[], Any]] = {
        "ground_truth": lambda: cls(**_offline_kwargs(seam, cfg, s)),
        "scene_graph": lambda: cls(**_offline_kwargs(seam, cfg, s)),
        "offline": lambda: cls(**_offline_kwargs(seam, cfg, s)),
        "hashing": lambda: cls(dim=cfg.offline.hashing_dim, seed=s),
        "wordllama": lambda: cls(dim=cfg.offline.wordllama_dim),
        "color_layout": lambda: cls(grid=cfg.offline.image_grid),
        "zero_shot": lambda: cls(settings),
        "vlm": lambda: cls(_chat_client(r.vlm or r.llm)),
        "llm": lambda: cls(_chat_client(r.llm)),
        "nli": lambda: cls(settings),
        "minilm": lambda: cls(settings),
        "dinov2": lambda: cls(settings),
        "itm": lambda: cls(settings),
        # CLIP: its own model id; prompt, device and dtype as the ITM scorer's
        "clip": lambda: cls(settings.value_scorer_config()),
    }
    # seam-specific settings of a shared name: the proposer's prompt options (authors' code §1.6)
    if (seam, name) == ("proposer", "llm"):
        builders["llm"] = lambda: cls(_chat_client(r.llm), settings)
    model = builders[name]()
    logger.debug("models.%s = %s (%s)", seam, name, path)
    return model


def make_detector(cfg: ModelsConfig, seed: Seed = None) -> Detector:
    """The detector of ``cfg.detector`` (seed default: ``cfg.seed``; a Generator gives one draw)."""
    return _build("detector", cfg, seed)  # type: ignore[no-any-return]


def make_captioner(cfg: ModelsConfig, seed: Seed = None) -> Captioner:
    """The multi-view captioner of ``cfg.captioner``."""
    return _build("captioner", cfg, seed)  # type: ignore[no-any-return]


def make_proposer(cfg: ModelsConfig, seed: Seed = None) -> AttributeProposer:
    """The attribute proposer of ``cfg.proposer``."""
    return _build("proposer", cfg, seed)  # type: ignore[no-any-return]


def make_entailment(cfg: ModelsConfig, seed: Seed = None) -> EntailmentModel:
    """The entailment (NLI) model of ``cfg.entailment``."""
    return _build("entailment", cfg, seed)  # type: ignore[no-any-return]


def make_text_embedder(cfg: ModelsConfig, seed: Seed = None) -> TextEmbedder:
    """The text embedder of ``cfg.text_embedder``."""
    return _build("text_embedder", cfg, seed)  # type: ignore[no-any-return]


def make_image_embedder(cfg: ModelsConfig, seed: Seed = None) -> ImageEmbedder:
    """The image embedder of ``cfg.image_embedder``."""
    return _build("image_embedder", cfg, seed)  # type: ignore[no-any-return]


def make_value_scorer(cfg: ModelsConfig, seed: Seed = None) -> ValueScorer | None:
    """The value-map scorer of ``cfg.value_scorer``; ``None`` for ``"none"``."""
    return _build("value_scorer", cfg, seed)  # type: ignore[no-any-return]


def make_reasoner(cfg: ModelsConfig, seed: Seed = None) -> MatchingReasoner:
    """The matching reasoner of ``cfg.reasoner`` (AIUTA-style and pooled baselines)."""
    return _build("reasoner", cfg, seed)  # type: ignore[no-any-return]


def make_verifier(cfg: ModelsConfig, seed: Seed = None) -> TextGoalVerifier:
    """The TextNav text-goal verifier of ``cfg.verifier``."""
    return _build("verifier", cfg, seed)  # type: ignore[no-any-return]


def make_category_verifier(cfg: ModelsConfig, seed: Seed = None) -> CategoryVerifier:
    """The pool candidate category check of ``cfg.category_verifier``."""
    return _build("category_verifier", cfg, seed)  # type: ignore[no-any-return]


@dataclass(frozen=True, eq=False)
class Models:
    """The run's model back-ends, one per seam, as built by :func:`make_models` (the one container).

    ``None`` where a seam was not built (no agent of the run needs it). ``agents.models``
    builds it for a run (:func:`procompnav.agents.models.build_models`, which adds the user's chat
    client) and wraps its members in timers for an episode (:func:`procompnav.agents.models.timed`).

    Attributes:
        detector: ``Detector``.
        captioner: ``Captioner`` (multi-view description d_i).
        proposer: ``AttributeProposer`` (shared-property extraction, paper App. J).
        entailment: ``EntailmentModel`` (NLI, paper App. C).
        text_embedder, image_embedder: for S(i, j) and diverse view selection.
        value_scorer: ``ValueScorer`` for the frontier value map (VLFM).
        reasoner: ``MatchingReasoner`` of the independent-matching baselines.
        verifier: ``TextGoalVerifier`` (TextNav, paper App. D).
        category_verifier: ``CategoryVerifier`` (optional pool candidate check, not in the paper).
        user_client: the chat client of the VLM or text-LLM user, when the run has one.
    """

    # typed Any: an episode's copy holds timing wrappers (agents.timing.Timed) in place of the
    # models, and each agent reads only the seams its config built (the Protocols are above)
    detector: Any = None
    captioner: Any = None
    proposer: Any = None
    entailment: Any = None
    text_embedder: Any = None
    image_embedder: Any = None
    value_scorer: Any = None
    reasoner: Any = None
    verifier: Any = None
    category_verifier: Any = None
    user_client: Any = None

    def all(self) -> list[object]:
        """Every model that was built, seam by seam (the user's chat client is no seam)."""
        return [m for m in (getattr(self, s) for s in SEAMS) if m is not None]

    def members(self) -> list[object]:
        """The distinct back-end objects, the user's chat client included (one may fill several seams).

        A wrapper that exposes ``wrapped`` (``agents.timing.Timed``) counts as the object it wraps.
        """
        seen: dict[int, object] = {}
        for name in (*SEAMS, "user_client"):
            obj = getattr(self, name)
            if isinstance(getattr(type(obj), "wrapped", None), property):
                obj = obj.wrapped
            if obj is not None:
                seen.setdefault(id(obj), obj)
        return list(seen.values())

    def set_scene(self, scene: SceneGraph) -> int:
        """Forward ``scene`` to the scene-aware members, each once; returns how many took it."""
        return set_scene_all(self.members(), scene)


def make_models(cfg: ModelsConfig, seed: Seed = None, seams: Iterable[str] | None = None) -> Models:
    """Build every seam's model (or only ``seams``; the others are ``None``)."""
    wanted = set(SEAMS if seams is None else seams)
    unknown = wanted - set(SEAMS)
    if unknown:
        raise ConfigError(f"unknown model seams {sorted(unknown)}; seams: {list(SEAMS)}")
    s = to_seed(seed, cfg.seed)
    return Models(**{seam: (_build(seam, cfg, s) if seam in wanted else None) for seam in SEAMS})


def set_scene_all(objects: Iterable[object], scene: SceneGraph) -> int:
    """Call ``set_scene(scene)`` on every object that is :class:`SceneAware`; returns how many.

    The runner calls this at every episode start in a world with a scene graph, so the offline
    stand-ins read the right ground truth; real models do not implement ``set_scene`` and are skipped.
    """
    count = 0
    seen: set[int] = set()
    for obj in objects:
        if obj is None or id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, SceneAware):
            obj.set_scene(scene)
            count += 1
    return count

"""Configuration: which model back-end fills each seam, and their settings.

Each seam (``models.detector``, ``models.entailment``, ...) is a variant (:func:`procompnav.cfg.variant`):
a short name from :data:`IMPLEMENTATIONS` (``"offline"``, ``"llm"``, ``"nli"``, ...) or any
``"my.module:MyClass"`` string, which plugs in your own model (see
:mod:`procompnav.backends.factory`). The settings of an implementation come with it and exist only
when it is chosen: ``models.entailment: nli`` holds the NLI model's settings
(``--set models.entailment=nli --set models.entailment.batch_size=8``); with
``models.entailment: offline`` there is no ``models.entailment.batch_size``. The default is the
embedded world's offline stand-ins (their settings in ``models.offline`` and ``models.noise``); the
paper configuration (Sec. 5.1) is ``zero_shot`` / ``vlm`` / ``llm`` / ``nli`` / ``minilm`` /
``dinov2`` / ``itm``, with the chat servers in :class:`RemoteSettings`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from procompnav import plugins
from procompnav.backends.hf.config import (
    ClipScorerConfig,
    DetectorConfig,
    ImageEmbedderConfig,
    NLIConfig,
    TextEmbedderConfig,
    ValueScorerConfig,
)
from procompnav.backends.remote.config import ChatEndpointConfig, ProposerOptions
from procompnav.cfg import check_choice, check_range, one_of, positive, ranged, validate, variant
from procompnav.errors import ConfigError
from procompnav.plugins import MODELS

__all__ = [
    "IMPLEMENTATIONS",
    "SEAMS",
    "ModelsConfig",
    "OfflineNoise",
    "OfflineSettings",
    "PluginModel",
    "RemoteSettings",
    "SEAM_VARIANTS",
]

#: seam → name → "module:Class": the ``models.<seam>`` tables of :mod:`procompnav.plugins`.
IMPLEMENTATIONS: dict[str, dict[str, str]] = MODELS
SEAMS: tuple[str, ...] = tuple(IMPLEMENTATIONS)

_OWN_SLOTS = ("color", "shape", "material", "size", "room")


def check_implementation(seam: str, value: str) -> None:
    """Accept a name of :data:`IMPLEMENTATIONS` for ``seam`` or a ``"package.module:Class"`` path.

    Raises:
        UnknownPlugin: neither (a :class:`~procompnav.errors.ConfigError`).
    """
    plugins.check(f"models.{seam}", value, f"models.{seam}")


# --- the implementations without settings of their own: a name and nothing else ---------------
# (the offline ones read models.offline and models.noise; the served ones models.remote.llm/.vlm)


@dataclass(frozen=True)
class GroundTruthDetector:
    """``models.detector = "ground_truth"``: the embedded world's detector (settings in ``models.offline``, ``models.noise``)."""

    name: ClassVar[str] = "ground_truth"


@dataclass(frozen=True)
class SceneGraphCaptioner:
    """``models.captioner = "scene_graph"``: descriptions from the scene graph (settings in ``models.offline``, ``models.noise``)."""

    name: ClassVar[str] = "scene_graph"


@dataclass(frozen=True)
class Offline:
    """``models.<seam> = "offline"``: the embedded world's stand-in (settings in ``models.offline``, ``models.noise``)."""

    name: ClassVar[str] = "offline"


@dataclass(frozen=True)
class ServedLLM:
    """``models.<seam> = "llm"``: the text LLM served at ``models.remote.llm``."""

    name: ClassVar[str] = "llm"


@dataclass(frozen=True)
class ServedVLM:
    """``models.<seam> = "vlm"``: the MLLM served at ``models.remote.vlm`` (else ``models.remote.llm``)."""

    name: ClassVar[str] = "vlm"


@dataclass(frozen=True)
class HashingEmbedder:
    """``models.text_embedder = "hashing"``: hashed text features (``models.offline.hashing_dim``)."""

    name: ClassVar[str] = "hashing"


@dataclass(frozen=True)
class WordLlamaEmbedder:
    """``models.text_embedder = "wordllama"``: WordLlama from its wheel (``models.offline.wordllama_dim``)."""

    name: ClassVar[str] = "wordllama"


@dataclass(frozen=True)
class ColorLayoutEmbedder:
    """``models.image_embedder = "color_layout"``: the colour-layout descriptor (``models.offline.image_grid``)."""

    name: ClassVar[str] = "color_layout"


@dataclass(frozen=True)
class NoValueScorer:
    """``models.value_scorer = "none"``: no value map; frontiers by the offline utility (``exploration``)."""

    name: ClassVar[str] = "none"


@dataclass(frozen=True)
class PluginModel:
    """``models.<seam> = "package.module:Class"``: your own model (built with ``Class.from_models_config``).

    Attributes:
        name: the class path (:class:`ModelsConfig` checks it is well formed; nothing is imported here).
    """

    name: str


#: seam → name → the dataclass ``models.<seam>: name`` holds (its settings; a name only for most)
SEAM_VARIANTS: dict[str, dict[str, type]] = {
    "detector": {"ground_truth": GroundTruthDetector, "zero_shot": DetectorConfig},
    "captioner": {"scene_graph": SceneGraphCaptioner, "vlm": ServedVLM},
    "proposer": {"offline": Offline, "llm": ProposerOptions},
    "entailment": {"offline": Offline, "nli": NLIConfig},
    "text_embedder": {
        "hashing": HashingEmbedder,
        "wordllama": WordLlamaEmbedder,
        "minilm": TextEmbedderConfig,
    },
    "image_embedder": {"color_layout": ColorLayoutEmbedder, "dinov2": ImageEmbedderConfig},
    "value_scorer": {"none": NoValueScorer, "itm": ValueScorerConfig, "clip": ClipScorerConfig},
    "reasoner": {"offline": Offline, "llm": ServedLLM},
    "verifier": {"offline": Offline, "llm": ServedLLM},
    "category_verifier": {"offline": Offline, "vlm": ServedVLM},
}


def _seam(seam: str, default: str) -> Any:
    """The ``models.<seam>`` field: a variant over its implementations, a plug-in path besides."""
    return variant(default, SEAM_VARIANTS[seam], other=PluginModel)


@dataclass(frozen=True)
class OfflineNoise:
    """Seeded noise of the embedded world's offline models (all off by default), for robustness studies.

    Attributes:
        detector_miss_rate: probability a visible target-category instance is not detected.
        detector_false_positive_rate: probability per frame of one false detection (another
            object's mask labelled as the queried category).
        detector_partial_rate: probability a detection's mask covers only half of the object.
        caption_omit_rate: probability each fact is left out of a description.
        caption_hallucination_rate: probability a description names one nearby object that is not there.
        caption_color_confusion_rate: probability each colour is said as a confusable one (red → orange).
        entailment_flip_rate: probability an entailment verdict is replaced by another.
        entailment_logit_noise: std of Gaussian noise on each NLI logit.
        reasoner_score_noise: std of Gaussian noise on each matching score (0-10 scale).
        detector_lookalike_rate: probability per frame that a visible instance of a look-alike
            category (``offline.confusion.confusable_categories``) is detected as the queried one.
        detector_small_miss_rate: miss probability of an instance at the smallest detectable
            area; it falls linearly to ``detector_miss_rate`` at 2 % of the frame.
        caption_color_omit_rate: probability the described object's own colour is left out
            (``None`` = ``caption_omit_rate``; a model names the main colour more often than the rest).
        caption_paraphrase_rate: probability each colour or material is said with another word
            (:mod:`~procompnav.backends.offline.drift`: "walnut", "silver", "cream").
        caption_attribute_error_rate: probability the object's material or shape is said wrong.
        caption_relation_error_rate: probability a stated relation is said wrong (on top ↔ next to).
        entailment_graded: graded, calibrated NLI logits instead of ``±margin`` (the winning
            class's probability equals the model's accuracy on such a pair).
        entailment_error_rate: graded NLI: probability of a wrong verdict when the premise says
            the attribute in the hypothesis' words (or is silent).
        entailment_paraphrase_error_rate: graded NLI: the same when the premise says it in other words.
        verifier_false_accept_rate: probability the offline TextNav verifier says "yes" where its
            overlap rule says "no" (drawn once per goal and description).
        verifier_false_reject_rate: probability it says "no" where the rule says "yes".
    """

    detector_miss_rate: float = 0.0
    detector_false_positive_rate: float = 0.0
    detector_partial_rate: float = 0.0
    caption_omit_rate: float = 0.0
    caption_hallucination_rate: float = 0.0
    caption_color_confusion_rate: float = 0.0
    entailment_flip_rate: float = 0.0
    entailment_logit_noise: float = ranged(0.0, 0.0, 100.0)
    reasoner_score_noise: float = ranged(0.0, 0.0, 10.0)
    # the realistic profile's error models (presets/realistic*.yaml; rates and sources in docs/models.md)
    detector_lookalike_rate: float = 0.0
    detector_small_miss_rate: float = 0.0
    caption_color_omit_rate: float | None = None
    caption_paraphrase_rate: float = 0.0
    caption_attribute_error_rate: float = 0.0
    caption_relation_error_rate: float = 0.0
    entailment_graded: bool = False
    # 2/3 is chance for three classes: a graded model must do better than guessing
    entailment_error_rate: float = ranged(0.0, 0.0, 0.66)
    entailment_paraphrase_error_rate: float = ranged(0.0, 0.0, 0.66)
    # a served verifier's yes/no errors (presets/realistic_measured.yaml: measured, docs/models-measured.md)
    verifier_false_accept_rate: float = 0.0
    verifier_false_reject_rate: float = 0.0

    def __post_init__(self) -> None:
        validate(self, "")
        for name in (
            "detector_miss_rate",
            "detector_false_positive_rate",
            "detector_partial_rate",
            "caption_omit_rate",
            "caption_hallucination_rate",
            "caption_color_confusion_rate",
            "entailment_flip_rate",
            "detector_lookalike_rate",
            "detector_small_miss_rate",
            "caption_paraphrase_rate",
            "caption_attribute_error_rate",
            "caption_relation_error_rate",
            "entailment_error_rate",
            "entailment_paraphrase_error_rate",
            "verifier_false_accept_rate",
            "verifier_false_reject_rate",
        ):
            check_range(name, getattr(self, name), 0.0, 1.0)
        if self.caption_color_omit_rate is not None:
            check_range("caption_color_omit_rate", self.caption_color_omit_rate, 0.0, 1.0)
        if not isinstance(self.entailment_graded, bool):
            raise ConfigError(f"entailment_graded must be true or false, got {self.entailment_graded!r}")


@dataclass(frozen=True)
class OfflineSettings:
    """Settings of the offline models that are not noise.

    Attributes:
        detector_min_area_frac: smallest detected instance, as a fraction of the frame.
        detector_max_range_m: farthest median depth of a detection (authors' code §3.11: depth 0-5 m).
        detector_min_component_px: mask pieces smaller than this are dropped.
        caption_attributes: own slots a description states: the App. H prompt's colour and shape
            plus material (ProcHouse draws it visibly); ``[color, shape]`` is the prompt literally.
        caption_min_visible_px: pixels a neighbour must cover in a view to be mentioned.
        entailment_margin: logit margin; σ(3.5) ≈ 0.97 entailed, ≈ 0.03 otherwise.
        proposer_max_attributes: attributes per proposal (paper App. H / authors' code §1.6: 10).
        verifier_min_overlap: net share of goal facts a TextNav candidate must state (strictly more).
        category_false_accept_rate: probability that the offline category check says "yes" to an
            object of another category.
        category_false_reject_rate: probability that it says "no" to an object of the category.
        category_lookalike_accept_rate: probability that it says "yes" to an object of a category
            the detector confuses with the queried one (``offline.confusion``).
        hashing_dim: size of the hashing text embedding.
        wordllama_dim: WordLlama embedding size (64, 128 or 256).
        image_grid: cells per side of the colour-layout image descriptor.
        paraphrase_aware: the NLI stand-in and the matching reasoner know which colour words may
            stand for one another (``offline.drift.RELATED_COLORS``): "cream" for "white" is open.
    """

    detector_min_area_frac: float = ranged(0.002, 0.0, 1.0)
    detector_max_range_m: float = positive(5.0)  # authors' code §3.11
    detector_min_component_px: int = ranged(4, 1)
    # paper App. H prompt: "use only: color, shape"; + material, drawn visibly by ProcHouse (captioner docs)
    caption_attributes: tuple[str, ...] = ("color", "shape", "material")
    caption_min_visible_px: int = ranged(20, 1)
    entailment_margin: float = positive(3.5)
    proposer_max_attributes: int = ranged(10, 1, 100)  # paper App. H, authors' code §1.6
    verifier_min_overlap: float = ranged(0.5, -1.0, 1.0)
    # offline category check: an assumption from POPE (Li et al., EMNLP 2023: open VLMs about 86 F1
    # on yes/no existence), 10 % wrong each way (docs/models.md "The offline category check's rates")
    category_false_accept_rate: float = ranged(0.1, 0.0, 1.0)
    category_false_reject_rate: float = ranged(0.1, 0.0, 1.0)
    # ... "yes" to a look-alike (offline.confusion): HOPE (Xie et al. 2025, arXiv 2508.06530), a
    # false "yes" on 0.21-0.44 of visually similar negatives; 0.3 (docs/models.md)
    category_lookalike_accept_rate: float = ranged(0.3, 0.0, 1.0)
    hashing_dim: int = ranged(512, 8, 1 << 20)
    wordllama_dim: int = one_of(256, (64, 128, 256))
    image_grid: int = ranged(4, 1, 32)
    paraphrase_aware: bool = False  # on with the realistic captioner's vocabulary drift

    def __post_init__(self) -> None:
        validate(self, "")
        for slot in self.caption_attributes:
            check_choice("caption_attributes[]", slot, _OWN_SLOTS)


@dataclass(frozen=True)
class RemoteSettings:
    """The chat servers of the paper configuration (paper Sec. 5.1; authors' code §0).

    The in-process models' settings (NLI, MiniLM, DINOv2, the detector, the value scorer) and the
    LLM proposer's prompt options come with their seam's implementation instead
    (``models.entailment.model`` with ``models.entailment=nli``, ...).

    Attributes:
        llm: the OpenAI-compatible server of the text LLM (proposer, reasoner, verifier, the
            ``llm`` user).
        vlm: the server of the captioning MLLM; ``None`` = the same as ``llm`` (authors' code §0.1:
            one Qwen3-VL-8B server is LLM, MLLM and user simulator).
    """

    # settings that lived here before they came with their seam's implementation: a config that
    # still sets one is told where it went (docs/configuration.md, "Paths that moved")
    MOVED: ClassVar[dict[str, str]] = {
        "nli": "set models.entailment=nli, then models.entailment.<field>",
        "text_embedder": "set models.text_embedder=minilm, then models.text_embedder.<field>",
        "image_embedder": "set models.image_embedder=dinov2, then models.image_embedder.<field>",
        "detector": "set models.detector=zero_shot, then models.detector.<field>",
        "value_scorer": "set models.value_scorer=itm, then models.value_scorer.<field>",
        "clip_model": "set models.value_scorer=clip, then models.value_scorer.model",
        "proposer": "set models.proposer=llm, then models.proposer.<field>",
    }

    llm: ChatEndpointConfig = field(default_factory=ChatEndpointConfig)
    vlm: ChatEndpointConfig | None = None


@dataclass(frozen=True)
class ModelsConfig:
    """Which model back-end fills each seam, and their settings.

    Each seam holds its implementation: a name (``models.entailment: nli``, or
    ``--set models.entailment=nli``) with that implementation's settings below it
    (``models.entailment.model``), which exist only when it is chosen.

    Attributes:
        detector: ``ground_truth`` (embedded world) | ``zero_shot`` (GroundingDINO/OWLv2) | "module:Class".
        captioner: ``scene_graph`` | ``vlm`` (App. H multi-view prompt) | "module:Class".
        proposer: ``offline`` | ``llm`` (App. H shared-property prompt) | "module:Class".
        entailment: ``offline`` | ``nli`` (App. C) | "module:Class".
        text_embedder: ``hashing`` | ``wordllama`` | ``minilm`` (Sec. 4.3.1) | "module:Class".
        image_embedder: ``color_layout`` | ``dinov2`` (App. B) | "module:Class".
        value_scorer: ``none`` | ``itm`` (BLIP-2, App. E) | ``clip`` | "module:Class".
        reasoner: ``offline`` | ``llm`` (AIUTA-style baselines) | "module:Class".
        verifier: ``offline`` | ``llm`` (App. H text-goal matching) | "module:Class".
        category_verifier: ``offline`` | ``vlm`` | "module:Class": the pool candidate category
            check, called only when ``pool.verification.category_check`` is on (not in the paper).
        seed: seed of every offline model's wording and noise.
        noise: the offline models' noise knobs.
        offline: the offline models' other settings.
        remote: the chat servers of the served models (``llm``, ``vlm``).
    """

    detector: GroundTruthDetector | DetectorConfig | PluginModel = _seam("detector", "ground_truth")
    captioner: SceneGraphCaptioner | ServedVLM | PluginModel = _seam("captioner", "scene_graph")
    proposer: Offline | ProposerOptions | PluginModel = _seam("proposer", "offline")
    entailment: Offline | NLIConfig | PluginModel = _seam("entailment", "offline")
    text_embedder: HashingEmbedder | WordLlamaEmbedder | TextEmbedderConfig | PluginModel = _seam(
        "text_embedder", "hashing"
    )
    image_embedder: ColorLayoutEmbedder | ImageEmbedderConfig | PluginModel = _seam(
        "image_embedder", "color_layout"
    )
    value_scorer: NoValueScorer | ValueScorerConfig | ClipScorerConfig | PluginModel = _seam(
        "value_scorer", "none"
    )
    reasoner: Offline | ServedLLM | PluginModel = _seam("reasoner", "offline")
    verifier: Offline | ServedLLM | PluginModel = _seam("verifier", "offline")
    category_verifier: Offline | ServedVLM | PluginModel = _seam("category_verifier", "offline")
    seed: int = ranged(0, 0, 2**63 - 1)
    noise: OfflineNoise = field(default_factory=OfflineNoise)
    offline: OfflineSettings = field(default_factory=OfflineSettings)
    remote: RemoteSettings = field(default_factory=RemoteSettings)

    def __post_init__(self) -> None:
        validate(self, "")
        for seam in SEAMS:
            check_implementation(seam, self.implementation(seam))

    def implementation(self, seam: str) -> str:
        """The name of ``seam``'s implementation (``"nli"``, ``"offline"``, or a plug-in path)."""
        return str(getattr(self, seam).name)

    @classmethod
    def paper(cls, **overrides: object) -> ModelsConfig:
        """The paper configuration's models (Sec. 5.1): served Qwen3-VL, DeBERTa NLI, MiniLM, DINOv2.

        The ``paper_models`` preset selects the same names (``tests/backends/test_presets.py``).
        """
        names = dict(
            detector="zero_shot",
            captioner="vlm",
            proposer="llm",
            entailment="nli",
            text_embedder="minilm",
            image_embedder="dinov2",
            value_scorer="itm",
            reasoner="llm",
            verifier="llm",
            category_verifier="vlm",
        )
        names.update(overrides)  # type: ignore[arg-type]
        return cls(**names)  # type: ignore[arg-type]

"""Settings of the in-process transformers / sentence-transformers models (frozen, validated).

Each is the variant of its model seam that names it (``models.entailment: nli`` holds an
:class:`NLIConfig`, set as ``models.entailment.model=...``): a run's config has the settings of the
implementations it uses only (:mod:`procompnav.backends.config`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav.cfg import check_range, one_of, ranged, validate
from procompnav.errors import ConfigError

__all__ = [
    "DEVICES",
    "DTYPES",
    "DetectorConfig",
    "ClipScorerConfig",
    "ImageEmbedderConfig",
    "NLIConfig",
    "TextEmbedderConfig",
    "ValueScorerConfig",
    "check_device",
]

DEVICES = ("auto", "cpu", "cuda", "cuda:N", "mps")
DTYPES = ("auto", "float32", "float16", "bfloat16")
POOLINGS = ("cls", "mean", "patch_flatten")


def check_device(name: str, value: str) -> None:
    """Accept ``auto``, ``cpu``, ``cuda``, ``cuda:N`` and ``mps``."""
    ok = value in ("auto", "cpu", "cuda", "mps") or (value.startswith("cuda:") and value[5:].isdigit())
    if not ok:
        raise ConfigError(f"{name}={value!r} is not a device; use auto, cpu, cuda, cuda:N or mps")


@dataclass(frozen=True)
class _Loading:
    """Common loading settings.

    Attributes:
        model: a Hugging Face model id (looked up in the local HF cache) or a local directory.
        device: ``auto`` = CUDA when available, else CPU.
        dtype: ``auto`` = bfloat16 on CUDA (authors' code §0.3: bf16), float32 on CPU.
        allow_download: let transformers download missing weights (off: runs stay offline).
    """

    model: str = ""
    device: str = "auto"
    dtype: str = one_of("auto", DTYPES)
    allow_download: bool = False

    def __post_init__(self) -> None:
        validate(self, "")
        check_device("device", self.device)


@dataclass(frozen=True)
class NLIConfig(_Loading):
    """``models.entailment = "nli"``: the NLI entailment model (paper App. C; authors' code §0.3, §1.10, §7).

    Attributes:
        batch_size: pairs per forward pass (authors' code §7: 16).
        max_length: tokens per (premise, hypothesis) pair, truncated longest_first (ref §1.10).
    """

    name: ClassVar[str] = "nli"

    model: str = "MoritzLaurer/DeBERTa-v3-large-mnli-fever-anli-ling-wanli"  # authors' code §0.3
    batch_size: int = ranged(16, 1, 4096)  # authors' code §7
    max_length: int = ranged(512, 8, 8192)

    def __post_init__(self) -> None:
        validate(self, "")
        super().__post_init__()


@dataclass(frozen=True)
class TextEmbedderConfig(_Loading):
    """``models.text_embedder = "minilm"``: sentence embeddings for S(i, j) (paper Sec. 4.3.1; authors' code §1.2)."""

    name: ClassVar[str] = "minilm"

    model: str = "sentence-transformers/all-MiniLM-L6-v2"  # authors' code §0.3
    batch_size: int = ranged(64, 1, 4096)

    def __post_init__(self) -> None:
        validate(self, "")
        super().__post_init__()


@dataclass(frozen=True)
class ImageEmbedderConfig(_Loading):
    """``models.image_embedder = "dinov2"``: DINOv2 image embeddings (paper App. B; authors' code §1.2, §2.9).

    Attributes:
        pooling: ``cls`` (global, default: the paper's intent, authors' code §8.8), ``mean`` of patch
            tokens, or ``patch_flatten`` (the authors' code: patch tokens flattened, ref §1.2).
        batch_size: images per forward pass.
    """

    name: ClassVar[str] = "dinov2"

    model: str = "facebook/dinov2-large"  # authors' code §0.3
    pooling: str = one_of("cls", POOLINGS)
    batch_size: int = ranged(16, 1, 4096)

    def __post_init__(self) -> None:
        validate(self, "")
        super().__post_init__()


@dataclass(frozen=True)
class DetectorConfig(_Loading):
    """``models.detector = "zero_shot"``: an open-vocabulary detector (GroundingDINO or OWLv2; authors' code §2.1, §2.2).

    Attributes:
        box_threshold: box score threshold (authors' code §2.1: 0.35, GroundingDINO).
        text_threshold: token score threshold of GroundingDINO (authors' code §2.1: 0.25).
        confidence: final confidence a detection needs (authors' code §2.1, §7: 0.45). OWLv2
            scores run lower than GroundingDINO's; lower all three (e.g. 0.1) for OWLv2.
        sam_model: a SAM model id/path for masks (authors' code §2.2 uses MobileSAM); empty = masks
            are the filled boxes.
    """

    name: ClassVar[str] = "zero_shot"

    model: str = "IDEA-Research/grounding-dino-tiny"  # authors' code §0.2: GroundingDINO SwinT-OGC
    box_threshold: float = 0.35  # authors' code §2.1
    text_threshold: float = 0.25  # authors' code §2.1
    confidence: float = 0.45  # authors' code §2.1
    sam_model: str = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("box_threshold", "text_threshold", "confidence"):
            check_range(name, getattr(self, name), 0.0, 1.0)


@dataclass(frozen=True)
class ValueScorerConfig(_Loading):
    """``models.value_scorer = "itm"``: image-text matching for the value map (authors' code §3.2; paper App. E).

    Attributes:
        prompt: text matched against each frame (authors' code §3.2, §7).
        kind: ``auto`` (from the model config), ``blip2`` or ``clip``.
    """

    name: ClassVar[str] = "itm"

    model: str = "Salesforce/blip2-itm-vit-g"  # authors' code §0.2, §3.2
    prompt: str = "Seems like there is a {category} ahead."  # authors' code §3.2
    kind: str = one_of("auto", ("auto", "blip2", "clip"))

    def __post_init__(self) -> None:
        validate(self, "")
        super().__post_init__()
        if "{category}" not in self.prompt:
            raise ConfigError(f"prompt={self.prompt!r} must contain '{{category}}'")


@dataclass(frozen=True)
class ClipScorerConfig(_Loading):
    """``models.value_scorer = "clip"``: CLIP image-text matching, a lighter stand-in for BLIP-2 ITM.

    Not the paper's choice (that is ``itm``). Built as a :class:`ValueScorerConfig` with
    ``kind="clip"`` (:meth:`value_scorer_config`).

    Attributes:
        prompt: text matched against each frame (authors' code §3.2, §7).
    """

    name: ClassVar[str] = "clip"

    model: str = "openai/clip-vit-base-patch32"  # CLIP ViT-B/32: the common light ITM choice
    prompt: str = "Seems like there is a {category} ahead."  # authors' code §3.2

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.model:
            raise ConfigError("model must name a Hugging Face model id or a local directory")
        if "{category}" not in self.prompt:
            raise ConfigError(f"prompt={self.prompt!r} must contain '{{category}}'")

    def value_scorer_config(self) -> ValueScorerConfig:
        """The :class:`ValueScorerConfig` the image-text matching scorer is built with."""
        return ValueScorerConfig(
            model=self.model,
            prompt=self.prompt,
            kind="clip",
            device=self.device,
            dtype=self.dtype,
            allow_download=self.allow_download,
        )

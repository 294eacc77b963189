"""In-process transformers / sentence-transformers model back-ends (the ``models`` extra).

Importing this package imports no torch; each class imports it when constructed.
"""

from procompnav.backends.hf.config import (
    DetectorConfig,
    ImageEmbedderConfig,
    NLIConfig,
    TextEmbedderConfig,
    ValueScorerConfig,
)
from procompnav.backends.hf.embedders import DinoV2Embedder, SentenceTransformerEmbedder, bundled_minilm_path
from procompnav.backends.hf.nli import TransformersNLI, nli_column_order


def __getattr__(name: str) -> object:
    # The detector imports the Detection type (and with it the sim layer) only when asked for.
    if name == "ZeroShotDetector":
        from procompnav.backends.hf.detector import ZeroShotDetector

        return ZeroShotDetector
    if name == "ITMValueScorer":
        from procompnav.backends.hf.value import ITMValueScorer

        return ITMValueScorer
    raise AttributeError(name)


__all__ = [
    "DetectorConfig",
    "DinoV2Embedder",
    "ITMValueScorer",
    "ImageEmbedderConfig",
    "NLIConfig",
    "SentenceTransformerEmbedder",
    "TextEmbedderConfig",
    "TransformersNLI",
    "ValueScorerConfig",
    "ZeroShotDetector",
    "bundled_minilm_path",
    "nli_column_order",
]

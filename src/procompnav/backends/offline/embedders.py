"""Download-free embedders: hashed text features, WordLlama from its wheel, colour-layout image descriptors.

These stand where the paper's MiniLM (text) and DINOv2 (image) embeddings stand in S(i, j)
(paper Sec. 4.3.1) and in diverse view selection (App. B). They are the embedded default, not
the paper's models; ``models.text_embedder='minilm'`` / ``models.image_embedder='dinov2'`` select those.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary
from procompnav.errors import BackendError, ConfigError, require_package

__all__ = ["ColorLayoutImageEmbedder", "HashingTextEmbedder", "WordLlamaEmbedder", "srgb_to_lab"]

_WORD = re.compile(r"[a-z0-9]+(?:[-'][a-z0-9]+)*")


def _normalise_rows(x: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(x, axis=1, keepdims=True)
    return (x / np.where(norms > 0, norms, 1.0)).astype(np.float32)


class HashingTextEmbedder:
    """Token and bigram hashing into ``dim`` signed buckets, 1 + log(tf) weights, L2-normalised.

    Words are first mapped to the vocabulary's canonical values ("couch" → "sofa", "light blue"
    → one token), so synonyms embed alike. Deterministic across processes (blake2b, not ``hash``).

    Args:
        dim: embedding size (256-1024 is plenty for descriptions).
        seed: salt of the hash (different seeds give unrelated feature maps).
        bigrams: also hash adjacent token pairs (word order: "red box" ≠ "box red").
        vocab: the word lists used to canonicalise words; ``None`` = the ProcHouse vocabulary.
    """

    def __init__(
        self, dim: int = 512, seed: int = 0, bigrams: bool = True, vocab: Vocabulary | None = None
    ) -> None:
        if dim < 8:
            raise ConfigError(f"HashingTextEmbedder dim={dim} must be at least 8")
        self.dim = int(dim)
        self.seed = int(seed)
        self.bigrams = bool(bigrams)
        self.vocab = vocab or default_vocabulary()
        self._buckets: dict[str, tuple[int, float]] = {}

    def _bucket(self, feature: str) -> tuple[int, float]:
        hit = self._buckets.get(feature)
        if hit is None:
            h = int.from_bytes(
                hashlib.blake2b(f"{self.seed}:{feature}".encode(), digest_size=8).digest(), "little"
            )
            hit = (h % self.dim, 1.0 if (h >> 63) & 1 else -1.0)
            if len(self._buckets) < 200_000:
                self._buckets[feature] = hit
        return hit

    def tokens(self, text: str) -> list[str]:
        """Canonical tokens of ``text`` (multi-word vocabulary phrases joined by ``_``)."""
        words = _WORD.findall(text.lower().replace("colour", "color"))
        out: list[str] = []
        i = 0
        while i < len(words):
            hit = self.vocab.lookup(words, i)
            if hit is None:
                out.append(words[i])
                i += 1
            else:
                out.append(hit[2].replace(" ", "_"))
                i += hit[0]
        return out

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        """Return (N, dim) float32 rows, L2-normalised (an empty text maps to one fixed unit vector)."""
        out = np.zeros((len(texts), self.dim), dtype=np.float64)
        for row, text in enumerate(texts):
            toks = self.tokens(text)
            feats = Counter(toks)
            if self.bigrams:
                feats.update(f"{a} {b}" for a, b in zip(toks, toks[1:], strict=False))
            if not feats:
                feats = Counter({"<empty>": 1})
            for f, tf in feats.items():
                idx, sign = self._bucket(f)
                out[row, idx] += sign * (1.0 + math.log(tf))
        return _normalise_rows(out)


class WordLlamaEmbedder:
    """WordLlama "l2_supercat" static token embeddings, mean-pooled and L2-normalised.

    The wheel of ``wordllama`` ships the 256-d weights and the tokenizer file, but its default
    loader looks for the tokenizer under a folder name that does not match the wheel's and then
    tries to download it; this class loads both files from the installed package instead, so it
    never touches the network. Mean pooling over tokens is what ``WordLlamaInference.embed`` does.

    Args:
        dim: 64, 128 or 256 (Matryoshka truncation of the 256-d weights).
        package_dir: where the ``wordllama`` package lies (default: the installed one).

    Raises:
        DependencyNotInstalled: ``wordllama`` (or its ``tokenizers``/``safetensors``) is missing.
        BackendError: the packaged files are not where the wheel puts them.
    """

    WEIGHTS = "weights/l2_supercat_256.safetensors"
    TOKENIZER = "tokenizers/l2_supercat_tokenizer_config.json"

    def __init__(self, dim: int = 256, package_dir: str | Path | None = None) -> None:
        if dim not in (64, 128, 256):
            raise ConfigError(f"WordLlamaEmbedder dim={dim} is not allowed; choose one of [64, 128, 256]")
        if package_dir is None:
            wl = require_package("wordllama", "wordllama", "the WordLlama text embedder")
            package_dir = Path(wl.__file__).parent  # type: ignore[attr-defined]
        tokenizers = require_package("tokenizers", "wordllama", "the WordLlama tokenizer")
        safetensors_np = require_package("safetensors.numpy", "wordllama", "the WordLlama weights")
        root = Path(package_dir)
        weights, tok = root / self.WEIGHTS, root / self.TOKENIZER
        for path in (weights, tok):
            if not path.is_file():
                raise BackendError(
                    f"WordLlama file {path} is missing; reinstall with: pip install --force-reinstall wordllama"
                )
        self.dim = int(dim)
        table = safetensors_np.load_file(str(weights))  # type: ignore[attr-defined]
        self._table = np.ascontiguousarray(table["embedding.weight"][:, : self.dim], dtype=np.float32)
        self._tokenizer = tokenizers.Tokenizer.from_file(str(tok))  # type: ignore[attr-defined]
        self._tokenizer.no_padding()
        self._tokenizer.no_truncation()

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        """Return (N, dim) float32 rows, L2-normalised (an empty text gives a zero row)."""
        out = np.zeros((len(texts), self.dim), dtype=np.float32)
        if not texts:
            return out
        for row, enc in enumerate(self._tokenizer.encode_batch(list(texts), add_special_tokens=False)):
            if enc.ids:
                out[row] = self._table[np.asarray(enc.ids)].mean(axis=0)
        return _normalise_rows(out)


def srgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """CIELAB (D65) of sRGB values; input (..., 3) uint8 or floats in [0, 1]; output L in [0, 100]."""
    x = np.asarray(rgb, dtype=np.float64)
    if np.issubdtype(np.asarray(rgb).dtype, np.integer):
        x = x / 255.0
    lin = np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)
    m = np.array(
        [
            [0.4124564, 0.3575761, 0.1804375],
            [0.2126729, 0.7151522, 0.0721750],
            [0.0193339, 0.1191920, 0.9503041],
        ]
    )
    xyz = lin @ m.T / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack(
        [116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], axis=-1
    )


class ColorLayoutImageEmbedder:
    """Colour histogram in CIELAB plus a coarse spatial layout grid: a stand-in for DINOv2.

    The image is box-downsampled to ``size``², converted to CIELAB; the descriptor is the
    square-rooted joint (L, a, b) histogram (``bins``) concatenated with the mean Lab of each cell
    of a ``grid``² layout, each part L2-normalised and weighted, then the whole L2-normalised.
    Same-coloured objects seen from similar angles embed alike, which is what view clustering
    (App. B) and S(i, j) need from it.

    Args:
        bins: histogram bins for (L, a, b).
        grid: layout cells per side.
        layout_weight: weight of the layout part against the histogram (1.0).
        size: side of the downsampled image, pixels.
    """

    def __init__(
        self,
        bins: tuple[int, int, int] = (4, 6, 6),
        grid: int = 4,
        layout_weight: float = 0.5,
        size: int = 64,
    ) -> None:
        if min(bins) < 1 or grid < 1 or size < grid:
            raise ConfigError(f"ColorLayoutImageEmbedder: bad bins={bins}, grid={grid} or size={size}")
        self.bins = tuple(int(b) for b in bins)
        self.grid = int(grid)
        self.layout_weight = float(layout_weight)
        self.size = int(size)

    @property
    def dim(self) -> int:
        """Embedding size."""
        return int(np.prod(self.bins)) + 3 * self.grid * self.grid

    def _one(self, image: np.ndarray) -> np.ndarray:
        arr = np.asarray(image)
        if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
            # a float image in [0, 1] cast to uint8 would silently embed as black
            raise ValueError(f"images must be (H, W, 3) uint8, got shape {arr.shape} dtype {arr.dtype}")
        from PIL import Image

        small = np.asarray(
            Image.fromarray(np.ascontiguousarray(arr)).resize((self.size, self.size), Image.Resampling.BOX)
        )
        lab = srgb_to_lab(small).reshape(-1, 3)
        lo, hi = np.array([0.0, -80.0, -80.0]), np.array([100.0, 80.0, 80.0])
        q = np.clip(((lab - lo) / (hi - lo) * np.array(self.bins)).astype(int), 0, np.array(self.bins) - 1)
        flat = np.ravel_multi_index(q.T, self.bins)
        hist = np.sqrt(np.bincount(flat, minlength=int(np.prod(self.bins))) / len(flat))
        g = self.grid
        cells = lab.reshape(g, self.size // g, g, self.size // g, 3) if self.size % g == 0 else None
        if cells is None:
            idx = (np.arange(self.size) * g) // self.size
            sums = np.zeros((g, g, 3))
            np.add.at(sums, (idx[:, None], idx[None, :]), lab.reshape(self.size, self.size, 3))
            layout = sums / (self.size / g) ** 2
        else:
            layout = cells.mean(axis=(1, 3))
        layout = (layout / np.array([100.0, 128.0, 128.0])).ravel()
        parts = [
            hist / max(np.linalg.norm(hist), 1e-12),
            self.layout_weight * layout / max(np.linalg.norm(layout), 1e-12),
        ]
        return np.concatenate(parts)

    def embed(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Return (N, dim) float32 rows, L2-normalised."""
        if len(images) == 0:
            return np.zeros((0, self.dim), dtype=np.float32)
        return _normalise_rows(np.stack([self._one(im) for im in images]))

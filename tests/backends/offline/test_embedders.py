import numpy as np
import pytest

from procompnav.backends.offline.embedders import (
    ColorLayoutImageEmbedder,
    HashingTextEmbedder,
    WordLlamaEmbedder,
    srgb_to_lab,
)
from procompnav.backends.protocols import ImageEmbedder, TextEmbedder

TEXTS = [
    "The cabinet is red. There is a blue box on top of it.",
    "The cupboard is red. There is a blue box on top of it.",
    "The sofa is green. Next to it there is a lamp.",
    "",
]


def test_hashing_embedder():
    e = HashingTextEmbedder(dim=256)
    assert isinstance(e, TextEmbedder)
    x = e.embed(TEXTS)
    assert x.shape == (4, 256) and x.dtype == np.float32
    assert np.allclose(np.linalg.norm(x, axis=1), 1.0, atol=1e-5)
    sim = x @ x.T
    assert sim[0, 1] > 0.99  # synonyms embed alike
    assert sim[0, 2] < 0.5
    assert np.array_equal(x, HashingTextEmbedder(dim=256).embed(TEXTS))
    assert not np.array_equal(x, HashingTextEmbedder(dim=256, seed=1).embed(TEXTS))
    assert e.embed([]).shape == (0, 256)


def test_color_layout_embedder():
    e = ColorLayoutImageEmbedder()
    assert isinstance(e, ImageEmbedder)
    red = np.zeros((60, 80, 3), np.uint8)
    red[...] = (200, 40, 40)
    red2 = red.copy()
    red2[:10] = (30, 30, 30)
    blue = red.copy()
    blue[...] = (40, 80, 200)
    x = e.embed([red, red2, blue])
    assert x.shape == (3, e.dim) and x.dtype == np.float32
    assert np.allclose(np.linalg.norm(x, axis=1), 1.0, atol=1e-5)
    assert x[0] @ x[1] > x[0] @ x[2]
    assert e.embed([]).shape == (0, e.dim)
    assert ColorLayoutImageEmbedder(grid=3, size=64).embed([red]).shape == (1, 144 + 27)
    with pytest.raises(ValueError):
        e.embed([np.zeros((4, 4), np.uint8)])
    # a float image in [0, 1] used to be cast to uint8 and embedded as black, silently
    with pytest.raises(ValueError, match="uint8"):
        e.embed([red.astype(np.float32) / 255.0])


def test_srgb_to_lab_reference_values():
    lab = srgb_to_lab(np.array([[255, 255, 255], [0, 0, 0], [255, 0, 0]], np.uint8))
    assert np.allclose(lab[0], [100, 0, 0], atol=0.1) and np.allclose(lab[1], [0, 0, 0], atol=0.1)
    assert np.allclose(lab[2], [53.24, 80.09, 67.20], atol=0.1)


def test_wordllama_from_the_packaged_files():
    pytest.importorskip("wordllama")
    e = WordLlamaEmbedder(dim=128)
    x = e.embed(TEXTS)
    assert x.shape == (4, 128)
    assert np.allclose(np.linalg.norm(x[:3], axis=1), 1.0, atol=1e-5)
    sim = x @ x.T
    assert sim[0, 1] > sim[0, 2]


def test_wordllama_missing_files_are_reported(tmp_path):
    pytest.importorskip("wordllama")
    from procompnav.errors import BackendError

    with pytest.raises(BackendError, match="reinstall"):
        WordLlamaEmbedder(package_dir=tmp_path)

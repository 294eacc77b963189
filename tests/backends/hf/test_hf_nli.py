"""TransformersNLI on tiny sequence-classification models saved in the test."""

from __future__ import annotations

import numpy as np
import pytest

from procompnav.backends.hf.nli import nli_column_order
from procompnav.errors import BackendError

PREMISES = [
    "a brown wooden cabinet next to a lamp",
    "a white sink",
    "a tall blue cabinet with drawers under a picture",
] * 13  # 39 pairs: more than two batches of 16
HYPOTHESES = [
    "the cabinet has the attribute red",
    "the sink has the attribute white handles on top of",
] * 19 + ["the cabinet has the attribute tall"]


def test_column_order_is_read_from_label_names():
    assert nli_column_order({0: "entailment", 1: "neutral", 2: "contradiction"}) == (0, 1, 2)
    assert nli_column_order({0: "CONTRADICTION", 1: "Entailment", 2: "NEUTRAL"}) == (1, 2, 0)
    with pytest.raises(BackendError, match="cannot map"):
        nli_column_order({0: "LABEL_0", 1: "LABEL_1", 2: "LABEL_2"})
    with pytest.raises(BackendError):
        nli_column_order({0: "entailment", 1: "entailment_strong", 2: "contradiction"})


@pytest.fixture
def tiny_nli(tmp_path, vocab_size, save_word_tokenizer):
    """Factory: save a tiny BERT NLI model with the given id2label; returns (dir, model)."""
    torch = pytest.importorskip("torch")
    from transformers import AutoModelForSequenceClassification, BertConfig

    def build(id2label):
        cfg = BertConfig(
            vocab_size=vocab_size,
            hidden_size=16,
            num_hidden_layers=1,
            num_attention_heads=2,
            intermediate_size=32,
            max_position_embeddings=64,
            num_labels=3,
            id2label=id2label,
            label2id={v: k for k, v in id2label.items()},
        )
        torch.manual_seed(0)
        model = AutoModelForSequenceClassification.from_config(cfg).eval()
        path = tmp_path / "nli"
        model.save_pretrained(path)
        save_word_tokenizer(path)
        return path, model

    return build


def _raw_logits(path, model, premise, hypothesis):
    import torch
    from transformers import AutoTokenizer

    tok = AutoTokenizer.from_pretrained(path)
    with torch.inference_mode():
        return model(**tok([premise], [hypothesis], return_tensors="pt")).logits[0].numpy()


@pytest.mark.models
def test_columns_follow_id2label_not_position_and_batching_matches_single(tiny_nli):
    from procompnav.backends.hf import NLIConfig, TransformersNLI

    path, model = tiny_nli({0: "contradiction", 1: "entailment", 2: "neutral"})
    nli = TransformersNLI(NLIConfig(model=str(path), device="cpu", batch_size=16))
    out = nli.logits(PREMISES, HYPOTHESES)
    assert out.shape == (39, 3) and out.dtype == np.float32
    for i in (0, 17, 38):  # first batch, second batch, last partial batch
        raw = _raw_logits(path, model, PREMISES[i], HYPOTHESES[i])
        np.testing.assert_allclose(out[i], raw[[1, 2, 0]], rtol=1e-4, atol=1e-5)
    assert nli.logits([], []).shape == (0, 3)
    with pytest.raises(ValueError):
        nli.logits(["a"], [])


@pytest.mark.models
def test_unmappable_labels_fail_at_load(tiny_nli):
    from procompnav.backends.hf import NLIConfig, TransformersNLI

    path, _ = tiny_nli({0: "LABEL_0", 1: "LABEL_1", 2: "LABEL_2"})
    with pytest.raises(BackendError, match="entailment/neutral"):
        TransformersNLI(NLIConfig(model=str(path), device="cpu"))


@pytest.mark.models
def test_missing_model_is_an_actionable_error(tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("transformers")
    from procompnav.backends.hf import NLIConfig, TransformersNLI

    with pytest.raises(BackendError, match="`hf download no-such-org/no-such-nli-model`") as err:
        TransformersNLI(NLIConfig(model="no-such-org/no-such-nli-model", device="cpu"))
    assert "huggingface-cli" not in str(err.value)

"""Tiny models and tokenizers built and saved inside the tests (nothing is downloaded)."""

from __future__ import annotations

from pathlib import Path

import pytest

WORDS = (
    "the a an cabinet chair sink has attribute red brown blue white wooden tall small lamp next to "
    "on top of under with drawers handles plant picture seems like there is ahead photo of"
).split()


def save_word_tokenizer(path: Path, pair_template: bool = True) -> None:
    """Save a WordLevel PreTrainedTokenizerFast over :data:`WORDS` to ``path``."""
    from tokenizers import Tokenizer, models, pre_tokenizers, processors
    from transformers import PreTrainedTokenizerFast

    specials = ["[PAD]", "[UNK]", "[CLS]", "[SEP]"]
    vocab = {w: i for i, w in enumerate(specials + sorted(set(WORDS)))}
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    if pair_template:
        tok.post_processor = processors.TemplateProcessing(
            single="[CLS] $A [SEP]",
            pair="[CLS] $A [SEP] $B [SEP]",
            special_tokens=[("[CLS]", 2), ("[SEP]", 3)],
        )
    fast = PreTrainedTokenizerFast(
        tokenizer_object=tok, unk_token="[UNK]", pad_token="[PAD]", cls_token="[CLS]", sep_token="[SEP]"
    )
    fast.save_pretrained(path)


def tiny_text_vision_configs(vocab_size: int, max_positions: int) -> dict[str, dict[str, int]]:
    """The ``text_config`` / ``vision_config`` of a one-layer CLIP-style model (CLIP, OWLv2)."""
    layer = {"hidden_size": 16, "intermediate_size": 32, "num_hidden_layers": 1, "num_attention_heads": 2}
    return {
        "text_config": {
            **layer,
            "vocab_size": vocab_size,
            "max_position_embeddings": max_positions,
            "bos_token_id": 2,
            "eos_token_id": 3,
            "pad_token_id": 0,
        },
        "vision_config": {**layer, "image_size": 32, "patch_size": 8},
    }


@pytest.fixture
def vocab_size() -> int:
    """Vocabulary size of the saved word tokenizer."""
    return 4 + len(set(WORDS))


@pytest.fixture(name="save_word_tokenizer")
def save_word_tokenizer_fixture():
    """The :func:`save_word_tokenizer` helper (needs ``tokenizers`` and ``transformers``)."""
    pytest.importorskip("tokenizers")
    pytest.importorskip("transformers")
    return save_word_tokenizer


@pytest.fixture(name="tiny_text_vision_configs")
def tiny_text_vision_configs_fixture():
    """The :func:`tiny_text_vision_configs` helper."""
    return tiny_text_vision_configs

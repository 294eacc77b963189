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

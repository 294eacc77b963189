"""ITMValueScorer with a tiny random CLIP saved in the test (BLIP-2 is not tested here)."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def tiny_clip(tmp_path, vocab_size, save_word_tokenizer, tiny_text_vision_configs):
    torch = pytest.importorskip("torch")
    from transformers import CLIPConfig, CLIPImageProcessor, CLIPModel

    cfg = CLIPConfig(
        **tiny_text_vision_configs(vocab_size, 32),
        projection_dim=8,
    )
    torch.manual_seed(0)
    model = CLIPModel(cfg).eval()
    model.save_pretrained(tmp_path)
    save_word_tokenizer(tmp_path)
    CLIPImageProcessor(size={"shortest_edge": 32}, crop_size={"height": 32, "width": 32}).save_pretrained(
        tmp_path
    )
    return tmp_path, model


@pytest.mark.models
def test_clip_value_is_the_cosine_of_the_prompt_and_frame(tiny_clip):
    import torch
    from transformers import AutoTokenizer, CLIPImageProcessor

    from procompnav.backends.hf import ValueScorerConfig
    from procompnav.backends.hf.value import ITMValueScorer

    path, model = tiny_clip
    scorer = ITMValueScorer(ValueScorerConfig(model=str(path), device="cpu"))
    assert scorer.kind == "clip"
    rgb = np.random.default_rng(1).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    tok = AutoTokenizer.from_pretrained(path)(["Seems like there is a cabinet ahead."], return_tensors="pt")
    pixels = CLIPImageProcessor.from_pretrained(path)(images=rgb, return_tensors="pt")["pixel_values"]
    with torch.inference_mode():
        out = model(pixel_values=pixels, input_ids=tok["input_ids"], attention_mask=tok["attention_mask"])
    img, txt = out.image_embeds[0].numpy(), out.text_embeds[0].numpy()
    expected = float(img @ txt / np.linalg.norm(img) / np.linalg.norm(txt))
    assert scorer.cosine(rgb, "cabinet") == pytest.approx(expected, abs=1e-5)
    assert 0.0 <= scorer.score(rgb, "cabinet") <= 1.0
    assert scorer.score(rgb, "cabinet") == pytest.approx(max(0.0, expected), abs=1e-5)


BLIP_WORDS = "[PAD] [UNK] [CLS] [SEP] [MASK] . cabinet seems like there is a ahead".split()


@pytest.fixture
def tiny_blip2(tmp_path):
    torch = pytest.importorskip("torch")
    from transformers import (
        BertTokenizerFast,
        Blip2Config,
        Blip2ForImageTextRetrieval,
        Blip2Processor,
        BlipImageProcessorPil,
    )

    tok = BertTokenizerFast(vocab={w: i for i, w in enumerate(BLIP_WORDS)}, do_lower_case=True)
    Blip2Processor(
        image_processor=BlipImageProcessorPil(size={"height": 32, "width": 32}),
        tokenizer=tok,
        num_query_tokens=None,
    ).save_pretrained(tmp_path)
    cfg = Blip2Config(
        vision_config={
            "hidden_size": 16,
            "intermediate_size": 32,
            "num_hidden_layers": 1,
            "num_attention_heads": 2,
            "image_size": 32,
            "patch_size": 8,
        },
        qformer_config={
            "vocab_size": len(BLIP_WORDS),
            "hidden_size": 16,
            "num_hidden_layers": 1,
            "num_attention_heads": 2,
            "intermediate_size": 32,
            "encoder_hidden_size": 16,
            "max_position_embeddings": 64,
            "use_qformer_text_input": True,
        },
        num_query_tokens=4,
        image_text_hidden_size=8,
    )
    torch.manual_seed(0)
    model = Blip2ForImageTextRetrieval(cfg).eval()
    model.save_pretrained(tmp_path)
    return tmp_path, model


@pytest.mark.models
def test_blip2_value_is_the_itc_cosine_without_the_itm_head(tiny_blip2):
    import torch
    from transformers import AutoProcessor

    from procompnav.backends.hf import ValueScorerConfig
    from procompnav.backends.hf.value import ITMValueScorer

    path, model = tiny_blip2
    scorer = ITMValueScorer(ValueScorerConfig(model=str(path), device="cpu"))
    assert scorer.kind == "blip2"
    rgb = np.random.default_rng(2).integers(0, 255, (40, 56, 3), dtype=np.uint8)
    inputs = AutoProcessor.from_pretrained(path)(
        images=rgb, text="Seems like there is a cabinet ahead.", return_tensors="pt"
    )
    with torch.inference_mode():
        expected = float(model(**inputs, use_image_text_matching_head=False).logits_per_image[0, 0])
    assert -1.0 <= expected <= 1.0
    assert scorer.cosine(rgb, "cabinet") == pytest.approx(expected, abs=1e-5)
    assert scorer.score(rgb, "cabinet") == pytest.approx(min(1.0, max(0.0, expected)), abs=1e-5)

# Realistic profile, captioner alone: the scene-graph captioner makes a VLM's description errors. Rates
# and sources: docs/models.md "The realistic profile"; each value's source is on its line. Composable with any
# preset: --preset NAME+realistic_captioner.
models:
  noise:
    # AMBER (Wang et al. 2023, arXiv 2311.07397), generative task: GPT-4V's descriptions name 67.1 %
    # of the annotated objects (Cover) -> 1 - 0.671 of the facts are left out (recalled, docs/models.md note 1)
    caption_omit_rate: 0.33
    # assumption (no measurement): the main object's colour is the fact a VLM names first
    caption_color_omit_rate: 0.05
    # AMBER, generative task: GPT-4V CHAIR 4.6 % of the named objects are not there (docs/models.md note 1); a ProcHouse
    # description names about two objects -> 2 x 0.046 / (1 - 0.046) per description
    caption_hallucination_rate: 0.094
    # MME colour subtask, Qwen-VL-Chat 170.0 / 200 (QwenLM/Qwen-VL eval_mm/mme/EVAL_MME.md):
    # score = 100 (acc + acc+), acc+ ~ acc^2 -> acc 0.896
    caption_color_confusion_rate: 0.104
    # assumption (no measurement of material or shape naming): as colour
    caption_attribute_error_rate: 0.104
    # MME position subtask, Qwen-VL-Chat 128.33 / 200 -> acc 0.738
    caption_relation_error_rate: 0.262
    # assumption (no measurement of colour-word variability): 3 in 10 colours or materials re-worded
    caption_paraphrase_rate: 0.3
  offline:
    # the NLI model and the LLM that read the drifted words know "cream" may be white
    paraphrase_aware: true

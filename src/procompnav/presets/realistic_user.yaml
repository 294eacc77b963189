# Realistic profile, user alone: the oracle user answers as a VLM looking at the target image (yes/no errors
# by how hard the attribute is to see; open answers at a VLM's length). docs/models.md "The realistic profile".
# Composable with any preset: --preset NAME+realistic_user.
user:
  # MME (Fu et al. 2023) subtasks, Qwen-VL-Chat (QwenLM/Qwen-VL eval_mm/mme/EVAL_MME.md): score =
  # 100 (acc + acc+), acc+ ~ acc^2. colour 170.0 -> acc 0.896
  color_error_rate: 0.104
  # assumption (no measurement of material, shape or size questions): as colour
  attribute_error_rate: 0.104
  # MME existence 158.33 -> acc 0.854
  existence_error_rate: 0.146
  # MME position 128.33 -> acc 0.738
  relation_error_rate: 0.262
  # assumption: a small object (a cup on top) is twice as hard to judge
  small_object_factor: 2.0
  # paper Table 1: RL / NQ of the open-answer strategies is 91-140 tokens per answer (mean 116)
  open_answer_tokens: 115
  # authors' code §4.3: RL 4.2 / NQ 2.2 -> about 2 tokens per yes/no answer ("Yes.")
  yes_no_punctuated: true

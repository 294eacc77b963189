# Realistic profile, NLI alone: graded, calibrated NLI logits with the error rates of the paper's NLI model
# (DeBERTa-v3-large mnli-fever-anli-ling-wanli). docs/models.md "The realistic profile". Composable with any preset:
# --preset NAME+realistic_nli.
models:
  noise:
    entailment_graded: true
    # model card of MoritzLaurer/DeBERTa-v3-large-mnli-fever-anli-ling-wanli: MultiNLI-matched
    # accuracy 0.912 -> a pair in the same words is judged wrongly 8.8 % of the time
    entailment_error_rate: 0.088
    # same model card: WANLI test accuracy 0.77; assumption: a paraphrased pair ("silver" for
    # gray) is as hard as WANLI's -> 23 % wrong
    entailment_paraphrase_error_rate: 0.23
  offline:
    # a real NLI model knows "cream" may be white: not a contradiction
    paraphrase_aware: true

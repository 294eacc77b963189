# Realistic profile, reasoner alone: noise on the AIUTA-style matching scores (0-10). docs/models.md
# "The realistic profile". Composable with any preset: --preset NAME+realistic_reasoner.
models:
  noise:
    # assumption: no measurement of an LLM's 0-10 matching-score spread was found; std 1 point
    reasoner_score_noise: 1.0

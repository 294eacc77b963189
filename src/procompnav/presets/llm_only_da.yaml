# Table 3 "LLM-only DA (w/o NLI)": the language model alone picks the discriminative attribute.
extends: paper.yaml
rcj:
  da_mode: llm

# The paper's default configuration (ProCompNav, Sec. 5.1 and App. G-H), on the embedded world.
# Every field not named here keeps its dataclass default, which cites the paper.
rcj:
  tau: 0.9              # App. G: refinement threshold
  question_budget: 4    # Sec. 5.1: question budget 4 (CoIN-Bench)
agent:
  n_min: 5              # Sec. 5.1 / App. H: pool size that triggers RCJ
  trigger_step: 400     # Sec. 5.1: RCJ starts by step 400 on CoIN

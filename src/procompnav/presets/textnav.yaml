# TextNav (App. D): no user; N_min 3 and trigger step 600 as the authors' launcher (reference §0.4).
extends: paper.yaml
agent:
  n_min: 3
  trigger_step: 600

# App. G: refinement threshold tau = 0.9.
extends: paper.yaml
rcj:
  tau: 0.9

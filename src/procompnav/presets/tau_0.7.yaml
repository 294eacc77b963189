# App. G: refinement threshold tau = 0.7.
extends: paper.yaml
rcj:
  tau: 0.7

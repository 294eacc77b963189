# App. G: refinement threshold tau = 0.5.
extends: paper.yaml
rcj:
  tau: 0.5

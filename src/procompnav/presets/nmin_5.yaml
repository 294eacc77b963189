# App. H: pool size threshold N_min = 5.
extends: paper.yaml
agent:
  n_min: 5

# App. H: pool size threshold N_min = 6.
extends: paper.yaml
agent:
  n_min: 6

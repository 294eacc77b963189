# App. H: pool size threshold N_min = 4.
extends: paper.yaml
agent:
  n_min: 4

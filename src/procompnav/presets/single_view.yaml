# Table 3 "w/o multi-view aggregation": one view per candidate and a single-view description.
extends: paper.yaml
pool:
  multi_view: false

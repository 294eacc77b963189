# App. G / Table 3 "w/o refinement": no property-guided group refinement.
extends: paper.yaml
rcj:
  refinement: false

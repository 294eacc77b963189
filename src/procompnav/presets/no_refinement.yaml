# Table 3 "w/o refinement" (same as tau_none, named as in Table 3).
extends: paper.yaml
rcj:
  refinement: false

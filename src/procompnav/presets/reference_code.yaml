# The authors' released code where it differs from the paper and the difference matters for their
# numbers (reference-implementation.md §1.14, §1.26, §2.4, §2.7, §3.7, §3.8, §3.10).
extends: paper.yaml
rcj:
  refinement_mode: reference

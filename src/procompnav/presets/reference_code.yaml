# The authors' released code where it differs from the paper and the difference matters for their
# numbers (reference-implementation.md §1.14, §1.26, §2.4, §2.7, §3.7, §3.8, §3.10).
extends: paper.yaml
rcj:
  refinement_mode: reference
  max_same_attribute: 5             # reference §1.24
  pre_prune_empty_policy: unpruned  # reference §1.27
  textnav_two_way_refinement: true  # reference §1.13
  textnav_verify_single: false      # reference §1.32
  kmeans_modality: image            # reference §1.5

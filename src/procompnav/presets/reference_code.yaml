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
agent:
  zero_candidate_policy: stop       # reference §2.17: no candidates at the trigger -> STOP
pool:
  truncation_gap_m: null            # the paper's App. B rule, plus the authors' additions:
  merge_overlapping: false
  centroid_fallback_m: 1.0          # reference §2.4
  maturity_steps: 20                # reference §2.7
  min_distance: 0.5                 # reference §2.3
  largest_cluster: true             # reference §2.3 (DBSCAN stand-in)
  erosion_keep_pixels: 0            # reference §2.3: erode 5 iterations whatever remains

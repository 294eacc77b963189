# The authors' released code where it differs from the paper and the difference matters for their
# numbers (authors' code §1.14, §1.26, §2.4, §2.7, §3.7, §3.8, §3.10, §3.11).
extends: paper.yaml
rcj:
  refinement_mode: reference
  max_same_attribute: 5             # authors' code §1.24
  pre_prune_empty_policy: unpruned  # authors' code §1.27
  textnav_two_way_refinement: true  # authors' code §1.13
  textnav_verify_single: false      # authors' code §1.32
  kmeans_modality: image            # authors' code §1.5
agent:
  zero_candidate_policy: stop       # authors' code §2.17: no candidates at the trigger -> STOP
pool:
  truncation_gap_m: null            # the paper's App. B rule, plus the authors' additions:
  merge_overlapping: false
  centroid_fallback_m: 1.0          # authors' code §2.4
  maturity_steps: 20                # authors' code §2.7
  min_distance: 0.5                 # authors' code §2.3
  largest_cluster: true             # authors' code §2.3 (DBSCAN stand-in)
  erosion_keep_pixels: 0            # authors' code §2.3: erode 5 iterations whatever remains
exploration:
  blacklist_permanent: true         # authors' code §3.7, §8.11: loop blacklist never expires
  loop_count_rule: reference        # authors' code §3.7: same target cell, non-decreasing loop score
  rotation_strict: true             # authors' code §3.8: openness > 0.1
  rotation_occupancy: non_navigable # authors' code §3.8: openness from the dilated map
  approach: reference               # authors' code §3.10: centroid goal, STOP within 0.75 m or by stall
sim:
  hfov_deg: 79.0                    # authors' code §3.11: hfov not overridden, habitat-lab's 79 deg
  habitat:
    hfov_deg: 79.0

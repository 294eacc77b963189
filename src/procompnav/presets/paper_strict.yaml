# The paper's App. B assignment rule alone: no border-cut joining and no merging of candidates that
# grow into each other (both on by default; docs/agents-and-users.md "Pool construction").
extends: paper.yaml
pool:
  truncation_gap_m: null
  merge_overlapping: false

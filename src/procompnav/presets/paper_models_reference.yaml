# paper_models.yaml with the authors' released code where it differs and matters for their numbers:
# reference_code.yaml's behaviour, DINOv2 patch-token pooling (authors' code §1.2), the proposer's extra
# prompt lines (§1.6) and the 79 deg hfov the authors' runs inherit from habitat-lab (§3.11).
extends: [paper_models.yaml, reference_code.yaml]
models:
  image_embedder:
    name: dinov2
    pooling: patch_flatten          # authors' code §1.2: CLS dropped, patch tokens flattened
  proposer:
    name: llm
    do_not_use_line: true           # authors' code §1.6
    at_most_line: true              # authors' code §1.6
sim:
  habitat:
    hfov_deg: 79.0                  # authors' code §3.11: hfov not overridden, habitat-lab's 79 deg

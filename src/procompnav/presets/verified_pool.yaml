# Verified candidates (not in the paper; perception/verification.py): a candidate counts towards
# N_min and enters comparison only with enough evidence (2 views, 10 points, one view within 3 m)
# and after the category check ("is this a {category}?", models.category_verifier) says yes; the
# idea of the authors' VLM false-positive filter (authors' code §2.2). Rejected candidates stay in the
# record with the reason.
extends: paper.yaml
pool:
  verification: verified

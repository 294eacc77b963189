# The early comparison with verified candidates: since the early trigger joined --preset robust,
# this is --preset robust itself (README "Early comparison"). Kept so that earlier commands and run
# directories keep their meaning.
extends: robust.yaml

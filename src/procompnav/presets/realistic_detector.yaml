# Realistic profile, detector alone: the ground-truth detector makes an open-vocabulary detector's errors
# (misses that grow for small instances, half masks, look-alike categories). docs/models.md "The realistic profile".
# Composable with any preset: --preset NAME+realistic_detector.
models:
  noise:
    # assumption: no per-instance recall of GroundingDINO/OWLv2 on indoor frames at the paper's
    # thresholds (box 0.35, text 0.25) was found; zero-shot LVIS minival AP is 33.9 for
    # GroundingDINO-L (Liu et al. 2023), far from perfect. 15 % of well-visible instances missed
    detector_miss_rate: 0.15
    # assumption: half of the instances at the smallest detectable size are missed (COCO AP_small
    # is well below AP_large for every detector)
    detector_small_miss_rate: 0.5
    # assumption: a visible look-alike (confusion.CONFUSABLE_CATEGORIES) fires in 1 frame in 10
    detector_lookalike_rate: 0.1
    # assumption: 1 frame in 100 carries a detection of an unrelated object
    detector_false_positive_rate: 0.01
    # assumption: 1 mask in 10 covers only part of its object
    detector_partial_rate: 0.1

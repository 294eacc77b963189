# Realistic profile: every offline stand-in makes its real counterpart's errors at published rates (captioner,
# detector, NLI, user, reasoner; docs/models.md "The realistic profile"). Composable with any preset: --preset NAME+realistic.
extends: [realistic_captioner.yaml, realistic_detector.yaml, realistic_nli.yaml, realistic_user.yaml, realistic_reasoner.yaml]

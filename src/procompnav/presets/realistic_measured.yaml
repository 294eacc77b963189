# Realistic profile with measured rates where a measurement exists (docs/models-measured.md): the oracle
# user's yes/no errors are those measured for SmolLM2-135M-Instruct answering as the text user from the
# target's ground-truth description (benchmarks/measure_text_errors.py, 163 questions the ProCompNav
# agent asked; docs/measured/text_errors.json, roles.user). Every other rate is the realistic profile's
# assumption. Not tuned: each value is the file's, rounded to three places (tests/backends/test_measured_preset.py).
# Composable with any preset: --preset NAME+realistic_measured.
extends: realistic.yaml
user:
  # docs/measured/text_errors.json roles.user.colour.error_rate: 27 wrong of 64
  color_error_rate: 0.422
  # roles.user.attribute.error_rate (material and shape pooled, the knob covers material, shape and size;
  # the agent asked no size question): 16 wrong of 26
  attribute_error_rate: 0.615
  # roles.user.relation.error_rate: per nearby-object question (existence and relation together): 41 of 73
  relation_error_rate: 0.562
  # inside the relation rate above (not measured apart): 0 so that it is not counted twice
  existence_error_rate: 0.0
  # the measured rates average over small and large targets already
  small_object_factor: 1.0

# Realistic profile with measured rates where a measurement exists (docs/models-measured.md): the oracle
# user's yes/no errors and the offline TextNav verifier's errors are those measured for SmolLM2-135M-Instruct
# reading the target's ground-truth description (benchmarks/measure_text_errors.py, 337 questions the
# ProCompNav agent asked on development worlds; docs/measured/text_errors.json, roles.user and roles.verifier).
# Every other rate is the realistic profile's assumption. Not tuned: each value is the file's, rounded to
# three places (tests/backends/test_measured_preset.py). Composable with any preset: --preset NAME+realistic_measured.
extends: realistic.yaml
user:
  # docs/measured/text_errors.json roles.user.colour.error_rate: 52 wrong of 108
  color_error_rate: 0.481
  # roles.user.attribute.error_rate (material, shape and size pooled, the knob covers the three;
  # size from the 19 questions of runs whose captions state sizes): 57 wrong of 92
  attribute_error_rate: 0.62
  # roles.user.relation.error_rate: per nearby-object question (existence and relation together): 67 of 120
  relation_error_rate: 0.558
  # inside the relation rate above (not measured apart): 0 so that it is not counted twice
  existence_error_rate: 0.0
  # the measured rates average over small and large targets already
  small_object_factor: 1.0
models:
  noise:
    # roles.verifier.all.false_yes_rate: "yes" to 15 of the 154 false statements (one attribute each)
    verifier_false_accept_rate: 0.097
    # roles.verifier.all.false_no_rate: "no" to 166 of the 183 true ones
    verifier_false_reject_rate: 0.907

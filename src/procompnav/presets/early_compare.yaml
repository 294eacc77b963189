# Early comparison (not in the paper; agents/trigger.py, agent.trigger=early): the belief policy of
# --preset robust, started as soon as the target is probably among the counted candidates
# (agent.trigger: a logistic estimate from the number of candidates, the step and the time since
# the pool grew, fit on development traces) instead of waiting for N_min or step 400. The
# estimate becomes the belief's P(target not in the pool); the user's answers decide between
# "one of these" and "elsewhere", and the agent explores on with the answers as facts when they
# point elsewhere or leave it unsure. This is --preset robust without candidate verification,
# for a clean detector.
extends: robust.yaml
pool:
  verification: paper
agent:
  trigger:
    # the field's default, fit on clean development traces without verification (docs/results/early-trigger.md
    # "How the estimate was fit"); robust's weights were refit on verified realistic traces
    in_pool_weights: [-1.509, 1.871, 0.344, -0.048]

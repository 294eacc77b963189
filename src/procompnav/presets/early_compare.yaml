# Early comparison (not in the paper; agents/trigger.py, agent.trigger=early): the belief policy of
# --preset robust, started as soon as the target is probably among the counted candidates
# (agent.early: a logistic estimate from the number of candidates, the step and the time since
# the pool grew, fit on development traces) instead of waiting for N_min or step 400. The
# estimate becomes the belief's P(target not in the pool); the user's answers decide between
# "one of these" and "elsewhere", and the agent explores on with the answers as facts when they
# point elsewhere or leave it unsure.
extends: robust.yaml
agent:
  trigger: early
rcj:
  # P(yes | not in the pool) is a coin flip: a pool of one or two candidates is no sample of the
  # category, and with the pool's mean ("pool", robust's choice) an attribute every candidate
  # shares could never tell "one of these" from "elsewhere"
  belief_out_likelihood: fixed
  belief_out_yes: 0.5
pool:
  # the estimate was fit on counts without verification (clean development traces); with a noisy
  # detector turn verification on and refit agent.early.in_pool_weights with
  # scripts/fit_in_pool.py --verified (README "Early comparison")
  verification:
    enabled: false

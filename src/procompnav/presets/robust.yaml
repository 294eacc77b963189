# Beyond the paper: the belief policy of RCJ with verified candidates and the early trigger (core/rcj_belief.py). A probability per candidate plus
# one for "target not in the pool yet", NLI neutral read as unknown, a user error rate, questions by
# expected information gain, a confirmation of surprising answers; nothing is pruned for good.
# With verified candidates and the early trigger (below); with agent pooled the early rules time the
# comparison too, but only procompnav explores on when the user's answers point elsewhere.
# Every rcj value is named here so that a run's config says what it used; where the preset differs
# from the field's default, the line says why (core/config.py comments each field).
extends: paper.yaml
rcj:
  policy:
    name: belief
    prior_out: 0.1
    out_yes: 0.5
    likelihood: nli3
    neutral_yes: 0.2
    # P(has a | silent) by Bayes from the captioner's omission rate (AMBER, GPT-4V: 67.1 % of the
    # objects named) and the pool's share of a, per attribute, instead of one fixed 0.2
    neutral_mode: omission
    caption_omit_rate: 0.33
    epsilon: 0.05
    # the user's error rate is estimated from the answers (joint belief over the grid): published
    # VLM yes/no accuracy ranges from about 0.9 (MME colour) to 0.74 (MME position), and a person
    # typing answers errs less; the grid spans 0.02 to 0.3
    estimate_epsilon: true
    epsilon_grid: [0.02, 0.1, 0.2, 0.3]
    skip_overlapping: true
    stop_probability: 0.8
    min_gain: 0.02
    # twins (the same description: no question can split them) count as one for the stop rule
    group_identical: true
    resume_probability: 0.5
    active_min: 0.02
    single_proposals: 3
    confirm: true
    confirm_evidence: 0.6
    # a confirmation is asked only when its expected gain is at least the best new question's
    confirm_if_best: true

# Pool stage (the agent.*/pool.* keys; docs/results/pool-verification.md): a
# candidate enters comparison only with enough evidence and a "yes" from the category check
# (pool.verification, perception/verification.py), as in --preset verified_pool.
pool:
  verification: verified
# The early trigger (agents/trigger.py, docs/results/early-trigger.md): compare once the target is
# probably among the counted candidates; that estimate is the belief's prior on "not in the pool",
# and the answers decide whether to explore on. Measurements: docs/results/early-trigger.md and, on fresh
# test worlds, docs/results/fresh-worlds.md. The paper's trigger instead: --set agent.trigger=paper
agent:
  trigger:
    name: early
    # scripts/fit_in_pool.py --verified --all on realistic development traces
    # (scripts/trigger_traces.py --preset realistic, prochouse:val_seen?n=100&seed=7 and
    # val_unseen?n=100&seed=7; 10 629 rows; held-out log-loss 0.543 and 0.624, constant 0.69).
    # The clean weights (the field's default, fit without verification) overrate verified pools:
    # they predict 0.58-0.63 where 0.47-0.51 held
    in_pool_weights: [-1.962, 1.549, 0.414, -0.224]

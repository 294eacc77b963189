# Beyond the paper: the belief policy of RCJ (core/rcj_belief.py). A probability per candidate plus
# one for "target not in the pool yet", NLI neutral read as unknown, a user error rate, questions by
# expected information gain, a confirmation of surprising answers; nothing is pruned for good.
# Every value below is the field's default, named here so that a run's config says what it used.
extends: paper.yaml
rcj:
  policy: belief
  belief_prior_out: 0.1
  belief_out_yes: 0.5
  belief_likelihood: nli3
  belief_neutral_yes: 0.2
  belief_epsilon: 0.05
  belief_estimate_epsilon: false
  belief_question_rule: info_gain
  belief_skip_overlapping: true
  belief_stop_probability: 0.8
  belief_min_gain: 0.02
  belief_resume_probability: 0.5
  belief_active_min: 0.02
  belief_single_proposals: 3
  belief_confirm: true
  belief_confirm_evidence: 0.6

# Pool stage (the agent.*/pool.* keys; README "Verified candidates and an adaptive trigger"): a
# candidate enters comparison only with enough evidence and a "yes" from the category check
# (pool.verification, perception/verification.py), as in --preset verified_pool. The adaptive
# trigger is not part of the preset: it did not raise SPL without losing SR (README, same section).
pool:
  verification:
    enabled: true

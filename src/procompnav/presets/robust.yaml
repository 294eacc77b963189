# Beyond the paper: the belief policy of RCJ (core/rcj_belief.py). A probability per candidate plus
# one for "target not in the pool yet", NLI neutral read as unknown, a user error rate, questions by
# expected information gain, a confirmation of surprising answers; nothing is pruned for good.
# Every rcj value is named here so that a run's config says what it used; where the preset differs
# from the field's default, the line says why (core/config.py comments each field).
extends: paper.yaml
rcj:
  policy: belief
  belief_prior_out: 0.1
  belief_out_yes: 0.5
  # P(yes | not in the pool) = the pool's mean P(has a): the pool as a sample of the category
  belief_out_likelihood: pool
  belief_likelihood: nli3
  belief_neutral_yes: 0.2
  # P(has a | silent) by Bayes from the captioner's omission rate (AMBER, GPT-4V: 67.1 % of the
  # objects named) and the pool's share of a, per attribute, instead of one fixed 0.2
  belief_neutral_mode: omission
  belief_caption_omit_rate: 0.33
  belief_epsilon: 0.05
  # the user's error rate is estimated from the answers (joint belief over the grid): published
  # VLM yes/no accuracy ranges from about 0.9 (MME colour) to 0.74 (MME position), and a person
  # typing answers errs less; the grid spans 0.02 to 0.3
  belief_estimate_epsilon: true
  belief_epsilon_grid: [0.02, 0.1, 0.2, 0.3]
  belief_question_rule: info_gain
  belief_skip_overlapping: true
  belief_stop_probability: 0.8
  belief_min_gain: 0.02
  # twins (the same description: no question can split them) count as one for the stop rule
  belief_group_identical: true
  belief_min_error_reduction: 0.0
  belief_resume_probability: 0.5
  belief_active_min: 0.02
  belief_single_proposals: 3
  belief_confirm: true
  belief_confirm_evidence: 0.6
  # a confirmation is asked only when its expected gain is at least the best new question's
  belief_confirm_if_best: true

# Pool stage (the agent.*/pool.* keys; README "Verified candidates and an adaptive trigger"): a
# candidate enters comparison only with enough evidence and a "yes" from the category check
# (pool.verification, perception/verification.py), as in --preset verified_pool. The adaptive
# trigger is not part of the preset: it did not raise SPL without losing SR (README, same section).
pool:
  verification:
    enabled: true

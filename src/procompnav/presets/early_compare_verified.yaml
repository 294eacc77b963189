# Early comparison for a noisy detector (not in the paper; README "Early comparison"): --preset
# early_compare with pool.verification on (a candidate counts only with enough evidence and a yes
# from the category check, as in --preset robust) and the estimate of P(target among the counted
# candidates) refit on what verification counts. Use it with a detector that makes false
# positives, e.g. --preset early_compare_verified+realistic.
extends: early_compare.yaml
pool:
  verification:
    enabled: true
agent:
  early:
    # scripts/fit_in_pool.py --verified --all on realistic development traces
    # (scripts/trigger_traces.py --preset realistic, prochouse:val_seen?n=100&seed=7 and
    # val_unseen?n=100&seed=7; 10 629 rows; held-out log-loss 0.543 and 0.624, constant 0.69).
    # The clean weights overrate these pools: they predict 0.58-0.63 where 0.47-0.51 held
    in_pool_weights: [-1.962, 1.549, 0.414, -0.224]

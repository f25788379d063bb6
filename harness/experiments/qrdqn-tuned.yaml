# The validated pick of the 3-seed Optuna study qrdqn-3seed (studies/qrdqn.yaml).
description: 'qrdqn tuned: study qrdqn-3seed, trial 20'
method: qrdqn
paper_score: null
group: tuned
estimate_s: 90
env:
  id: CartPole-v1
  terminal_reward: null
policy:
  net_arch:
  - 256
  - 256
  n_quantiles: 25
algo:
  learning_rate: 0.000952195174074247
  batch_size: 64
  buffer_size: 100000
  learning_starts: 1000
  gamma: 0.9920514512988629
  target_update_interval: 1
  train_freq: 64
  gradient_steps: 64
  exploration_fraction: 0.15049356684690243
  exploration_final_eps: 0.01469388383426972
budget:
  timesteps: 25000
  eval_stop:
    every: 1000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
  episodes: null
test:
  episodes: 100
  batch: 100  # all 100 test episodes side by side: the scores of one at a time, in less time
baselines:
- qrdqn-zoo
provenance:
  study: qrdqn-3seed
  trial: 20
  value: 381.3
  date: '2026-12-14'
  study_file: qrdqn.yaml
  params:
    algo.learning_rate: 0.000952195174074247
    algo.gamma: 0.9920514512988629
    algo.batch_size: 64
    algo.target_update_interval: 1
    algo.exploration_fraction: 0.15049356684690243
    algo.exploration_final_eps: 0.01469388383426972
    policy.n_quantiles: 25
    algo.train_freq: 64
    algo.gradient_steps: 64
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 392.58
  - 436.36
  - 381.3
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 500.0
    - 500.0
    - 500.0
    - 500.0
    - 500.0
    worst: 500.0
    mean: 500.0
    candidates: 6
  source: "studies/qrdqn.yaml, study qrdqn-3seed, copied from its best.yaml"
  command: >-
    python -m harness.tune qrdqn --study-name qrdqn-3seed --storage docs/studies/qrdqn-3seed/journal.log
    --trials 100 --timeout 1800 --jobs 2 --enqueue qrdqn-zoo --validate 5
  study_run: "30 trials in a 30-min run"
  selection: >-
    docs/studies/qrdqn-3seed/validation.md: the top 5 trials and the enqueued zoo configuration on 5
    validation seeds, chosen by the worst seed
  note: >-
    Stops after three evaluations in a row of 10 greedy episodes at 500; a run that never stops keeps its
    best-evaluated parameters.

# The validated pick of the 3-seed Optuna study dqn-3seed (studies/dqn.yaml).
description: 'dqn tuned: study dqn-3seed, trial 0'
method: dqn
paper_score: null
group: tuned
estimate_s: 90
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch:
  - 64
  - 64
  activation: relu
  init: he_uniform
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
algo:
  learning_rate: 0.0006292613124447902
  gamma: 0.9480697292900649
  buffer_size: 2000
  learning_starts: 511
  batch_size: 128
  train_freq: 4
  gradient_steps: 4
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.9954503571246262
budget:
  timesteps: 20000
  stop_score: null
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
- dqn-v2
- dqn-zoo
provenance:
  study: dqn-3seed
  trial: 0
  value: 190.28
  date: '2026-12-14'
  study_file: dqn.yaml
  params:
    policy.optimizer: adam
    policy.optimizer_kwargs:
      eps: 1.0e-07
    algo.learning_rate: 0.0006292613124447902
    algo.gamma: 0.9480697292900649
    algo.batch_size: 128
    algo.buffer_size: 2000
    algo.learning_starts: 511
    algo.exploration_decay: 0.9954503571246262
    policy.net_arch:
    - 64
    - 64
    algo.train_freq: 4
    algo.gradient_steps: 4
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 190.28
  - 443.98
  - 224.36
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 494.48
    - 500.0
    - 399.34
    - 406.98
    - 500.0
    worst: 399.34
    mean: 460.16
    candidates: 6
  source: "studies/dqn.yaml, study dqn-3seed, copied from its best.yaml"
  command: >-
    python -m harness.tune dqn --study-name dqn-3seed --storage docs/studies/dqn-3seed/journal.log --trials
    100 --jobs 2 --enqueue dqn-tuned --validate
  study_run: "101 trials"
  selection: >-
    docs/studies/dqn-3seed/validation.md: the top 5 trials and the enqueued earlier pick (trial 0, the params
    of the earlier dqn-tuned row) on 5 validation seeds, chosen by the worst seed: the earlier pick wins
  note: >-
    Stops after three evaluations in a row of 10 greedy episodes at 500; a run that never stops keeps its
    best-evaluated parameters.

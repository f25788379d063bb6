# The validated pick of the 3-seed Optuna study dueling-fast (studies/dueling-fast.yaml).
description: 'dueling-ddqn tuned: study dueling-fast, trial 0'
method: dueling-ddqn
paper_score: null
group: tuned
estimate_s: 30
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
  target_update_interval: 100
  tau: 1.0
  learning_rate: 0.0025952660104941643
  gamma: 0.9936107575546282
  buffer_size: 10000
  learning_starts: 516
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.04
  exploration_decay: null
  exploration_fraction: 0.16
budget:
  timesteps: 25000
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
- dueling-initial
- dqn-zoo
provenance:
  study: dueling-fast
  trial: 0
  value: 500.0
  date: '2026-12-14'
  study_file: dueling-fast.yaml
  params:
    algo.tau: 1.0
    policy.optimizer: adam
    policy.optimizer_kwargs:
      eps: 1.0e-07
    algo.learning_rate: 0.0025952660104941643
    algo.gamma: 0.9936107575546282
    algo.batch_size: 64
    algo.buffer_size: 10000
    algo.learning_starts: 516
    algo.exploration_decay: null
    algo.exploration_fraction: 0.16
    algo.exploration_final_eps: 0.04
    policy.net_arch:
    - 64
    - 64
    algo.train_freq: 1
    algo.gradient_steps: 1
    algo.target_update_interval: 100
    algo.loss: keras_mse
    algo.max_grad_norm: null
    env.terminal_reward: -100
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 500.0
  - 500.0
  - 500.0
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
    - 495.18
    - 500.0
    - 500.0
    worst: 495.18
    mean: 499.036
    candidates: 3
    median_training_s: 25.88
  source: >-
    studies/dueling-fast.yaml: ddqn-fast's space and terms on the dueling network (each seed scored by its
    final policy over 50 selection episodes, worst of 3 seeds, trials over a 35-s median training wall
    infeasible)
  command: >-
    python -m harness.tune dueling-fast --study-name dueling-fast --storage
    docs/studies/dueling-fast/journal.log --trials 40 --timeout 600 --jobs 2 --sampler-seed 23 --enqueue
    docs/studies/ddqn-fast/trial-73.yaml --validate 3
  study_run: >-
    19 trials (10 complete, 9 pruned) in a 10-min run with --jobs 2; trial 0 is ddqn-fast's validated pick,
    enqueued
  selection: >-
    docs/studies/dueling-fast/validation.md: trial 0 solved all 5 validation seeds (500.0 500.0 495.2 500.0
    500.0, 25.9 s median wall); trial 11 scored 500.0 on all 5 but at a 36.5-s median, over the limit
  note: >-
    Stops after three evaluations in a row of 10 greedy episodes at 500; a run that never stops keeps its
    best-evaluated parameters.

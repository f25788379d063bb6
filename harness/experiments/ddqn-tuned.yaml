# The validated pick of the 3-seed Optuna study ddqn-fast (studies/ddqn-fast.yaml).
description: 'ddqn tuned: study ddqn-fast, trial 73'
method: ddqn
paper_score: null
group: tuned
estimate_s: 20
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
- ddqn-v2
- dqn-zoo
provenance:
  study: ddqn-fast
  trial: 73
  value: 500.0
  date: '2026-12-14'
  study_file: ddqn-fast.yaml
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
    - 500.0
    - 500.0
    - 500.0
    worst: 500.0
    mean: 500.0
    candidates: 6
    median_training_s: 14.48
  source: >-
    studies/ddqn-fast.yaml: the ddqn-wide space, each seed scored by the policy its run ends with over 50
    selection episodes (trial.objective: final), worst of 3 seeds, and trials over a 35-s median training wall
    infeasible (trial.wall_limit)
  command: >-
    python -m harness.tune ddqn-fast --study-name ddqn-fast --storage docs/studies/ddqn-fast/journal.log
    --trials 100 --timeout 2700 --jobs 2 --sampler-seed 17 --enqueue
    docs/studies/ddqn-fast/robust-trial-4.yaml --validate 5
  study_run: "101 trials (27 complete, 74 pruned, 2 failed) in 1496 s with --jobs 2"
  selection: >-
    docs/studies/ddqn-fast/validation.md: the top 5 trials and the enqueued one on 5 validation seeds, chosen
    by the worst seed, then the mean, then the median wall; trial 73, 500.0 on all 5, 14.5 s median wall
  note: >-
    Stops after three evaluations in a row of 10 greedy episodes at 500; a run that never stops keeps its
    best-evaluated parameters.

# Validated pick of the 3-seed Optuna study in studies/dueling-ddqn.yaml (101 trials; python -m harness.tune
# dueling-ddqn --study-name dueling-3seed --storage docs/studies/dueling-3seed/journal.log --trials 100
# --jobs 2 --enqueue dueling-tuned --validate 5), copied from its best.yaml: the top 5 trials and the
# enqueued 2026-12-12 pick on 5 validation seeds, chosen by the worst seed
# (docs/studies/dueling-3seed/validation.md). It stops after three evaluations in a row of 10 greedy
# episodes at 500 and otherwise keeps its best-evaluated parameters. No trial solved all 5 seeds.
description: 'dueling-ddqn tuned: study dueling-3seed, trial 16'
method: dueling-ddqn
paper_score: null
group: tuned
estimate_s: 35
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch:
  - 256
  - 256
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95
    eps: 0.01
algo:
  target_update_interval: episode
  tau: 0.99
  learning_rate: 0.00016686319455393915
  gamma: 0.9180754498620103
  buffer_size: 10000
  learning_starts: 339
  batch_size: 32
  train_freq: 4
  gradient_steps: 4
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.9916576554391517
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
  batch: 10  # evaluations and test: 10 episodes side by side (same scores, a fraction of the time)
baselines:
- dueling-initial
- dqn-zoo
provenance:
  study: dueling-3seed
  trial: 16
  value: 276.5
  date: '2026-12-14'
  study_file: dueling-ddqn.yaml
  params:
    algo.tau: 0.99
    policy.optimizer: rmsprop
    policy.optimizer_kwargs:
      alpha: 0.95
      eps: 0.01
    algo.learning_rate: 0.00016686319455393915
    algo.gamma: 0.9180754498620103
    algo.batch_size: 32
    algo.buffer_size: 10000
    algo.learning_starts: 339
    algo.exploration_decay: 0.9916576554391517
    policy.net_arch:
    - 256
    - 256
    algo.train_freq: 4
    algo.gradient_steps: 4
    algo.target_update_interval: episode
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 363.96
  - 276.5
  - 342.56
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 413.97
    - 359.33
    - 409.36
    - 497.03
    - 352.16
    worst: 352.16
    mean: 406.37
    candidates: 6

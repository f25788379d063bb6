# Validated pick of the 3-seed Optuna study in studies/ddqn.yaml (101 trials; python -m harness.tune ddqn
# --study-name ddqn-3seed --storage docs/studies/ddqn-3seed/journal.log --trials 100 --jobs 2 --validate),
# copied from its best.yaml: the top 5 trials on 5 validation seeds, chosen by the worst seed
# (docs/studies/ddqn-3seed/validation.md). It stops after three evaluations in a row of 10 greedy
# episodes at 500 and otherwise keeps its best-evaluated parameters. No trial solved all 5 seeds.
description: 'ddqn tuned: study ddqn-3seed, trial 100'
method: ddqn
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
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
algo:
  target_update_interval: 1000
  tau: 1.0
  learning_rate: 0.00010010397985909546
  gamma: 0.9865018355275716
  buffer_size: 10000
  learning_starts: 327
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.997888760736509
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
- ddqn-v2
- dqn-zoo
provenance:
  study: ddqn-3seed
  trial: 100
  value: 280.76
  date: '2026-12-14'
  study_file: ddqn.yaml
  params:
    algo.tau: 1.0
    policy.optimizer: adam
    policy.optimizer_kwargs:
      eps: 1.0e-07
    algo.learning_rate: 0.00010010397985909546
    algo.gamma: 0.9865018355275716
    algo.batch_size: 64
    algo.buffer_size: 10000
    algo.learning_starts: 327
    algo.exploration_decay: 0.997888760736509
    policy.net_arch:
    - 256
    - 256
    algo.train_freq: 1
    algo.gradient_steps: 1
    algo.target_update_interval: 1000
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 390.94
  - 280.76
  - 292.98
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 383.77
    - 436.82
    - 406.01
    - 492.57
    - 444.53
    worst: 383.77
    mean: 432.74
    candidates: 5

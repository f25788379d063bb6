name: best
description: 'dueling-ddqn tuned: study dueling-ddqn, trial 0'
method: dueling-ddqn
paper_score: null
group: tuned
estimate_s: 35
env:
  id: CartPole-v1
  terminal_reward: -100
  observation: state
  frame_stack: 1
  n_envs: 1
  downsample: null
  renderer: pygame
policy:
  net_arch:
  - 64
  - 64
  activation: relu
  init: he_uniform
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
  dueling: true
  extractor: flatten
  normalize_images: true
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
  target_mode: double
  precision: fp32
  channels_last: true
  compile: false
  flush_denormal: true
  replay_buffer_kwargs: null
  optimize_memory_usage: false
  n_steps: 1
  stats_window_size: 100
budget:
  episodes: null
  timesteps: 25000
  stop_score: null
  eval_stop:
    every: 1000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
    confirm: 0
test:
  episodes: 100
  batch: 10
baselines:
- dueling-initial
- dqn-zoo
provenance:
  study: dueling-ddqn
  trial: 0
  value: 500.0
  date: '2026-12-24'
  study_file: dueling-ddqn.yaml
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
    candidates: 5
    median_training_s: 13.81
seed: 1

name: trial-0
description: Double DQN, 4-512-256-64-2, Adam lr 1e-3, hard target update per episode,
  100 episodes
method: ddqn
paper_score: 500.0
group: paper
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
  dueling: false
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
baselines: []
provenance:
  source: SPEC.md row ddqn-v2
seed: 200000

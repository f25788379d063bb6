name: trial-10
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
  - 256
  - 256
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95
    eps: 0.01
  dueling: false
  extractor: flatten
  normalize_images: true
algo:
  target_update_interval: 10
  tau: 0.99
  learning_rate: 0.0004089462097108729
  gamma: 0.959822195515968
  buffer_size: 50000
  learning_starts: 597
  batch_size: 32
  train_freq: 4
  gradient_steps: 2
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
  target_mode: double
  precision: fp32
  channels_last: true
  compile: false
  flush_denormal: true
  replay_buffer_kwargs: null
  optimize_memory_usage: false
  n_steps: 1
  exploration_fraction: 0.1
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
seed: 200002

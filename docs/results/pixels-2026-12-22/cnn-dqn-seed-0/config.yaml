name: cnn-dqn
description: CNN DQN on single 120x300 binarised frames, the paper's 134M-parameter
  CNN, 100 episodes
method: dqn
paper_score: 9.31
group: paper
estimate_s: 2000
env:
  id: CartPole-v1
  terminal_reward: -100
  observation: pixels
  frame_stack: 1
  n_envs: 1
  downsample: 2
  renderer: pygame
policy:
  extractor: paper
  extractor_kwargs:
    background: 1.0
  net_arch:
  - 512
  - 64
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95
    eps: 0.01
    fuse_large: true
  dueling: false
  normalize_images: false
algo:
  learning_rate: 0.00025
  gamma: 0.95
  buffer_size: 2000
  learning_starts: 999
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
  precision: fp32
  target_mode: online
  target_update_interval: 10000
  channels_last: true
  compile: false
  flush_denormal: true
  tau: 1.0
  replay_buffer_kwargs: null
  optimize_memory_usage: false
  n_steps: 1
  exploration_fraction: 0.1
  stats_window_size: 100
budget:
  episodes: 100
  timesteps: null
  stop_score: 500
  eval_stop: null
test:
  episodes: 100
  batch: 25
baselines: []
seed: 0

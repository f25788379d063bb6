name: pixel-ppo
description: SB3 PPO, keypoint CNN on 4 stacked 30x75 binarised frames (fast renderer),
  16 envs
method: sb3-ppo
paper_score: null
group: comparison
estimate_s: 720
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: pixels
  frame_stack: 4
  n_envs: 16
  downsample: 8
  renderer: fast
policy:
  extractor: keypoints
  net_arch:
  - 64
  - 64
  optimizer: adam
  normalize_images: false
  activation: tanh
  optimizer_kwargs:
    eps: 1.0e-05
  init: sb3
  ortho_init: true
algo:
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_1e-3
  clip_range: lin_0.2
  gamma: 0.98
  gae_lambda: 0.8
  ent_coef: 0.01
  vf_coef: 0.5
  clip_range_vf: null
  normalize_advantage: true
  max_grad_norm: 0.5
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_kwargs: null
  target_kl: null
  stats_window_size: 100
budget:
  episodes: null
  timesteps: 450000
  stop_score: null
  eval_stop:
    every: 10000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
    confirm: 30
test:
  episodes: 100
  batch: 25
baselines: []
seed: 1
